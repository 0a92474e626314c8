# Janssen test (beyond the paper, docs/friction.md): pressure against depth in piles at rest, in
# narrow containers W = 10..30 d with the same head (N = 96 W: about 57 d of settled, compressed
# disks), with and without static friction (grains.friction_kt = k_t of pair_style gran/wca
# friction; null = the paper's model), three seeds. Rest: KE per grain below 1e-6 with friction
# (reached at ~17000 steps); the paper's frictionless pile never gets there (it creeps at 1e-5 to
# 1e-4 for as long as we ran it), so it is measured once below 1e-4 (10x stricter than the
# default). Hole plugged throughout (flow mode none); the last settle frame of the grain dump and
# of walls.lammpstrj (the grains' forces on the wall disks) give the side-wall pressure profile,
# fitted with p(h) = p_inf (1 - exp(-h / lambda)).
#   python experiments/friction_experiments.py janssen --out runs/friction/janssen
name: friction_janssen
scene:
  name: janssen
  grains: {model: disk, n: 960}
  container: {width: 10, hole: 4}
  protocol:
    fill: {packing: 0.45}
    settle: {max_chunks: 100}
    flow: {mode: none}
  outputs:
    dump: {every: 1000, phases: [settle], columns: [id, type, x, y, z, vx, vy, vz]}
    wall_forces: true
sweep:
  grid:
    container.width: [10, 15, 20, 30]
    seed: [1, 2, 3]
  zip:
    grains.friction_kt: [null, 1000.0]
    protocol.settle.rest_ke: [1.0e-4, 1.0e-6]
  derived:
    grains.n: "round(96 * container.width)"
  name: "W{container.width:g}_kt{grains.friction_kt}_s{seed}"
run: {ranks: 1}
analysis: {error_budget: false, figures: false}
