"""Runs never lie: the runner's detectors (runner/detectors.py) name the detector, the step and the
likely cause, refuse to write up a pile that cannot settle, and report jams (docs/stability.md).

Small silos (200-300 disks, W = 15, r_c = 1), a few thousand steps each; fixed seeds.
"""

import pytest

from silo_lmp.run_folder.exit_log import read_exit_rows
from silo_lmp.run_folder import log_lines as L
from silo_lmp.runner import RunError, run_scene
from silo_lmp.runner.detectors import RunContext, diagnose, flow_outcome, settle_verdict
from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene

REST = 1e-3  # rest_ke of these scenes: 1e-4 m g d with g = 10, d = 1


def scene(n=200, hole=5.0, mode="recycle", steps=1000, height=None, **grains):
    return Scene(name="det", grains=Grains(n=n, **grains), container=Container(width=15, hole=hole, height=height),
                 protocol=Protocol(flow=Flow(mode=mode, steps=steps))).normalised()


def settle_log(kes):
    return "\n".join(L.SETTLE_CHECK.deck(step=1000 * (i + 1), ke=f"{k:.6e}") for i, k in enumerate(kes))


@pytest.mark.parametrize("kes,state", [
    ([50, 20, 8, 3, 1.2, 0.5, 0.2, 0.08], "settling"),        # decays 2.5x a chunk
    ([50, 30, 25, 26, 24, 25, 26, 25], "boiling"),            # stuck at 25000 rest_ke
    ([0.01, 0.003, 0.0015, 0.0014, 0.0016, 0.0015, 0.0014, 0.0015], "creeping"),
    ([50, 30], "unknown"),
    ([50, 1, 5e-4], "settled"),
])
def test_settle_verdict_tells_settling_from_boiling(kes, state):
    v = settle_verdict(settle_log(kes), RunContext(scene()))
    assert v.state == state and v.failed == (state == "boiling")
    if state == "settling":
        assert "raise protocol.settle.max_chunks" in v.message
    if state == "boiling":
        assert "never settles" in v.message and "max_chunks" not in v.message


def test_elastic_grains_can_never_settle():
    v = settle_verdict(settle_log([50, 30, 20, 15, 12, 10, 9, 8]), RunContext(scene(gamma_n=0.0, gamma_s=0.0)))
    assert v.state == "elastic" and v.failed and "grains.gamma_n = 0" in v.message


def test_diagnose_names_detector_step_and_phase():
    text = settle_log([1.0]) + "\n" + L.HOLE_OPENED.deck(step=4000, atoms=300) + (
        "\nERROR: Fix halt condition for fix-id guard_energy met on step 4300 with value 1e6")
    periodic = RunContext(scene(n=3, mode="periodic"))
    det, msg = diagnose(text, periodic)
    assert det == "guard_energy" and "step 4300 (flow phase)" in msg and "protocol.flow.mode = periodic" in msg
    det, msg = diagnose(text, RunContext(scene()))
    assert det == "guard_energy" and "boils" in msg and "periodic" not in msg
    det, msg = diagnose("ERROR: Lost atoms: original 465 current 463", RunContext(scene(gamma_n=0.0, gamma_s=0.0)))
    assert det == "lost_atoms" and "bounce out over the top of the box" in msg


def test_flow_outcome_reads_the_jam_line_and_the_exit_log():
    text = (L.HOLE_OPENED.deck(step=5000, atoms=300) + "\n"
            + L.JAMMED.deck(step=9000, steps=2000, exits=2))
    log = "# silo-lmp exit log v1\n# columns: step id x vx vy\n5400 3 0 0 -1\n6000 7 0 0 -1\n"
    f = flow_outcome(text, 1e-3, log)
    assert f.state == "jammed" and f.step == 9000 and f.last_exit_step == 6000
    assert f.time_to_jam == pytest.approx(1.0)
    assert flow_outcome("nothing", 1e-3).state == "flowing"


def test_settle_strict_0_writes_no_summary_for_a_pile_that_cannot_settle(tmp_path):
    # elastic grains in a tall container (no bounce-out): they never come to rest
    s = scene(gamma_n=0.0, gamma_s=0.0, height=120.0)
    with pytest.raises(RunError, match="never settle") as ei:
        run_scene(s, tmp_path / "e", engine="python", echo=False,
                  variables={"settle_chunk": 500, "settle_max_chunks": 6, "settle_strict": 0})
    assert ei.value.detector == "elastic"
    assert not (tmp_path / "e" / "summary.json").exists()


