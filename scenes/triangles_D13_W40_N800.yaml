# Triangular grains with the paper's parameters (Sec. III A: spacing 1.6 r_c,
# gamma_n = 2, g = 1, no transverse force), reduced to a size that runs in
# minutes here: d = 2.85 r_c = 3.2 sigma, D = 4 d, W = 12.5 d (paper: N = 7800).
name: triangles_D13_W40_N800
grains: {model: triangle, n: 800}
container: {width: 40, hole: 12.8}
protocol:
  fill: {packing: 0.4}
  flow: {mode: recycle, steps: 50000}
outputs:
  thermo: 1000
  dump: {every: 1000, columns: [id, type, mol, x, y, z, vx, vy, vz, stress]}
