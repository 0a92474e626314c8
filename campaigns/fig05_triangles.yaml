# The paper's Figs. 5-6 (Hirshfeld, Radzyner & Rapaport 1997, Sec. IV A 2): flux and exit v_y of
# rigid triangular grains (three corner disks at 1.6 r_c + a centre disk, gamma_n = 2, g = 1, no
# transverse force; lengths in sigma, grain diameter d = 2.85 r_c = 3.196 sigma) against the hole
# D/d, with W = 5 x the largest D, continuous feed, granular walls (spacing r_c). 3/2 law fitted
# over D/d >= 5 (the paper: k = 0.71), exit v_y = A (D - k d)^(1/2) with the same k.
# Reduced to fit this machine (docs/reproduction.md "Figs. 5-6"): N = 3000 instead of 7800 (head
# ~1/2 of the paper's), D/d = 4..8, transient 2e4 steps + four blocks of 1e4 (paper: ten); every
# hole opens from one settled pile per N (settle once). The same holes at N = 1000 (and D = 6 d at
# N = 2000) show how much the head reduction changes the flux.
# The paper's N = 7800 for D/d = 5..8 (added last; four blocks as the others).
# The side walls are made taller than needed (container.height): the workaround for a package
# bug since fixed (a wide, shallow triangle pile with few wall atoms stopped with "Temperature
# compute degrees of freedom < 0", docs/scenes.md); kept so that the finished runs stay valid.
#   python reproduction/fig05_triangles.py --runs runs/fig05
name: fig05_triangles
scene:
  name: fig05
  grains: {model: triangle, n: 1000}
  container: {width: 128, hole: 16, height: 300}
  protocol:
    fill: {packing: 0.4}
    flow: {mode: recycle, steps: 60000}
  outputs: {thermo: 1000}
sweep:
  zip:
    D_over_d: [6, 5, 7, 8, 4, 6, 6, 5, 7, 8, 4, 6, 5, 7, 8]
    grains.n: [1000, 1000, 1000, 1000, 1000, 2000, 3000, 3000, 3000, 3000, 3000, 7800, 7800, 7800, 7800]
  derived:
    container.hole: "D_over_d * d"
    container.width: "40 * d"           # 5 x the largest hole (8 d)
    container.height: "0.3 * grains.n"  # side walls tall enough (see below)
  name: "D{D_over_d:g}d_N{grains.n}"
run: {ranks: 1, settle_once: true}
measure: {block_steps: 10000, n_blocks: 4, transient_steps: 20000, sample_steps: 1000}
analysis:
  beverloo: {min_ratio: 5, bootstrap: 0, prefixes: 0}   # the figure script bootstraps the 3/2 law
  error_budget: false
