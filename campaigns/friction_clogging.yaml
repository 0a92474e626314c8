# Clogging with static friction (beyond the paper, docs/friction.md): disks with
# grains.friction_kt = 1000, W = 20 d, N = 400 (continuous feed, constant head), holes D/d = 2..8
# (finer steps of 0.25 d where jams become rare), 300 time units of flow each.
# A jam (no exit for protocol.flow.jam_time = 2 time units) is restarted by a random kick to the
# grains near the hole (protocol.flow.unjam), so each run gives many avalanches (grains between
# jams) and times to jam. One pile settled once for every hole.
#   python experiments/friction_experiments.py clogging --out runs/friction/clogging
name: friction_clogging
scene:
  name: clog
  grains: {model: disk, n: 400, friction_kt: 1000.0}
  container: {width: 20, hole: 4}
  protocol:
    flow: {mode: recycle, steps: 300000, jam_time: 2.0, unjam: {max_kicks: 100000}}
sweep:
  grid:
    container.hole: [2, 2.25, 2.5, 2.75, 3, 3.5, 4, 5, 6, 8]
  name: "D{container.hole:g}"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 10000, sample_steps: 1000}
analysis: {error_budget: false, figures: false}
