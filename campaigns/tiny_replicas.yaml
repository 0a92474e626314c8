# A tiny replicas campaign (seconds; tests and docs/campaigns.md "Replicas"): the tiny scene (150
# disks, W = 12, 5000 flow steps), two holes, four independent replicas of each (seeds 1, 1001,
# 2001, 3001: seed + 1000 r), each replica its own pile. The set analysis reports, per hole, the
# replica mean and sd against the mean per-run error (analysis/replicas.csv).
name: tiny_replicas
scene:
  name: tiny_replicas
  seed: 1
  grains: {n: 150}
  container: {width: 12, hole: 4}
  protocol:
    flow: {steps: 5000}
sweep:
  grid:
    container.hole: [3.5, 4.5]
  name: "D{container.hole:g}"
replicas: {count: 4, pile: own}
measure: {block_steps: 1000, n_blocks: 4, transient_steps: 1000, sample_steps: 250}
analysis:
  beverloo: {min_ratio: 0, bootstrap: 0, prefixes: 2}
