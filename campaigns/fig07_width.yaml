# The paper's Fig. 7 (Hirshfeld, Radzyner & Rapaport 1997, Sec. IV B): flux against container
# width W for circular grains, D = 10 d, continuous feed, N proportional to W (a constant head:
# N = 50 W, the paper's N = 4000 at W = 80), for granular (g), rough (r), elastic (e) and
# periodic (p) side walls, and the "t" variant (no rotation, no transverse damping; granular
# walls). Paper protocol (settle, open, blocks of 1e4 steps) shortened to fit this machine: a
# transient of 1e4 steps (the disk flux is steady after 2-5 time units, docs/validation.md) and
# four blocks instead of ten (docs/reproduction.md "Fig. 7" shows the errors).
#   python reproduction/fig07_width.py --runs runs/fig07_width
name: fig07_width
scene:
  name: fig07
  grains: {model: disk, n: 2500}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 50000}
  outputs: {thermo: 1000}
sweep:
  zip:       # run order: the granular curve first, then t, r, p, e; two rough-wall runs again with
             # another seed (the first seed's r_W30 and r_W60 stopped with NaN coordinates)
    curve:                [g, g, g, g, g, g, g, t, t, t, r, r, r, r, r, p, p, p, p, e, e, e, r, r]
    container.walls.type: [granular, granular, granular, granular, granular, granular, granular,
                           granular, granular, granular, rough, rough, rough, rough,
                           rough, periodic, periodic, periodic, periodic, elastic, elastic,
                           elastic, rough, rough]
    grains.rotation:      [true, true, true, true, true, true, true, false, false, false, true, true, true, true, true,
                           true, true, true, true, true, true, true, true, true]
    grains.transverse:    [true, true, true, true, true, true, true, false, false, false, true, true, true, true, true,
                           true, true, true, true, true, true, true, true, true]
    container.width:      [12, 15, 20, 30, 40, 60, 80, 12, 20, 40, 12, 20, 30, 40, 60, 12, 20, 40, 60, 12, 20, 40, 30, 60]
    tag:                  ["", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "", "_s2", "_s2"]
    seed:                 [12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 12345, 2, 2]
  derived:
    grains.n: "round(50 * container.width)"     # N proportional to W: the same head for every W
  name: "{curve}_W{container.width:g}{tag}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 10000, n_blocks: 4, transient_steps: 10000, sample_steps: 1000}
analysis:
  flux_vs_width: true
  error_budget: false
