# Fig. 7 wall types: rough side walls (the base stays granular), D = 10, W = 50.
name: disks_D10_W50_rough
grains: {model: disk, n: 2500}
container:
  width: 50
  hole: 10
  walls: {type: rough}
protocol:
  flow: {mode: recycle, steps: 100000}
outputs: {thermo: 1000}
