# Fig. 7 "t" curves: no grain rotation and no transverse damping.
name: disks_D10_W50_norotation
grains: {model: disk, n: 2500, rotation: false, transverse: false}
container: {width: 50, hole: 10}
protocol:
  flow: {mode: recycle, steps: 100000}
outputs: {thermo: 1000}
