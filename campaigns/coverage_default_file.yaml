# Coverage benchmark, the paper's default scene file (issue 20, items 2 and 5): 8 independent
# replicas of scenes/disks_D10_W50_N3000.yaml (as `silo-lmp run --default` but 1e5 flow steps),
# each its own pile and seed, with the scene's own flow length and the default measurement
# (blocks fitted to the run, transient detected).
#   silo-lmp campaign campaigns/coverage_default_file.yaml --out runs/coverage_default_file
name: coverage_default_file
scene: ../scenes/disks_D10_W50_N3000.yaml
sweep:
  grid:
    seed: [101, 102, 103, 104, 105, 106, 107, 108]
  name: "seed{seed}"
run: {ranks: 1, settle_once: false}
analysis:
  error_budget: true
