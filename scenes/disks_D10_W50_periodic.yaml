# Fig. 7 wall types: periodic side walls (the base stays granular), D = 10, W = 50.
name: disks_D10_W50_periodic
grains: {model: disk, n: 2500}
container:
  width: 50
  hole: 10
  walls: {type: periodic}
protocol:
  flow: {mode: recycle, steps: 100000}
outputs: {thermo: 1000}
