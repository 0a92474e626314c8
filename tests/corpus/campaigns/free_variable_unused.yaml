# replicas that change only the run names: identical runs
scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
sweep:
  grid: {replica: [1, 2, 3]}
measure: {block_steps: 500, n_blocks: 4, transient_steps: 500, sample_steps: 250}
