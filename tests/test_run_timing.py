"""LAMMPS's timer breakdown: the log reader (run_folder.lammps_log) on committed LAMMPS logs, the per-phase
sums in summary.json against an independent sum over a real run's log, and the end summary's time lines."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from silo_lmp.run_folder import RunSummary
from silo_lmp.run_folder.lammps_log import RunTimings, all_runs, runs_by_phase, runs_in, sum_runs
from silo_lmp.run_folder.log_lines import HOLE_OPENED, RESUMED, SETTLE_START
from silo_lmp.runner import run_scene
from silo_lmp.runner.recap import recap, time_lines
from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene

from support.timing import assert_matches, between, independent_sums

LOGS = Path(__file__).parent / "lammps_logs"


def _log(name: str) -> str:
    return (LOGS / name).read_text()


# -- the reader on committed logs ----------------------------------------------------------------------------
def test_one_rank_log_every_report_and_its_breakdown():
    runs = all_runs(_log("log_1rank_check.lammps"))
    # run 0, run 300, then run 250 every 100 post no: 100 + 100 (loop time only) + 50 (full report)
    assert [r.steps for r in runs] == [0, 300, 100, 100, 50]
    assert [r.has_breakdown for r in runs] == [True, True, False, False, True]
    r = runs[1]
    assert (r.loop_time, r.procs, r.atoms, r.threads, r.cpu_use) == (0.0156034, 1, 400, 1, 91.7)
    assert r.sections == {"Pair": 0.010128, "Neigh": 0.0027312, "Comm": 0.0008364, "Output": 7.8627e-05,
                          "Modify": 0.0013285, "Other": 0.0005003}
    assert r.percent["Pair"] == 64.91 and r.percent["Other"] == 3.21
    assert (r.neighbors, r.builds, r.dangerous) == (3672, 26, 0)
    # LAMMPS's %total is avg / loop time; its Other row is what the other sections leave of the loop
    for n, t in r.sections.items():
        assert r.percent[n] == pytest.approx(100 * t / r.loop_time, abs=0.006)
    assert sum(r.sections.values()) == pytest.approx(r.loop_time, rel=1e-4)
    # the setup's build is not counted: run 0 has none
    assert runs[0].builds == 0 and runs[0].sections["Other"] == runs[0].loop_time
    skipped = runs[2]
    assert skipped.sections == {} and skipped.builds == -1 and skipped.dangerous is None
    assert skipped.cpu_use != skipped.cpu_use   # nan: not printed


def test_log_without_dangerous_builds_and_with_zero_cpu_use():
    runs = all_runs(_log("log_1rank_nocheck.lammps"))
    assert [r.steps for r in runs] == [0, 300, 100, 100, 50]
    assert all(r.dangerous is None for r in runs)            # "Dangerous builds not checked"
    assert runs[0].cpu_use == 0.0 and runs[1].builds == 300  # check no: a build every step
    ph = sum_runs(runs)
    assert ph.dangerous_builds is None and ph.builds_per_1000_steps == pytest.approx(1000.0)
    # 0.0 % CPU of a 3 us run 0 is no measurement: the mean CPU use is over the others, by loop time
    w = [(r.cpu_use, r.loop_time) for r in runs if r.cpu_use > 0]
    assert ph.cpu_use == pytest.approx(sum(c * t for c, t in w) / sum(t for _, t in w), abs=0.01)


def test_two_rank_log_min_avg_max_columns():
    text = _log("log_2rank_check.lammps")
    runs = all_runs(text)
    assert [r.steps for r in runs] == [0, 300, 100, 100, 50] and all(r.procs == 2 for r in runs)
    rows = [line for line in text.split("Loop time of")[2].splitlines() if line.startswith("Pair ")]
    mn, avg, mx = (float(c) for c in rows[0].split("|")[1:4])
    assert mn <= avg <= mx and runs[1].sections["Pair"] == avg
    assert runs[1].sections["Comm"] > 0


@pytest.mark.parametrize("name", ["log_1rank_check.lammps", "log_1rank_nocheck.lammps", "log_2rank_check.lammps"])
def test_sum_over_runs_equals_an_independent_line_scan(name):
    text = _log(name)
    ph = sum_runs(all_runs(text))
    assert_matches(ph, independent_sums(text))
    assert ph.sampled and ph.breakdown_steps == 350 and ph.steps == 550
    # the phase's seconds per section: its share of the breakdown times the whole loop
    assert ph.seconds("Pair") == pytest.approx(ph.sections_pct["Pair"] / 100 * ph.loop_s)


def test_no_report_and_a_bare_loop_line():
    assert runs_in("nothing here\n") == []
    with pytest.raises(ValueError, match="Loop time"):
        all_runs("nothing here\n")
    (r,) = runs_in("Loop time of 2.5 on 1 procs for 1000 steps with 10 atoms\n")
    ph = sum_runs([r])
    assert not r.has_breakdown and ph.loop_s == 2.5 and ph.breakdown_steps == 0 and ph.builds_per_1000_steps is None


def _report(steps: int, loop: float, pair: float, builds: int) -> str:
    """A LAMMPS end-of-run report (as in the committed logs) with these numbers."""
    other = loop - pair
    return (f"Loop time of {loop:g} on 1 procs for {steps} steps with 10 atoms\n\n"
            "100.0% CPU use with 1 MPI tasks x 1 OpenMP threads\n\nMPI task timing breakdown:\n"
            "Section |  min time  |  avg time  |  max time  |%varavg| %total\n" + "-" * 63 + "\n"
            f"Pair    | {pair:g} | {pair:g} | {pair:g} |   0.0 | {100 * pair / loop:.2f}\n"
            f"Other   |            | {other:g}  |            |       | {100 * other / loop:.2f}\n\n"
            f"Total # of neighbors = 5\nNeighbor list builds = {builds}\nDangerous builds = 0\n")


def test_phases_follow_the_deck_markers_and_a_resumed_log_sums_its_parts():
    settle = SETTLE_START.deck(rest="0.001", chunk="100", chunks="5")
    opened = HOLE_OPENED.deck(step="200", atoms="10")
    resumed = RESUMED.deck(step="400", file="checkpoint.1.restart", chunk="2", exits="3", wall="1.5")
    text = "\n".join([_report(1, 0.1, 0.05, 0), settle, _report(100, 1.0, 0.5, 3), _report(100, 1.0, 0.7, 5),
                      opened, _report(200, 2.0, 1.2, 10), resumed, _report(300, 3.0, 2.4, 20)]) + "\n"
    runs, parts = runs_by_phase(text)
    assert parts == 2 and [len(runs[p]) for p in ("fill", "settle", "flow")] == [1, 2, 2]
    t = RunTimings.from_log(text)
    assert list(t.phases) == ["fill", "settle", "flow"]
    assert t.settle.steps == 200 and t.settle.sections_s["Pair"] == pytest.approx(1.2)
    assert t.flow.steps == 500 and t.flow.sections_pct["Pair"] == pytest.approx(100 * 3.6 / 5.0)
    assert t.flow.neighbor_builds == 30 and t.flow.builds_per_1000_steps == pytest.approx(60.0)
    assert RunTimings.from_dict(t.to_dict()) == t
    lines = time_lines(_summary_with(t))
    assert lines[0].startswith("  time      fill:") and "summed over the 2 parts" in lines[-1]
    assert any("flow:   Pair 72 %, Other 28 % of 5 s run loop; 60 neighbour builds / 1000 steps, 0 dangerous" in x
               for x in lines)


def _summary_with(timing: RunTimings) -> RunSummary:
    from silo_lmp.run_folder import RunGeometry
    from support.runs import fake_summary

    s = fake_summary(RunGeometry("disk", 1.0, 0.0, -1.0, 1.0), final=10)
    return RunSummary.from_dict({**s.to_dict(), "timing": timing.to_dict()})


def test_summary_timing_round_trip_and_bad_entry():
    from silo_lmp.run_folder.errors import SummaryError

    t = RunTimings.from_log(_log("log_1rank_check.lammps"))
    s = _summary_with(t)
    assert s.timing == t and s.phase_timing("fill") == t.phase("fill") and s.phase_timing("flow") is None
    d = s.to_dict()
    assert RunSummary.from_dict(d) == s
    assert RunSummary.from_dict({**d, "timing": None}).timing is None   # a summary written before timing
    with pytest.raises(SummaryError, match="'timing'"):
        RunSummary.from_dict({**d, "timing": [1, 2]})


# -- a real run ------------------------------------------------------------------------------------------------
def test_a_real_run_summary_equals_the_sum_of_its_log_reports(tmp_path):
    """A short recycling run (in-process engine): summary.json's settle and flow timing are the sums of the
    reports LAMMPS printed in those parts of log.lammps, and the end summary shows them."""
    scene = Scene(name="small", grains=Grains(n=200), container=Container(width=15, hole=5),
                  protocol=Protocol(flow=Flow(mode="recycle", steps=1000))).normalised()
    run = run_scene(scene, tmp_path / "run", engine="python", echo=False)
    s = run.summary
    text = run.log_file.read_text()
    t = s.timing
    assert t.parts == 1 and set(t.phases) <= {"fill", "settle", "flow"}
    assert_matches(t.settle, independent_sums(between(text, SETTLE_START.regex, HOLE_OPENED.regex)))
    assert_matches(t.flow, independent_sums(between(text, HOLE_OPENED.regex, None)))
    assert t.flow.steps == s.flow_steps == 1000
    assert t.settle.steps + t.flow.steps + (t.phase("fill").steps if t.phase("fill") else 0) == s.steps.final
    # the recycler's runs print the breakdown after the last segment of each chunk only
    assert 0 < t.flow.breakdown_steps < t.flow.steps and t.flow.sampled
    assert t.flow.sections_pct["Pair"] > 0 and t.flow.dangerous_builds == 0
    text = recap(s, run.path)
    assert re.search(r"^  time      settle: Pair \S+ %, Neigh \S+ %, Comm \S+ %, Modify \S+ %, Output \S+ %, "
                     r"Other \S+ % of \S+ s run loop; \S+ neighbour builds / 1000 steps, 0 dangerous$", text, re.M)
    assert re.search(r"^            flow:   Pair ", text, re.M) and "(breakdown of " in text