def test_elastic_bounce_out_is_named_not_called_unstable(tmp_path):
    # gamma_n = 0: grains bounce as high as they fell, above the walls a few d over the fill
    s = scene(n=300, gamma_n=0.0, gamma_s=0.0)
    with pytest.raises(RunError) as ei:
        run_scene(s, tmp_path / "b", engine="python", echo=False, variables={"settle_chunk": 500})
    assert ei.value.detector == "guard_escape", str(ei.value)
    assert "grains.gamma_n = 0" in str(ei.value) and "bounce" in str(ei.value)


def test_periodic_box_with_three_grains_is_free_fall_not_instability(tmp_path):
    with pytest.raises(RunError) as ei:
        run_scene(scene(n=3, mode="periodic", steps=20000), tmp_path / "p", engine="python", echo=False)
    assert ei.value.detector == "guard_energy"
    assert "re-enter at the top" in str(ei.value) and "grains.n = 3" in str(ei.value)
    assert "warning: protocol.flow.mode = periodic" in str(ei.value)  # the pre-run warning goes with it


def test_a_hole_little_wider_than_a_grain_jams_and_reports_the_time_to_jam(tmp_path):
    out = run_scene(scene(hole=1.2, steps=20000), tmp_path / "j", engine="python", echo=False,
                    variables={"jam_steps": 2000})
    s = out.summary
    assert s.flow.state == "jammed" and s.flow.time_to_jam is not None and s.flow.time_to_jam >= 0
    # stopped at the jam, long before the 20000 flow steps
    assert s.steps.final < s.steps.hole_opened + 20000
    warns = " ".join(s.warnings)
    assert "blockage is common" in warns and "the flow jammed" in warns


def test_a_hole_as_wide_as_the_container_minus_one_grain_empties_a_single_pass(tmp_path):
    out = run_scene(scene(hole=14.0, mode="single", steps=20000), tmp_path / "w", engine="python", echo=False)
    s = out.summary
    assert s.flow.state == "emptied"
    exits = read_exit_rows(tmp_path / "w" / "exits.log")
    assert len(exits) == 200 and len({row[1] for row in exits}) == 200  # every grain once


def test_a_single_pass_ends_when_no_grain_has_left_for_the_jam_time(tmp_path):
    """Figs. 16-17: a single pass through a small hole leaves heaps against the walls; the run ends on its
    jam window (protocol.flow.jam_time), not on its step cap, with grains left inside and no exit in the
    last window."""
    base = scene(n=200, hole=3.0, mode="single", steps=200000)
    s0 = base.replace({"protocol.flow.jam_time": 2.0})
    out = run_scene(s0, tmp_path / "sp", engine="python", echo=False)
    s = out.summary
    window = 2000   # jam_time / dt steps (a multiple of protocol.flow.every = 100)
    assert s.flow.state == "jammed"
    assert s.steps.final < s.steps.hole_opened + 200000          # long before the cap
    assert 0 < s.exits < 200                                      # heaps left behind
    assert s.steps.final - s.flow.last_exit_step >= window        # a whole window without an exit
    exits = [row[0] for row in read_exit_rows(tmp_path / "sp" / "exits.log")]
    assert len(exits) == s.exits and max(exits) == s.flow.last_exit_step


def test_an_initial_fill_that_overlaps_is_stopped_at_step_0(tmp_path):
    """silo-lmp's fill never overlaps (its region grows with grains.n; fill.packing is capped below
    random jamming); a data file edited by hand so that two grains overlap stops at step 0."""
    import os

    from silo_lmp.deck import write_deck
    from silo_lmp.lmp import new_lammps

    deck = write_deck(scene(), tmp_path / "deck")
    data = (tmp_path / "deck" / "silo.data").read_text().splitlines()
    atoms = data.index("Atoms # sphere") + 2
    first = data[atoms].split()
    second = data[atoms + 1].split()
    second[4:6] = [str(float(first[4]) + 0.05), first[5]]  # grain 2 at 0.05 r_c from grain 1
    data[atoms + 1] = " ".join(second)
    (tmp_path / "deck" / "silo.data").write_text("\n".join(data) + "\n")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = new_lammps(["-log", "none", "-screen", "none", "-var", "deck_dir", str(deck.parent)])
        with pytest.raises(Exception) as ei:
            lmp.file(str(deck))
        lmp.close()
    finally:
        os.chdir(cwd)
    det, msg = diagnose(str(ei.value), RunContext(scene()))
    assert det == "initial_overlap" and "step 0" in msg


