"""Checks of the pair-style benchmark's pieces in benchmarks/ (bench_pair.py and its helpers:
stiffness matching, pair variants, the silo state, LAMMPS log timings, verdicts), ~10 s.
Reduced LJ units.
"""

from __future__ import annotations

import json
import math
import os
import sys
import tempfile
from pathlib import Path

import pytest

#: the benchmark's scripts import each other by module name, as when run from benchmarks/
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import bench_pair  # noqa: E402
from silo_lmp.run_folder.lammps_log import all_runs  # noqa: E402
from pair_variants import VARIANTS, parse_candidate  # noqa: E402
from silo_state import BASE_SPACING, FALL_DEPTH, SIDE_SPACING, SiloSpec, _box_top, _wall_sites  # noqa: E402
from stiffness import WCA_CUT, match_contact, wca_force, wca_stiffness  # noqa: E402
from verdict import stats, verdict  # noqa: E402

#: relative tolerance of a central finite difference with step FD_STEP on these smooth
#: functions (truncation ~ h^2 f''' / 6 ~ 1e-10 relative, round-off ~ eps / h ~ 1e-10)
FD_STEP = 1.0e-5
FD_RTOL = 1.0e-7
#: tolerance for quantities that differ only by floating-point round-off
ROUND_OFF = 1.0e-9
#: a contact distance well inside the WCA range (sigma) and a small approach speed
R_TEST = 0.92
V_TEST = 0.01


def test_wca_force_vanishes_at_cutoff_and_slope_is_72_over_rc2():
    """Analytic limits: F(r_c) = 0 and -dF/dr(r_c) = 72 eps / r_c^2."""
    assert wca_force(WCA_CUT) == 0.0
    assert abs(wca_force(WCA_CUT * (1 - 1e-12))) < 1e-9
    r = WCA_CUT * (1 - 1e-9)
    assert wca_stiffness(r) == pytest.approx(72.0 / WCA_CUT**2, rel=1e-7)


@pytest.mark.parametrize("r", [0.8, 0.9, 1.0, 1.1])
def test_wca_stiffness_is_minus_derivative_of_force(r):
    fd = -(wca_force(r + FD_STEP) - wca_force(r - FD_STEP)) / (2 * FD_STEP)
    assert wca_stiffness(r) == pytest.approx(fd, rel=FD_RTOL)


def test_match_contact_damping_maps_to_per_mass_coefficients():
    m = match_contact(R_TEST, 1.0, 1.0, 100.0, 50.0, 0.5)
    assert m.m_eff == 0.5
    assert m.gamma_n_per_mass * m.m_eff == pytest.approx(100.0, rel=ROUND_OFF)
    assert m.gamma_t_per_mass * m.m_eff == pytest.approx(50.0, rel=ROUND_OFF)
    assert m.x_gamma_t == pytest.approx(0.5)
    assert m.k_secant == pytest.approx(wca_force(R_TEST) / (WCA_CUT - R_TEST))


def _pair_force(variant, spec, match, r, vx_rel=0.0, vy_rel=0.0):
    """Force on disk 1 (x at -r/2) from disk 2 (at +r/2) in LAMMPS, one pair style, run 0."""
    from silo_lmp.lmp import new_lammps

    lmp = new_lammps()
    try:
        lmp.commands_list(
            [
                "dimension 2", "units lj", "atom_style sphere", "atom_modify map array",
                "boundary f f p", "comm_modify vel yes",
                "region box block -5 5 -5 5 -0.5 0.5", "create_box 2 box",
                f"create_atoms 1 single {-r / 2} 0 0", f"create_atoms 1 single {r / 2} 0 0",
                f"set type * diameter {spec.diameter}", "set type * mass 1.0",
                f"set atom 1 vx {vx_rel / 2} vy {vy_rel / 2}", f"set atom 2 vx {-vx_rel / 2} vy {-vy_rel / 2}",
            ]
            + variant.commands(spec, match)
            + ["run 0 post no"]
        )
        f = lmp.numpy.extract_atom("f")
        ids = list(lmp.numpy.extract_atom("id")[:2])
        return tuple(f[ids.index(1)][:2])
    finally:
        lmp.close()


def test_tuned_styles_match_wca_slope_and_damping_in_lammps():
    """In LAMMPS itself: the linear styles' force slope at r* equals the WCA slope there, and
    their normal and (viscous-regime) tangential damping forces equal gran/wca's."""
    spec = SiloSpec()
    match = match_contact(R_TEST, spec.eps, spec.sigma, spec.gamma_n, spec.gamma_s, spec.mu)
    h = 1.0e-4  # the Hooke force is exactly linear; the WCA force is smooth (FD error ~ 1e-8 rel)
    slopes, damp_n, damp_t = {}, {}, {}
    for v in VARIANTS:
        f_lo = _pair_force(v, spec, match, R_TEST - h)[0]
        f_hi = _pair_force(v, spec, match, R_TEST + h)[0]
        # disk 1 sits at -r/2: its force is -F(r) along x
        slopes[v.name] = (f_hi - f_lo) / (2 * h)
        f0 = _pair_force(v, spec, match, R_TEST)
        fn = _pair_force(v, spec, match, R_TEST, vx_rel=V_TEST)  # approaching
        ft = _pair_force(v, spec, match, R_TEST, vy_rel=V_TEST)   # sliding, gamma_s v << mu F
        damp_n[v.name] = fn[0] - f0[0]
        damp_t[v.name] = ft[1] - f0[1]
    for name in slopes:
        assert slopes[name] == pytest.approx(match.k_n, rel=1e-6), name
        # approaching at speed V: normal damping pushes disk 1 back (-x) by gamma_n V
        assert damp_n[name] == pytest.approx(-spec.gamma_n * V_TEST, rel=ROUND_OFF), name
        assert damp_t[name] == pytest.approx(-spec.gamma_s * V_TEST, rel=ROUND_OFF), name


