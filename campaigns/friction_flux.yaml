# Does the 3/2 law survive static friction? (beyond the paper, docs/friction.md.) The Fig. 2 sweep
# (campaigns/fig2_beverloo.yaml) reduced: W = 30 d, N = 1200 (head about 38 d), holes D/d = 5..10,
# transient 1e4 steps + ten blocks of 5e3 steps, with and without grains.friction_kt; one pile per
# friction setting (settle once). Beverloo fit over D/d >= 6, as in the paper.
#   python experiments/friction_experiments.py flux --out runs/friction/flux
name: friction_flux
scene:
  name: fluxf
  grains: {model: disk, n: 1200}
  container: {width: 30, hole: 8}
  protocol:
    flow: {mode: recycle, steps: 60000}
sweep:
  grid:
    grains.friction_kt: [null, 1000.0]
    container.hole: [5, 6, 7, 8, 9, 10]
  name: "kt{grains.friction_kt}_D{container.hole:g}"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 5000, n_blocks: 10, transient_steps: 10000, sample_steps: 500}
analysis: {error_budget: false, figures: false}
