# Single pass (Sec. IV E, Figs. 16-17): N = 2500, W = 50; exited grains are parked.
name: disks_single_D10_W50_N2500
grains: {model: disk, n: 2500}
container: {width: 50, hole: 10}
protocol:
  flow: {mode: single, steps: 60000}
outputs: {thermo: 1000}
