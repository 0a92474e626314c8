# Figs. 16-17 (Sec. IV F): single pass of circular grains, N = 2500, W = 50 (the paper's size), holes
# 5 < D < 30; exited grains are parked (no recycling). One pile settled once, every hole opened from it;
# a run stops by itself when no grain has left for a jam window (6.3 time units: the heaps against the
# walls are at rest), at the latest after 6e5 / D steps (9e4 for D = 6):
#   python reproduction/fig16_single_pass.py
name: fig16_single_pass
scene:
  name: fig16
  grains: {model: disk, n: 2500}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: single, steps: 60000}
  outputs: {thermo: 1000}
sweep:
  grid:
    container.hole: [6, 8, 10, 14, 20, 28]
  derived:
    protocol.flow.steps: "round(min(90000, 600000 / container.hole))"
  name: "D{container.hole:g}"
run: {ranks: 1, settle_once: true}
analysis:
  single_pass: {bin_time: 0.5}
  error_budget: false
