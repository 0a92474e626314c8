# Coverage benchmark, the package's default scene (issue 20, items 2 and 5): 24 independent
# replicas of what `silo-lmp run --default` runs (scene.presets.default_scene: the paper's disks,
# N = 3000, W = 50 d, D = 10 d, granular walls, continuous feed, 6e4 flow steps, dumped every 1e3
# steps), each its own pile and seed, measured with the default protocol (blocks fitted to the
# run, transient detected). Note: scenes/disks_D10_W50_N3000.yaml is the same scene except its
# flow of 1e5 steps (coverage_default_file.yaml).
#   silo-lmp campaign campaigns/coverage_default.yaml --out runs/coverage_default
name: coverage_default
scene:
  name: default_disks_D10_W50_N3000
  grains: {model: disk, n: 3000}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 60000}
  outputs:
    thermo: 1000
    dump: {every: 1000}
sweep:
  grid:
    seed: [101, 102, 103, 104, 105, 106, 107, 108, 109, 110, 111, 112, 113, 114, 115, 116, 117, 118, 119, 120, 121, 122, 123, 124]
  name: "seed{seed}"
run: {ranks: 1, settle_once: false}
analysis:
  error_budget: true
