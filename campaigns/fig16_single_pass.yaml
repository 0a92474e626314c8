# Figs. 16-17 (Sec. IV F): single pass of circular grains, N = 2500, W = 50 (the paper's size), holes
# 5 < D < 30; exited grains are parked (no recycling). One pile settled once, every hole opened from it.
# A run ends when the discharge has ended: no grain has left for protocol.flow.jam_time = 20 time units
# (the recycler's jam window; 63 free-fall times sqrt(d/g), three times the default, because the
# heaps' last grains leave at intervals of several time units). protocol.flow.steps (600 time units)
# is only a safety cap, far beyond the ~40-150 time units the discharges take. The grains are dumped
# every 10 time units (x, v) so that the heaps left behind can be shown to be at rest:
#   python reproduction/fig16_single_pass.py
name: fig16_single_pass
scene:
  name: fig16
  grains: {model: disk, n: 2500}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: single, steps: 600000, jam_time: 20}
  outputs:
    thermo: 1000
    dump: {every: 10000, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz]}
sweep:
  grid:
    container.hole: [6, 8, 10, 14, 20, 28]
  name: "D{container.hole:g}"
run: {ranks: 1, settle_once: true}
analysis:
  single_pass: {bin_time: 0.5}
  error_budget: false
