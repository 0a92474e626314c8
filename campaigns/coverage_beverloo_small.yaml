# Coverage benchmark, small Beverloo sweep (issue 20, items 2 and 5): the issue's own 6-hole sweep
# (disks, W = 24 d, N = 700, D = 5..10 d, settle once, transient 2e4 steps + nine blocks of 2e4)
# repeated with ten seed sets, to compare the scatter of k over seed sets with its printed error.
# Within a seed set one pile is settled (settle_once: widest hole plugged) and every hole opened
# from it, as the issue's user did; each seed set has its own pile (fill, recycler, walls).
# Beverloo fit over every hole (min_ratio 5). Run names: s<seed>_D<hole>.
#   silo-lmp campaign campaigns/coverage_beverloo_small.yaml --out runs/coverage_beverloo_small
name: coverage_beverloo_small
scene:
  name: coverage_beverloo_small
  grains: {model: disk, n: 700}
  container: {width: 24, hole: 8}
  protocol:
    flow: {mode: recycle, steps: 200000}
sweep:
  grid:
    seed: [201, 202, 203, 204, 205, 206, 207, 208, 209, 210]
    container.hole: [5, 6, 7, 8, 9, 10]
  name: "s{seed}_D{container.hole:g}"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 20000, n_blocks: 9, transient_steps: 20000, sample_steps: 1000}
analysis:
  beverloo: {min_ratio: 5, bootstrap: 1000, prefixes: 5}
  error_budget: true