def test_side_walls_stay_closed_across_the_periodic_seam():
    spec = SiloSpec(width=20.0, hole=6.0)
    y_top = _box_top(30.3, 2.0)
    assert y_top == 33.0 and y_top % SIDE_SPACING == 0
    walls, plug = _wall_sites(spec, y_top)
    left = sorted(y for x, y in walls if x == 0.0)
    assert left[0] == -FALL_DEPTH
    gaps = [b - a for a, b in zip(left, left[1:])] + [left[0] + (y_top + FALL_DEPTH) - left[-1]]
    assert max(gaps) == pytest.approx(SIDE_SPACING)
    base = sorted(x for x, y in walls + plug if y == 0.0)
    assert max(b - a for a, b in zip(base, base[1:])) <= BASE_SPACING + ROUND_OFF
    # without the plug, the disks flanking the hole are D apart (centre to centre)
    open_base = sorted(x for x, y in walls if y == 0.0)
    assert max(b - a for a, b in zip(open_base, open_base[1:])) == pytest.approx(spec.hole)


def test_verdict_uses_ratios_and_spread():
    ours, theirs = stats([13.0, 12.0, 12.5]), stats([10.0, 9.0, 9.5])
    v = verdict(ours, theirs, 1.3)
    assert v.ratio == pytest.approx(1.3) and v.met
    assert v.pessimistic == pytest.approx(1.2) and "within the run-to-run spread" in v.text
    assert "NOT MET (even" in verdict(stats([5.0]), stats([10.0]), 1.0).text
    assert "MET (even" in verdict(stats([20.0, 19.0]), stats([10.0, 9.0]), 1.3).text
    with pytest.raises(ValueError):
        stats([])


def test_parse_candidate_rejects_bad_input():
    c = parse_candidate("build/x.so=gran/wca/fast")
    assert (c.plugin, c.style) == ("build/x.so", "gran/wca/fast")
    for bad in ("build/x.so", "=gran/wca/x", "build/x.so=gran/wca"):
        with pytest.raises(ValueError, match="--candidate"):
            parse_candidate(bad)


def test_log_parser_reads_every_run():
    from silo_lmp.lmp import new_lammps

    with tempfile.TemporaryDirectory() as d:
        log = os.path.join(d, "log")
        lmp = new_lammps(["-log", log, "-screen", "none"])
        lmp.commands_list(["units lj", "dimension 2", "lattice sq 0.8", "boundary p p p",
                           "region b block 0 5 0 5 -0.5 0.5", "create_box 1 b", "create_atoms 1 box",
                           "mass 1 1", "pair_style lj/cut 2.5", "pair_coeff 1 1 1 1",
                           "fix 1 all nve", "run 7", "run 11"])
        lmp.close()
        runs = all_runs(open(log).read())
    assert [r.steps for r in runs] == [7, 11]
    assert all(r.atoms == 25 and r.procs == 1 and "Pair" in r.sections for r in runs)
    assert all(r.neighbors > 0 and r.loop_time > 0 for r in runs)


def test_bench_pair_runs_end_to_end_on_a_tiny_silo(tmp_path):
    out = tmp_path / "r.json"
    rc = bench_pair.main(["--grains", "150", "--width", "12", "--hole", "4", "--steps", "100",
                          "--kernel-steps", "50", "--warmup", "50", "--repeats", "1",
                          "--settle-steps", "500", "--flow-steps", "100", "--json", str(out)])
    assert rc == 0
    res = json.loads(out.read_text())
    names = {g["other"] for g in res["goals"]}
    assert names == {"granular", "gran/hooke"}
    runs = res["runs"]
    assert len(runs) == 3
    # every style ran the same atoms from the same state through the same frozen kernel run
    assert len({r["flow"]["atoms"] for r in runs}) == 1
    assert len({r["kernel"]["neighbors"] for r in runs}) == 1
    assert all(math.isfinite(g["ratio"]) and g["ratio"] > 0 for g in res["goals"])


def _fake_run(style, steps_per_s, cpu_use):
    from silo_lmp.run_folder.lammps_log import RunTiming
    from timing import StyleRun

    t = RunTiming(loop_time=1000.0 / steps_per_s, steps=1000, atoms=10, procs=1, threads=1,
                  cpu_use=cpu_use, sections={"Pair": 0.5 * 1000.0 / steps_per_s}, neighbors=5, builds=1)
    return StyleRun(style, t, t, 0.0, 0, 0, 0.0, 0.0)


def test_descheduled_repeats_are_left_out_of_wall_clock_rates_only():
    runs = [_fake_run("a", 100.0, 99.0), _fake_run("a", 40.0, 40.0)]
    wall = bench_pair.METRICS["flow"][2]
    assert [r.flow.steps_per_s for r in bench_pair.undisturbed(runs, wall)] == [100.0]
    assert len(bench_pair.undisturbed(runs, None)) == 2
    # no undisturbed repeat at all: keep them all rather than report nothing
    assert len(bench_pair.undisturbed(runs[1:], wall)) == 1
