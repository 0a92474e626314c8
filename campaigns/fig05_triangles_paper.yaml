# The paper's Figs. 5-6 at the paper's size and protocol (Hirshfeld, Radzyner & Rapaport 1997,
# Secs. III D and IV A 2): rigid triangles (three corner disks at 1.6 r_c + a centre disk,
# gamma_n = 2, g = 1, no transverse force; grain diameter d = 2.85 r_c = 3.196 sigma), N = 7800,
# W = 40 d = 5 x the largest hole, D/d = 5..8 (the fitted range), continuous feed, granular walls,
# transient 2e4 steps + TEN blocks of 1e4 steps (the paper's protocol). Every hole opens from one
# settled pile (settle once). The base scene is campaigns/fig05_triangles.yaml's (same pile key:
# its N = 7800 pile can be reused by copying DIR/piles), only the flow is longer.
# campaigns/fig05_triangles.yaml keeps the reduced-head checks (N = 1000-3000, four blocks).
#   python reproduction/fig05_triangles.py --paper
name: fig05_triangles_paper
scene:
  name: fig05
  grains: {model: triangle, n: 7800}
  container: {width: 128, hole: 16, height: 2340}  # = the derived 0.3 N
  protocol:
    fill: {packing: 0.4}
    flow: {mode: recycle, steps: 120000}   # 2e4 transient + 10 blocks of 1e4
  outputs: {thermo: 1000}
sweep:
  zip:
    D_over_d: [5, 6, 7, 8]
  derived:
    container.hole: "D_over_d * d"
    container.width: "40 * d"           # 5 x the largest hole (8 d)
    container.height: "0.3 * grains.n"  # as campaigns/fig05_triangles.yaml (same pile)
  name: "D{D_over_d:g}d_N7800"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  beverloo: {min_ratio: 5, bootstrap: 0, prefixes: 0}   # the figure script bootstraps the 3/2 law
  error_budget: false