def test_weakly_damped_pile_within_the_limit_is_not_blamed_on_the_integration():
    """gamma = 0.5 disks stayed agitated the same way at dt = 5e-4 and 1e-3 (docs/stability.md): the
    verdict says they cool slowly, not that dt is too large."""
    v = settle_verdict(settle_log([50, 30, 25, 26, 24, 25, 26, 25]), RunContext(scene(gamma_n=0.5, gamma_s=0.5)))
    assert v.state == "boiling" and v.failed
    assert "weakly damped" in v.message and "grains.gamma_n = 0.5" in v.message and "lower dt" not in v.message


def test_a_fill_speed_that_throws_grains_out_is_named():
    """Lost atoms (or a grain at the top) while settling, with a fill fast enough to rise above the box:
    protocol.fill.speed is named; the same loss in the flow phase or with the default fill is not blamed on it."""
    from silo_lmp.scene import Fill

    fast = Scene(name="det", grains=Grains(n=200), container=Container(width=15, hole=5.0),
                 protocol=Protocol(fill=Fill(speed=50.0))).normalised()
    lost = "ERROR: Lost atoms: original 218 current 201 (src/thermo.cpp:488)\n"
    det, msg = diagnose(lost, RunContext(fast))
    assert det == "lost_atoms" and "settle phase" in msg and "protocol.fill.speed = 50" in msg
    assert "lower protocol.fill.speed" in msg
    det, msg = diagnose(L.HOLE_OPENED.deck(step=100, atoms=218) + "\n" + lost, RunContext(fast))
    assert "flow phase" in msg and "fill.speed" not in msg
    assert "fill.speed" not in diagnose(lost, RunContext(scene()))[1]


def test_a_run_whose_fill_throws_grains_out_of_the_box_names_protocol_fill_speed(tmp_path):
    from silo_lmp.scene import Fill

    s = Scene(name="det", grains=Grains(n=200), container=Container(width=15, hole=5.0),
              protocol=Protocol(fill=Fill(speed=50.0), flow=Flow(steps=1000))).normalised()
    with pytest.raises(RunError) as ei:
        run_scene(s, tmp_path / "f", engine="python", echo=False, variables={"settle_chunk": 500})
    assert ei.value.detector in ("lost_atoms", "guard_escape"), str(ei.value)
    assert "protocol.fill.speed = 50" in str(ei.value), str(ei.value)


def test_a_jammed_run_says_jammed_and_suggests_a_command_that_works(tmp_path, capsys):
    """`silo-lmp run` of a silo that jams: "jammed" in the flow's progress line and in the headline (not
    "done"), and the suggested next command runs (exit 0: the exits up to the jam and the maps)."""
    import shlex

    from silo_lmp.cli import main as cli_main

    f = tmp_path / "jam.yaml"
    f.write_text("name: jam\ngrains: {n: 200}\ncontainer: {width: 15, hole: 1.2}\n"
                 "protocol: {flow: {steps: 20000}}\noutputs: {dump: {every: 500, phases: [flow]}}\n")
    out = tmp_path / "run"
    assert cli_main(["run", str(f), "--out", str(out), "--quiet", "--var", "jam_steps=2000"]) == 0
    cap = capsys.readouterr()
    flow_lines = [ln for ln in (cap.err + cap.out).splitlines() if ln.lstrip().startswith("flow")]
    assert any("jammed," in ln for ln in flow_lines), flow_lines
    assert not any(ln.split(":", 1)[-1].strip().startswith("done") for ln in flow_lines), flow_lines
    head = [ln for ln in cap.out.splitlines() if ln.startswith("silo-lmp run:")][0]
    assert "JAMMED at step" in head and "finished" not in head, head
    nxt = [ln for ln in cap.out.splitlines() if ln.strip().startswith("next")][0]
    assert "no steady flux" in nxt and "time_to_jam" in nxt
    cmd = shlex.split(nxt.split("next", 1)[1].split("  (")[0])
    assert cmd[0] == "silo-lmp"
    assert cli_main(cmd[1:] + ["--quiet", "--no-figures"]) == 0
    assert (out / "analysis" / "run" / "analysis.json").is_file()


