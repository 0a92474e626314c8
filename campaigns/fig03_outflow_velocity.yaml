# The Fig. 3 open point: which average is the paper's "outflow velocity"? Circular grains, N = 3000,
# W = 50 d (the Fig. 2 set-up), D/d = 6..18 in steps of 2, continuous feed, the paper's protocol (a
# transient of 2e4 steps, then ten blocks of 1e4 steps; one pile settled once), dumped every 200 steps
# so that the velocities of the grains inside the hole region can be averaged
# (silo_lmp.analysis.HoleVelocity) next to the exit log's crossing mean:
#   python reproduction/fig03_outflow_velocity.py
name: fig03_outflow_velocity
scene:
  name: fig03
  grains: {model: disk, n: 3000}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 120000}
  outputs:
    thermo: 1000
    dump: {every: 200, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz]}
sweep:
  grid:
    container.hole: [6, 8, 10, 12, 14, 16, 18]
  name: "D{container.hole:g}d"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  beverloo: {min_ratio: 6, bootstrap: 200, prefixes: 2}
  error_budget: false
