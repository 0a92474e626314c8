# Control of campaigns/friction_clogging.yaml: the same silo (W = 20 d, N = 400, continuous feed,
# jam window 2 time units, jams restarted by kicks) with the paper's frictionless disks (no
# grains.friction_kt), at the two smallest holes, 300 time units each (docs/friction.md).
#   python experiments/friction_experiments.py clogging_control --out runs/friction/clogging0
name: friction_clogging_control
scene:
  name: clog0
  grains: {model: disk, n: 400}
  container: {width: 20, hole: 4}
  protocol:
    flow: {mode: recycle, steps: 300000, jam_time: 2.0, unjam: {max_kicks: 100000}}
sweep:
  grid:
    container.hole: [2, 2.5]
  name: "D{container.hole:g}"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 10000, sample_steps: 1000}
analysis: {error_budget: false, figures: false}
