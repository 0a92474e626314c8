# Fig. 8, one attempt at a less viscous liquid (docs/reproduction.md "Fig. 8"): the Fig. 8 liquid
# (WCA disks, no rotation, no transverse force, settled with temporary viscous damping) with a
# 4x weaker normal damping, gamma_n = 0.5, and the recycler's re-entry speed set to 1 instead of
# the measured outflow speed (protocol.flow.entry_speed: a recycled grain enters with
# m v^2 / 2 = 0.5 instead of ~100-200), so that the recycler injects less energy at the surface.
# N = 2000 (the paper's "approximately 25" surface), dt = 5e-4 (the weakly damped liquid is not
# converged at 1e-3, see Fig. 8); transient 2e4 steps + ten blocks of 1e4 steps.
#   silo-lmp campaign campaigns/fig08_liquid_less_damped.yaml --out runs/fig08_less_damped --workers 1
name: fig08_liquid_less_damped
scene:
  name: fig08_less_damped
  grains: {model: disk, n: 2000, rotation: false, transverse: false, gamma_n: 0.5}
  container: {width: 50, hole: 10}
  dt: 0.0005
  protocol:
    settle: {damping: 1}
    flow: {mode: recycle, steps: 120000, entry_speed: 1.0}
  outputs:
    thermo: 1000
    dump: {every: 10000, phases: [flow], columns: [id, type, x, y, z, vx, vy, vz]}
sweep:
  zip:
    material: [liquid_less_damped]
  name: "{material}"
run: {ranks: 1, settle_once: false}
measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
analysis:
  error_budget: false
