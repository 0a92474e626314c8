"""The dissipation tally of ``pair_style gran/wca`` (``compute dissipation/atom``,
docs/pair_gran_wca.md "Dissipation") against independent calculations:

* a head-on collision: the dissipated energy equals the kinetic energy the pair lost, and
  the analytic-restitution value (1 - e^2) m_red v0^2 / 2 with e from an independent
  integration of the two-body normal equation (tests/support/reference_wca.py);
* a sliding contact at the Coulomb cap: power = mu F_n |v_t| (F_n from Eq. 3 written here),
  below the cap gamma_s |v_t|^2; with static friction the spring's slip carries mu F_n |v_t|;
* a damped cluster: the energy lost equals the tally (exactly with damping alone; to the Verlet
  error of the repulsion with it), in one run and in runs of 25 steps (set-ups);
* tally off: the forces are bit-identical with and without the compute.

Reduced LJ units (epsilon = sigma = m = 1).  Fixed seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import WCA_CUT, Disks, dense_lattice, per_atom, per_atom_compute, setup_commands, write_data

from support import reference_wca as ref

DT = 1.0e-3
#: share of the impact energy an overdamped pair may still hold (as WCA energy) at the end
OVERDAMPED_REMAINING = 1.0e-4
#: moment of inertia factor of fix nve/sphere disc (I = 0.5 m r^2)
DISC = 0.5


def kinetic(lmp):
    v, w, r = per_atom(lmp, "v"), per_atom(lmp, "omega"), per_atom(lmp, "radius")
    return 0.5 * np.sum(v * v) + 0.5 * np.sum(DISC * r**2 * w[:, 2] ** 2)


def total_energy(lmp):
    """Kinetic (translational + rotational) plus pair energy; the deck sets thermo_modify norm no
    before its first run (so the pair energy is the total, evaluated at the last step)."""
    return kinetic(lmp) + lmp.get_thermo("pe")


def dissipated(lmp, cid="d"):
    """Global sum of column 5 (energy dissipated since the compute was defined)."""
    return float(per_atom_compute(lmp, cid, 5)[:, 4].sum())


def two_disks(x1, x2, v1, v2, w1=0.0, w2=0.0, box=10.0):
    x = np.array([[*x1, 0.0], [*x2, 0.0]])
    v = np.array([[*v1, 0.0], [*v2, 0.0]])
    omega = np.array([[0.0, 0.0, w1], [0.0, 0.0, w2]])
    b = np.array([[-box, box], [-box, box], [-0.5, 0.5]])
    return Disks(x, v, omega, b)


@pytest.mark.parametrize("gamma_n,v0", [(2.0, 1.0), (10.0, 3.0), (10.0, 0.3)])
def test_head_on_dissipation_is_kinetic_energy_lost(tmp_path, make_lammps, gamma_n, v0):
    gap = 0.01
    d = two_disks((-0.5 * (WCA_CUT + gap), 0.0), (0.5 * (WCA_CUT + gap), 0.0), (0.5 * v0, 0.0),
                  (-0.5 * v0, 0.0))
    lmp = make_lammps()
    lmp.commands_list(setup_commands(write_data(tmp_path / "two.data", d),
                                     [f"1 1 1.0 1.0 {gamma_n} 100 0.5"])
                      + ["compute d all dissipation/atom", "fix nve all nve/sphere disc",
                         "fix 2d all enforce2d", f"timestep {DT}", "thermo_modify norm no", "run 0"])
    e0 = total_energy(lmp)
    # run until the pair has separated (or come to rest) and stays apart
    for _ in range(200):
        lmp.command("run 100 pre no post no")
        x = per_atom(lmp, "x")
        vrel = per_atom(lmp, "v")[0, 0] - per_atom(lmp, "v")[1, 0]
        if x[1, 0] - x[0, 0] > WCA_CUT + 0.05 or abs(vrel) < 1e-9:
            break
    e1 = total_energy(lmp)
    lost = e0 - e1
    tally = per_atom_compute(lmp, "d", 5)[:, 4]
    # half to each grain
    assert tally[0] == pytest.approx(tally[1], rel=1e-12)
    # the discrete dynamics' energy loss: only the O(dt^2) Verlet error of the WCA part remains
    assert tally.sum() == pytest.approx(lost, rel=2e-4, abs=1e-9), (tally.sum(), lost)
    # analytic: (1 - e^2) m_red v0^2 / 2, e from the independent two-body integration; the
    # damping force jumps at r_c, so e is off by up to 4 gamma_n dt (test_pair_gran_wca_dynamics);
    # an overdamped pair (e = 0) still holds a little WCA energy when the loop stops (it creeps
    # apart): OVERDAMPED_REMAINING of the impact energy
    e = ref.head_on_restitution(v0, gamma_n)
    exact = 0.5 * 0.5 * v0**2 * (1.0 - e**2)
    tol = 0.5 * 0.5 * v0**2 * (2.0 * e * 4.0 * gamma_n * DT + OVERDAMPED_REMAINING)
    assert tally.sum() == pytest.approx(exact, abs=tol), (tally.sum(), exact, e)
    print(f"gamma_n={gamma_n} v0={v0}: tally {tally.sum():.6g}, lost {lost:.6g}, analytic {exact:.6g}")


def wca_force(r):
    f, _ = ref.wca_force_energy(r, 1.0, 1.0)
    return float(f)


@pytest.mark.parametrize("dv,w1,w2,capped", [(3.0, 0.0, 0.0, True), (0.4, 2.0, -0.5, True),
                                             (0.02, 0.0, 0.0, False), (0.05, 0.03, 0.01, False)])
def test_sliding_contact_power(tmp_path, make_lammps, dv, w1, w2, capped):
    """Two disks at r = 1 (no normal motion) sliding along y with spins: v_t = dv - (r/2)(w1 + w2)
    (docs/pair_gran_wca.md sign convention).  At the set-up evaluation (velocities unchanged,
    so column 4 = 1 + 2 + 3)."""
    r, gs, mu = 1.0, 100.0, 0.5
    d = two_disks((-0.5 * r, 0.0), (0.5 * r, 0.0), (0.0, 0.5 * dv), (0.0, -0.5 * dv), w1, w2)
    lmp = make_lammps()
    lmp.commands_list(setup_commands(write_data(tmp_path / "s.data", d), [f"1 1 1.0 1.0 100 {gs} {mu}"])
                      + ["compute d all dissipation/atom", f"timestep {DT}", "run 0"])
    out = per_atom_compute(lmp, "d", 5)
    # disk 1 is at -x: n = x1 - x2 along -x, s = z x n along -y; v_ij . s = -(dv) ... |v_t| only
    # matters: |v_ij . s - (r/2)(w1 + w2)| with v_ij . s = -dv
    vt = abs(-dv - 0.5 * r * (w1 + w2))
    fn = wca_force(r)
    expect = mu * fn * vt if capped else gs * vt**2
    assert (mu * fn < gs * vt) == capped
    assert out[:, 1].sum() == pytest.approx(expect, rel=1e-12)
    assert out[0, 1] == pytest.approx(out[1, 1], rel=1e-12)
    assert np.all(out[:, 0] == 0.0) and np.all(out[:, 2] == 0.0)    # no normal motion, no spring
    assert out[:, 3].sum() == pytest.approx(expect, rel=1e-12)


def test_friction_spring_slip_at_cap(tmp_path, make_lammps):
    """Static friction, two disks held at r = 1 (no integrator: positions and velocities stay),
    sliding at |v_t| = 0.5: once the spring reaches the Coulomb limit the loss per step is
    mu F_n |v_t| (the spring's slip); before, while it loads, nothing is lost but O(dt^2)."""
    r, mu, kt, vt = 1.0, 0.5, 2000.0, 0.5
    d = two_disks((-0.5 * r, 0.0), (0.5 * r, 0.0), (0.0, 0.5 * vt), (0.0, -0.5 * vt))
    lmp = make_lammps()
    lmp.commands_list(setup_commands(write_data(tmp_path / "f.data", d), [f"1 1 1.0 1.0 100 0 {mu}"],
                                     pair_style=f"gran/wca friction {kt}")
                      + ["atom_modify sort 0 0", "compute d all dissipation/atom", f"timestep {DT}",
                         "run 0"])
    fcap = mu * wca_force(r)
    steps_to_cap = int(np.ceil(fcap / kt / (vt * DT)))
    lmp.command(f"run {steps_to_cap + 5}")
    out = per_atom_compute(lmp, "d", 5)
    assert out[:, 2].sum() == pytest.approx(fcap * vt, rel=1e-9)
    assert abs(out[:, 1].sum()) <= 1e-9 * fcap * vt    # the capped force is all spring
    assert out[0, 2] == pytest.approx(out[1, 2], rel=1e-12)
    # energy: sliding at the cap for n steps dissipates fcap vt n dt (minus the loading phase)
    e_before = dissipated(lmp)
    lmp.command("run 100")
    assert dissipated(lmp) - e_before == pytest.approx(fcap * vt * 100 * DT, rel=1e-9)


def cluster(tmp_path, make_lammps, coeff, extra=()):
    disks = dense_lattice(np.random.default_rng(77), 12, 12, margin=1.0, w_scale=5.0)
    disks.v -= disks.v.mean(axis=0)
    lmp = make_lammps()
    lmp.commands_list(setup_commands(write_data(tmp_path / "cluster.data", disks), [coeff], boundary="s s p")
                      + list(extra) + ["fix nve all nve/sphere disc", "fix 2d all enforce2d",
                                       f"timestep {DT}", "thermo_modify norm no", "run 0"])
    return lmp


#: (pair_coeff, relative tolerance): with epsilon = 0 only the damping acts, so the energy lost is
#: exactly the tally (round-off); with the WCA repulsion the Verlet error of the conservative part
#: remains (measured 4.5e-4 and 2.6e-4 of the energy lost from this compressed start; undamped,
#: the same start keeps its energy to 1e-4)
CLUSTER_CASES = [("1 1 0.0 1.0 10 0 0", 1e-11), ("1 1 0.0 1.0 100 100 0.5", 1e-11),
                 ("1 1 1.0 1.0 10 0 0", 1e-3), ("1 1 1.0 1.0 100 100 0.5", 1e-3)]


@pytest.mark.parametrize("coeff,rtol", CLUSTER_CASES)
@pytest.mark.parametrize("chunk", [500, 25])
def test_cluster_energy_lost_equals_tally(tmp_path, make_lammps, coeff, rtol, chunk):
    """A damped, spinning, shrink-wrapped cluster (the paper's damping; normal damping only; with and
    without the repulsion), 500 steps in runs of ``chunk`` (each run's set-up evaluation acts in one
    half-kick only): E(0) - E(t) equals the tallied energy."""
    lmp = cluster(tmp_path, make_lammps, coeff, ["compute d all dissipation/atom"])
    e0 = total_energy(lmp)
    for _ in range(500 // chunk):
        lmp.command(f"run {chunk}")
    lost = e0 - total_energy(lmp)
    tally = dissipated(lmp)
    assert lost > 0.3 * e0
    assert tally == pytest.approx(lost, rel=rtol), (tally, lost)
    print(f"{coeff}, runs of {chunk}: lost {lost:.10g}, tally {tally:.10g} ({tally / lost - 1:+.2e})")


def test_power_column_is_the_step_work(tmp_path, make_lammps):
    """Column 4 (power at the step, integrator-consistent) averaged over the 200 steps of one run,
    times the run's length, is the run's tally of column 5 up to half a step at each end (each
    evaluation's work is counted at its step in column 4, over its two half-kicks in column 5); the
    evaluation-velocity power (columns 1 + 2) misses by O(gamma dt / m)."""
    from lammps import LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR

    lmp = cluster(tmp_path, make_lammps, "1 1 0.0 1.0 10 0 0", [
        "compute d all dissipation/atom", "compute p4 all reduce sum c_d[4] c_d[1] c_d[2]"])
    # past the first collapse (the power falls by ~8 % per step there), so that half a step at
    # each end of the window is small
    lmp.commands_list(["run 400", "fix avg all ave/time 1 200 200 c_p4[1] c_p4[2] c_p4[3]"])
    e_start = dissipated(lmp)
    lmp.command("run 200")
    e_run = dissipated(lmp) - e_start
    avg = [lmp.extract_fix("avg", LMP_STYLE_GLOBAL, LMP_TYPE_VECTOR, k) for k in range(3)]
    col4 = avg[0] * 200 * DT
    naive = (avg[1] + avg[2]) * 200 * DT
    assert col4 == pytest.approx(e_run, rel=5e-3)    # measured 1.6e-3
    print(f"column 4: {col4 / e_run - 1:+.2e}, evaluation-velocity power {naive / e_run - 1:+.2e}")


def test_tally_off_leaves_forces_unchanged(tmp_path, make_lammps):
    """The same run with and without the compute: identical positions (the tally only reads)."""
    runs = []
    for extra in ([], ["compute d all dissipation/atom"]):
        lmp = cluster(tmp_path, make_lammps, "1 1 1.0 1.0 100 100 0.5", extra)
        lmp.command("run 300")
        runs.append(per_atom(lmp, "x"))
    assert np.array_equal(runs[0], runs[1])


def test_compute_needs_gran_wca(tmp_path, make_lammps):
    d = two_disks((-0.6, 0.0), (0.6, 0.0), (0.0, 0.0), (0.0, 0.0))
    lmp = make_lammps()
    lmp.commands_list(setup_commands(write_data(tmp_path / "x.data", d), ["1 1 1.0 1.0 1.12"],
                                     pair_style="lj/cut 1.12"))
    with pytest.raises(Exception, match="dissipation/atom needs pair_style gran/wca"):
        lmp.command("compute d all dissipation/atom")
