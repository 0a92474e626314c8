# Coverage benchmark, error-target runs (issue 20, item 4): does stopping at an error target bias
# the flux? 30 replicas of the small scene of coverage_small.yaml (disks, W = 24 d, N = 700,
# D = 8 d, continuous feed, own pile each) with the SAME seeds 1-30 (the same piles: the comparison
# with the fixed-length runs is then also a paired one), but the flow stops at a relative flux error
# of 0.5 % (runner/blocks.py: checked after the 2e4-step transient at 5, 8, 12, 18 blocks of 2e4
# steps, n_eff >= 50). The fixed-length runs reach ~0.45 % after nine blocks, so most runs stop
# between the minimum (5 blocks) and the cap (18 blocks, max_steps = 2e4 + 18 x 2e4).
# validation/coverage.py compares the mean flux of these runs with that of coverage_small.
#   silo-lmp campaign campaigns/coverage_target.yaml --out runs/coverage_target --workers 1
name: coverage_target
scene:
  name: coverage_target
  grains: {model: disk, n: 700}
  container: {width: 24, hole: 8}
  protocol:
    flow: {mode: recycle, steps: 200000}
sweep:
  grid:
    seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
           21, 22, 23, 24, 25, 26, 27, 28, 29, 30]
  name: "seed{seed:02d}"
run:
  ranks: 1
  settle_once: false
  flow: {target_error: 0.005, block_steps: 20000, min_blocks: 5, max_steps: 380000, transient_steps: 20000}
measure: {block_steps: 20000, n_blocks: 9, transient_steps: 20000, sample_steps: 1000}
analysis:
  error_budget: true
