# Figs. 9, 14, 15 (Sec. IV C and IV E): a flowing silo of circular grains, W = 50, N = 4000, D = 10
# (the paper's Fig. 9 set-up), continuous feed. The flow is dumped with spin and per-atom stress every
# 250 steps for the time-averaged maps (pressure, translational and rotational kinetic energy);
# wall_forces adds walls.lammpstrj, the container disks with their per-atom stress: the wall half of
# every grain-wall pair virial, which the pressure map adds near the walls (FieldMaps(walls=...)):
#   python reproduction/fig09_fields.py
name: fig09_disks_flow_D10_W50_N4000
grains: {model: disk, n: 4000}
container: {width: 50, hole: 10}
protocol:
  flow: {mode: recycle, steps: 30000}
outputs:
  thermo: 1000
  dump: {every: 250, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz, omegaz, stress]}
  wall_forces: true
