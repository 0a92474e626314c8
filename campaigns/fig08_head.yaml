# The paper's Fig. 8 (Hirshfeld, Radzyner & Rapaport 1997, Sec. IV C): exit v_y against the head
# (N varied at W = 50 d, D = 10 d, continuous feed, granular walls) for the paper's circular grains
# and for a simple liquid through the same hole. The liquid: the same WCA disks (Eq. 3) with
# nothing that resists sliding (no rotation, no transverse force: the Fig. 7 "t" model) and a
# weak normal damping gamma_n = 2 (the paper's own value for triangles; head-on restitution
# 0.6-0.9 instead of 0 at gamma_n = 100), settled with temporary viscous damping (Sec. III D).
# The liquid at N = 4000 is left out: it lost a grain out of the box after 6e4 flow steps, and a
# less damped liquid (gamma_n = 0.2) boils over the walls (docs/reproduction.md "Fig. 8").
# Flow: transient 2e4 steps + five blocks of 1e4 (paper: ten); a sparse flow dump (every
# 1e4 steps) gives the measured height of the flowing surface.
#   python reproduction/fig08_head.py --runs runs/fig08
name: fig08_head
scene:
  name: fig08
  grains: {model: disk, n: 2000}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 70000}
  outputs:
    thermo: 1000
    dump: {every: 10000, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz]}
sweep:
  zip:
    material:                [liquid, granular, liquid, granular, liquid, granular, liquid, granular, granular]
    grains.n:                [2000, 2000, 500, 500, 1000, 1000, 3000, 3000, 4000]
    grains.rotation:         [false, true, false, true, false, true, false, true, true]
    grains.transverse:       [false, true, false, true, false, true, false, true, true]
    grains.gamma_n:          [2, 100, 2, 100, 2, 100, 2, 100, 100]
    protocol.settle.damping: [1, 0, 1, 0, 1, 0, 1, 0, 0]
  name: "{material}_N{grains.n}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 10000, n_blocks: 5, transient_steps: 20000, sample_steps: 1000}
analysis:
  flux_vs_head: true
  error_budget: false
