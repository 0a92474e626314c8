# a power tower in a derived key: an integer with ten billion digits
scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
sweep:
  grid: {container.hole: [3.5, 4.5]}
  derived: {grains.n: "10**10**10"}
measure: {block_steps: 500, n_blocks: 4, transient_steps: 500, sample_steps: 250}
