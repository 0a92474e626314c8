# The paper's Fig. 2 sweep (Hirshfeld, Radzyner & Rapaport 1997, Secs. III D and IV A): circular
# grains, N = 3000, W = 50 d, granular walls, continuous feed, holes D/d = 2..18 (d = r_c = 1, the
# clear gap between the base disks bounding the hole). Paper protocol: settle with the hole plugged,
# open it, flow 1.2e5 steps = a transient of 2e4 steps + ten blocks of 1e4 steps; the flux is the
# mean over the blocks with their standard error (from the recycler's exit log). Beverloo fit over
# D/d >= 6 (the paper excludes D <= 5 for disks). Settle once: one pile with D = 18 plugged, every hole
# opened from it (the same flux as separate settles: docs/campaigns.md). About 9 min for 13 holes on
# 2 idle cores (70 s per run).
#   silo-lmp campaign campaigns/fig2_beverloo.yaml --out runs/fig2
#   python validation/validate_beverloo.py          # the same campaign + the validation's fit variants
name: fig2_beverloo
scene:
  name: fig2
  grains: {model: disk, n: 3000}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 120000}
  outputs: {thermo: 1000}
sweep:
  grid:
    container.hole: [6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 17, 18, 2, 3, 4, 5]
  name: "D{container.hole:g}d"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  beverloo: {min_ratio: 6, bootstrap: 1000, prefixes: 5}
  error_budget: true
