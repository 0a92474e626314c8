scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
sweep: &s {grid: *s}
