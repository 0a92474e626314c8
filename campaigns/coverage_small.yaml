# Coverage benchmark, small scene (issue 20, items 2 and 5): 30 independent replicas of one small
# silo, to check whether the per-run flux errors hold against the replica scatter. Disks (the
# paper's grain model), W = 24 d, N = 700, D = 8 d, continuous feed. Every replica is its own pile:
# settle_once false and its own seed (the fill and the recycler draw from it).
# Flow 2e5 steps = a transient of 2e4 steps + nine blocks of 2e4 steps. About 25 s per run on one core.
#   silo-lmp campaign campaigns/coverage_small.yaml --out runs/coverage_small
name: coverage_small
scene:
  name: coverage_small
  grains: {model: disk, n: 700}
  container: {width: 24, hole: 8}
  protocol:
    flow: {mode: recycle, steps: 200000}
sweep:
  grid:
    seed: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 19, 20,
           21, 22, 23, 24, 25, 26, 27, 28, 29, 30]
  name: "seed{seed:02d}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 20000, n_blocks: 9, transient_steps: 20000, sample_steps: 1000}
analysis:
  error_budget: true
