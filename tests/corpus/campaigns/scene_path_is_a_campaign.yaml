scene: transient_longer_than_flow.yaml
measure: {block_steps: 500, n_blocks: 4, transient_steps: 500, sample_steps: 250}
