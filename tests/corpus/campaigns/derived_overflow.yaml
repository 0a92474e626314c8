# a huge intermediate value: 1e308 * 10 is inf
scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
sweep:
  derived: {grains.n: "round(1e308 * 10)"}
measure: {block_steps: 500, n_blocks: 4, transient_steps: 500, sample_steps: 250}
