# Fig. 10 (Sec. IV C): pressure against depth in piles of circular grains at rest, virial and side-wall
# estimates, for three container widths with the same head (N = 50 W: the settled height is about 46 d
# for each), five seeds per width (the paper: "the average of five runs ... different random initial
# conditions"; error bars = spread between runs). Hole plugged (D = 4 d), no flow; the settle phase is
# dumped with forces and stress, and the container disks' forces and stress (outputs.wall_forces):
#   python reproduction/fig10_pressure_rest.py
name: fig10_pressure_rest_disks
scene:
  name: fig10
  grains: {model: disk, n: 2500}
  container: {width: 50, hole: 4}
  protocol:
    flow: {mode: none}
  outputs:
    dump: {every: 1000, phases: [settle], columns: [id, type, x, y, z, vx, vy, vz, fx, fy, stress]}
    wall_forces: true
sweep:
  grid:
    container.width: [16, 30, 50]
    seed: [1, 2, 3, 4, 5]
  derived:
    grains.n: "round(50 * container.width)"
  name: "W{container.width:g}_s{seed}"
run: {ranks: 1, settle_once: false}
analysis:
  error_budget: false
  figures: false
