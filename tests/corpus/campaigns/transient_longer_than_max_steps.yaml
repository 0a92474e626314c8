# the transient is longer than the error target's cap
scene: {name: small, grains: {n: 150}, container: {width: 12, hole: 4}, protocol: {flow: {steps: 3000}}}
run: {flow: {target_error: 0.05, block_steps: 500, min_blocks: 2, max_steps: 4000}}
measure: {block_steps: 500, n_blocks: 4, transient_steps: 4000, sample_steps: 250}
