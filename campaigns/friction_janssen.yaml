# Janssen test (beyond the paper, docs/friction.md): pressure against depth in piles at rest, in
# narrow containers W = 10..30 d with the same head (N = 64 W: about 60 d of settled disks), with
# and without static friction (grains.friction_kt = k_t of pair_style gran/wca friction; null = the
# paper's model), three seeds. Hole plugged throughout (flow mode none); the last settle frame of
# the grain dump and of walls.lammpstrj (the grains' forces on the wall disks) give the side-wall
# pressure profile, fitted with p(h) = p_inf (1 - exp(-h / lambda)).
#   python benchmarks/friction_experiments.py janssen --out /work/runs/friction-exp/janssen
name: friction_janssen
scene:
  name: janssen
  grains: {model: disk, n: 640}
  container: {width: 10, hole: 4}
  protocol:
    fill: {packing: 0.45}
    flow: {mode: none}
  outputs:
    dump: {every: 1000, phases: [settle], columns: [id, type, x, y, z, vx, vy, vz]}
    wall_forces: true
sweep:
  grid:
    grains.friction_kt: [null, 1000.0]
    container.width: [10, 15, 20, 30]
    seed: [1, 2, 3]
  derived:
    grains.n: "round(64 * container.width)"
  name: "W{container.width:g}_kt{grains.friction_kt}_s{seed}"
run: {ranks: 1}
analysis: {error_budget: false, figures: false}
