# Vertical coordinate periodic instead of repositioning (the Figs. 12-13 variant).
name: disks_periodic_y_D10_W30
grains: {model: disk, n: 1500}
container: {width: 30, hole: 10}
protocol:
  flow: {mode: periodic, steps: 50000}
outputs: {thermo: 1000}
