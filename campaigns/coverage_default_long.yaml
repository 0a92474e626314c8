# Coverage benchmark, the paper's default scene file at its own length (issue 20, items 2 and 5):
# 24 independent replicas of scenes/disks_D10_W50_N3000.yaml (the default scene with 1e5 flow
# steps), each its own pile and seed, seeds 301-324: none shared with coverage_default.yaml or
# coverage_default_file.yaml (whose 8 replicas share seeds, piles and their first 6e4 steps with
# the default set). Default measurement (blocks fitted to the run, transient detected).
#   silo-lmp campaign campaigns/coverage_default_long.yaml --out runs/coverage_default_long
name: coverage_default_long
scene: ../scenes/disks_D10_W50_N3000.yaml
sweep:
  grid:
    seed: [301, 302, 303, 304, 305, 306, 307, 308, 309, 310, 311, 312, 313, 314, 315, 316, 317, 318, 319, 320, 321, 322, 323, 324]
  name: "seed{seed}"
run: {ranks: 1, settle_once: false}
analysis:
  error_budget: true
