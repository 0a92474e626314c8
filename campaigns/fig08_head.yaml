# The paper's Fig. 8 (Hirshfeld, Radzyner & Rapaport 1997, Sec. IV C): exit v_y against the head
# (N varied at W = 50 d, D = 10 d, continuous feed, granular walls) for the paper's circular grains
# and for a simple liquid through the same hole. The liquid: the same WCA disks (Eq. 3) with
# nothing that resists sliding (no rotation, no transverse force: the Fig. 7 "t" model) and a
# weak normal damping gamma_n = 2 (the paper's own value for triangles; head-on restitution
# 0.6-0.9 instead of 0 at gamma_n = 100), settled with temporary viscous damping (Sec. III D).
# The paper's protocol: transient 2e4 steps + ten blocks of 1e4 steps (flow 1.2e5 steps); a
# sparse flow dump (every 1e4 steps) gives the measured height of the flowing surface.
# The liquid at N = 4000 runs at dt = 5e-4 (it lost a grain at dt = 1e-3): in the flow the
# settling damping is off, and for these weakly damped grains the stability check's impact limit
# without it is 7.4e-4 at N = 4000 (docs/reproduction.md "Fig. 8"); the liquid at N = 3000 runs
# at both time steps (liquid_dt_check_N3000) to show what the smaller step changes (measured: it
# changes the liquid's exit speed by 23 %, so reproduction/fig08_head.py fits only the runs at the
# base dt and draws the dt = 5e-4 runs apart). Runs at dt = 5e-4 keep the step counts, so their
# blocks are 5 time units long instead of 10. The liquid's whole series at dt = 5e-4 (N = 500-2000
# added: liquid_half_dt) gives its law at the smaller step, and N = 3000 at dt = 2.5e-4
# (liquid_quarter_dt, blocks of 2.5 time units) checks whether 5e-4 is converged.
#   python reproduction/fig08_head.py --runs runs/fig08
name: fig08_head
scene:
  name: fig08
  grains: {model: disk, n: 2000}
  container: {width: 50, hole: 10}
  protocol:
    flow: {mode: recycle, steps: 120000}
  outputs:
    thermo: 1000
    dump: {every: 10000, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz]}
sweep:
  zip:       # run order: the liquid at N = 4000 first (the open question), then the grains, the
             # liquid at dt = 1e-3, and the time-step check last
    material:                [liquid, granular, granular, granular, granular, granular, liquid, liquid,
                              liquid, liquid, liquid_dt_check, liquid_half_dt, liquid_half_dt, liquid_half_dt,
                              liquid_quarter_dt]
    grains.n:                [4000, 500, 1000, 2000, 3000, 4000, 500, 1000, 2000, 3000, 3000, 500, 1000, 2000, 3000]
    dt:                      [0.0005, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.001, 0.0005,
                              0.0005, 0.0005, 0.0005, 0.00025]
    grains.rotation:         [false, true, true, true, true, true, false, false, false, false, false, false, false,
                              false, false]
    grains.transverse:       [false, true, true, true, true, true, false, false, false, false, false, false, false,
                              false, false]
    grains.gamma_n:          [2, 100, 100, 100, 100, 100, 2, 2, 2, 2, 2, 2, 2, 2, 2]
    protocol.settle.damping: [1, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1]
  name: "{material}_N{grains.n}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  flux_vs_head: true
  error_budget: false
