# Fig. 7 width series: D = 10, N proportional to W (N = 4000 at W = 80).
name: disks_D10_W30_N1500
grains: {model: disk, n: 1500}
container: {width: 30, hole: 10}
protocol:
  flow: {mode: recycle, steps: 100000}
outputs: {thermo: 1000}
