# Figs. 12-13 (Secs. IV D-E) at the paper's triangle geometry W = 5 D: triangular grains (Secs. II B and
# III D: corner spacing 1.6 r_c, gamma_n = 2, g = 1, no transverse force) flowing with the paper's other
# recycling for these two figures: no repositioning, the vertical coordinate is periodic.
# W = 80 sigma = 25 d = 5 D, D = 16 sigma = 5 d. N = 6000, reduced from the paper's triangle runs'
# N = 7800 (Sec. IV A 2; the paper gives no size for Fig. 12): N = 7800 costs ~2.3e5 steps at
# ~8.5 ms each (~32 min of one core, mostly the fall of the fill), more than the time this machine had.
# Settling as Sec. III D: the grains fall with the hole plugged under a temporary viscous damping (the
# triangle default, protocol.settle.damping = 0.1) until practically all kinetic energy is gone. The
# random fill (packing 0.45 of circumscribed circles) is ~5 x the pile's height, so the fall alone
# takes ~1e5 steps: up to 3e5 settling steps allowed.
# Dumped every 200 steps with stress: the stress snapshot (Fig. 12) and the trajectories (Fig. 13):
#   python reproduction/fig12_triangles_stress_paths.py
name: fig12_triangles_periodic_D16_W80_N6000
grains: {model: triangle, n: 6000}
container: {width: 80, hole: 16}
protocol:
  fill: {packing: 0.45}
  settle: {max_chunks: 300}
  flow: {mode: periodic, steps: 30000}
outputs:
  thermo: 1000
  dump: {every: 200, phases: [flow], columns: [id, type, mol, x, y, z, vx, vy, vz, stress]}
