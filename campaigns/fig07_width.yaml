# The paper's Fig. 7 (Hirshfeld, Radzyner & Rapaport 1997, Sec. IV B): flux against container
# width W for circular grains, D = 10 d, continuous feed, N proportional to W (a constant head:
# N = 50 W, the paper's N = 4000 at W = 80), for granular (g), rough (r), elastic (e) and
# periodic (p) side walls, and the "t" variant (no rotation, no transverse damping; granular
# walls) at every granular width. The paper's protocol (Sec. III D): settle, open, a transient
# of 2e4 steps (our standard), then ten blocks of 1e4 steps (flow 1.2e5 steps).
#   python reproduction/fig07_width.py --runs runs/fig07_width
name: fig07_width
scene:
  name: fig07
  grains: {model: disk, n: 2500}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 120000}
  outputs: {thermo: 1000}
sweep:
  zip:       # run order: the granular curve first, then t (every granular width from 20 d), r, p, e
    # W = 12 d (all curves) and t at W = 15 d are left out: the continuous feed is not steady there
    # (the column falls as a plug) and the scene check refuses them (docs/recycler.md, Narrow silos)
    curve:                [g, g, g, g, g, g, t, t, t, t, t, r, r, r, r, p, p, p, e, e]
    container.walls.type: [granular, granular, granular, granular, granular, granular,
                          granular, granular, granular, granular, granular,
                          rough, rough, rough, rough, periodic, periodic, periodic, elastic, elastic]
    grains.rotation:      [true, true, true, true, true, true, false, false, false, false, false,
                          true, true, true, true, true, true, true, true, true]
    grains.transverse:    [true, true, true, true, true, true, false, false, false, false, false,
                          true, true, true, true, true, true, true, true, true]
    container.width:      [15, 20, 30, 40, 60, 80, 20, 30, 40, 60, 80, 20, 30, 40, 60, 20, 40, 60,
                          20, 40]
  derived:
    grains.n: "round(50 * container.width)"     # N proportional to W: the same head for every W
  name: "{curve}_W{container.width:g}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  flux_vs_width: true
  error_budget: false
