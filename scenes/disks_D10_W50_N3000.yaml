# The paper's circular-grain silo (Sec. IV A, Figs. 2-4): continuous feed.
name: disks_D10_W50_N3000
grains: {model: disk, n: 3000}
container: {width: 50, hole: 10}
protocol:
  flow: {mode: recycle, steps: 100000}
outputs:
  thermo: 1000
  dump: {every: 1000, columns: [id, type, x, y, z, vx, vy, vz, omegaz]}
