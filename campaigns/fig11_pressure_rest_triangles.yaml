# Fig. 11 (Sec. IV C): pressure against depth in a narrow container (W = 16 sigma = 5.0 d) of triangular
# grains at rest (the paper's triangle: spacing 1.6 r_c, gamma_n = 2, g = 1), virial and side-wall
# estimates, five seeds (error bars = spread between runs). N = 300 triangles (the paper gives no N for
# this figure): a pile about 5 W high (26 d). Hole plugged (D = 4 sigma), no flow; the settle phase is dumped
# with forces and stress, and the container disks' forces and stress (outputs.wall_forces):
#   python reproduction/fig10_pressure_rest.py --triangles
name: fig11_pressure_rest_triangles
scene:
  name: fig11
  grains: {model: triangle, n: 300}
  container: {width: 16, hole: 4}
  protocol:
    fill: {packing: 0.4}
    flow: {mode: none}
  outputs:
    dump: {every: 1000, phases: [settle], columns: [id, type, mol, x, y, z, vx, vy, vz, fx, fy, stress]}
    wall_forces: true
sweep:
  grid:
    seed: [1, 2, 3, 4, 5]
  name: "W16_s{seed}"
run: {ranks: 1, settle_once: false}
analysis:
  error_budget: false
  figures: false
