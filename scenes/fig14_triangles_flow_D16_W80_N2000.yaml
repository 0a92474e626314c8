# Figs. 14-15 for triangles (Sec. IV E: the triangles' kinetic-energy maps are "essentially the same"
# as the disks'): the paper's triangular grains (spacing 1.6 r_c, gamma_n = 2, g = 1, no transverse
# force; grain diameter d = 3.196 sigma) flowing with the normal recycling (continuous feed), W = 80
# sigma = 25 d = 5 D, D = 16 sigma = 5 d (the paper's fitted range D/d >= 5), N = 2000 (the paper's
# 7800 reduced to run in about twelve minutes of one core; the surface settles 32 d = 1.3 W above the
# base). Dumped every
# 250 steps with velocities and molecule ids (the rotational energy comes from the member disks'
# velocities and the grain's moment of inertia):
#   python reproduction/fig09_fields.py --triangles
name: fig14_triangles_flow_D16_W80_N2000
grains: {model: triangle, n: 2000}
container: {width: 80, hole: 16}
protocol:
  fill: {packing: 0.45}
  flow: {mode: recycle, steps: 60000}
outputs:
  thermo: 1000
  dump: {every: 250, phases: [flow], columns: [id, type, mol, x, y, z, vx, vy, vz]}