def test_a_column_still_falling_within_the_limit_is_not_blamed_on_dt():
    """A W = 4 d column of 300 disks kept KE per grain ~10-20 over its settle chunks at dt = 1e-3 and at
    4e-4 alike (validation/results/stability_gaps.jsonl): within the stability limit the verdict says the
    grains are still moving (a column still falling), refuses the write-up, and does not ask for a lower dt."""
    from silo_lmp.deck.stability import analyze
    from silo_lmp.scene import SiloLayout

    narrow = Scene(name="det", grains=Grains(n=300), container=Container(width=4.0, hole=2.0)).normalised()
    kes = [11, 33, 49, 56, 50, 46, 39, 29, 20, 17, 19, 19]
    v = settle_verdict(settle_log(kes), RunContext(narrow, analyze(SiloLayout(narrow))))
    assert v.state == "moving" and v.failed
    assert "lower dt" not in v.message and "still falling" in v.message and "container.width" in v.message
    # the same series above the limit is still blamed on the integration
    import dataclasses

    fast = dataclasses.replace(narrow, dt=3e-3).normalised()
    v = settle_verdict(settle_log(kes), RunContext(fast, analyze(SiloLayout(fast))))
    assert v.state == "boiling" and "lower dt" in v.message


def test_frictional_piles_rest_far_lower_and_a_flat_ke_is_named_as_chatter():
    """With static friction the default rest criterion is 1e-10 m g d (1e-9 for the paper's disks): the
    flat KE of springs chattering at the cap (1e-7 ... 6e-7 measured) is not called at rest; the verdict
    names the spring mode. Without friction it stays 1e-4 m g d (the paper's creeping piles)."""
    from silo_lmp.deck.stability import analyze
    from silo_lmp.scene import SiloLayout

    fr = Scene(name="det", dt=1.1e-3, grains=Grains(n=300, friction_kt=1e5), container=Container(width=15, hole=5)).normalised()
    assert fr.protocol.settle.rest_ke == pytest.approx(1e-9)
    assert scene().protocol.settle.rest_ke == pytest.approx(REST)
    kes = [30, 20, 5e-2, 4e-3, 3e-4, 9e-5, 1e-2, 1e-5, 6e-6, 5e-6, 4e-6, 3e-6, 2e-6, 1e-6, 1e-6, 9e-7, 8e-7,
           7e-7, 7e-7, 6e-7]  # kt100000_dt0.0011
    v = settle_verdict(settle_log(kes), RunContext(fr, analyze(SiloLayout(fr))))
    assert v.state == "creeping" and "chatter at the Coulomb cap" in v.message and "tangential spring mode" in v.message


def test_exit_speed_growth_is_reported_naming_hole_over_width():
    """D = 14 d in W = 15 d: the exit speed grew 14.1 -> 20.9 over 10 time units of recycled flow (the
    recycler re-enters grains at the exit speed); D = 5 d stayed at 4.0. Synthetic exit logs with those
    speeds: the first is reported, the second not. (A hole of 0.93 W is now refused for a continuous
    feed by the scene check, docs/recycler.md; the detector stays as the run's own guard, here on a
    scene the check accepts, W = 30 d, D = 14 d.)"""
    from silo_lmp.run_folder.exit_log import EXIT_LOG_MAGIC
    from silo_lmp.runner.detectors import exit_speed_growth

    def log(v_start, v_end, steps=10000, n=600):
        rows = [EXIT_LOG_MAGIC, "# columns: step id x vx vy"]
        for i in range(n):
            step = 1000 + round(i * (steps - 1000) / n)
            v = v_start + (v_end - v_start) * i / (n - 1)
            rows.append(f"{step} {i % 300 + 1} 0.0 0.0 {-v}")
        return "\n".join(rows) + "\n"

    opened = L.HOLE_OPENED.deck(step=0, atoms=300)
    wide = Scene(name="det", grains=Grains(n=300), container=Container(width=30, hole=14.0)).normalised()
    msg = exit_speed_growth(wide, opened, log(12.0, 21.0))
    assert msg and "container.hole / container.width = 0.47" in msg and "energy grows" in msg
    assert exit_speed_growth(scene(), opened, log(4.0, 4.06)) is None
