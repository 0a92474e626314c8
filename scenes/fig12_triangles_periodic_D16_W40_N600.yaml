# Figs. 12-13 (Secs. IV D-E), the smallest size check: the paper's triangles (spacing 1.6 r_c,
# gamma_n = 2, g = 1, no transverse force) flowing with the paper's other recycling for these two
# figures (no repositioning, the vertical coordinate is periodic), N = 600, W = 40 sigma = 12.5 d = 2.5 D,
# D = 16 sigma = 5 d. The reduced-size check of docs/reproduction.md, Figs. 12-13, against
# fig12_triangles_periodic_D16_W80_N6000.yaml (W = 5 D, the paper's triangle geometry):
#   python reproduction/fig12_triangles_stress_paths.py --scene fig12_triangles_periodic_D16_W40_N600.yaml --tag N600
name: fig12_triangles_periodic_D16_W40_N600
grains: {model: triangle, n: 600}
container: {width: 40, hole: 16}
protocol:
  fill: {packing: 0.45}
  flow: {mode: periodic, steps: 30000}
outputs:
  thermo: 1000
  dump: {every: 200, phases: [flow], columns: [id, type, mol, x, y, z, vx, vy, vz, stress]}
