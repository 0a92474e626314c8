# sed for seed: a free variable nothing uses
scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
sweep:
  grid: {container.hole: [3.5, 4.5], sed: [1, 2]}
measure: {block_steps: 500, n_blocks: 4, transient_steps: 500, sample_steps: 250}
