# Figs. 12-13 (Secs. IV D-E): triangular grains (the paper's: spacing 1.6 r_c, gamma_n = 2, g = 1, no
# transverse force) flowing with the paper's other recycling: no repositioning, the vertical coordinate
# is periodic. Reduced from the paper's N = 7800 to N = 1500, W = 64 sigma = 20 d = 4 D (the paper: walls
# negligible for W > 4 D), D = 16 sigma = 5 d: the size check of docs/reproduction.md, Figs. 12-13, against
# fig12_triangles_periodic_D16_W80_N6000.yaml (W = 5 D, the paper's triangle geometry).
# Dumped every 200 steps with stress: the stress snapshot (Fig. 12) and the trajectories (Fig. 13):
#   python reproduction/fig12_triangles_stress_paths.py --scene fig12_triangles_periodic_D16_W64_N1500.yaml --tag N1500
name: fig12_triangles_periodic_D16_W64_N1500
grains: {model: triangle, n: 1500}
container: {width: 64, hole: 16}
protocol:
  fill: {packing: 0.45}
  flow: {mode: periodic, steps: 30000}
outputs:
  thermo: 1000
  dump: {every: 200, phases: [flow], columns: [id, type, mol, x, y, z, vx, vy, vz, stress]}
