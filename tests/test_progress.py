"""The progress API (silo_lmp.progress) and the run monitor's log parser, without LAMMPS."""

import io
import threading
import time

import pytest

from silo_lmp.progress import PLAIN_FRACTIONS, Progress, as_progress, format_duration, resolve_mode
from silo_lmp.runner.monitor import (
    EXPECTED_WARNINGS, FLUX_WINDOW_FRACTION, GuardLimits, LammpsWarning, LogFollower, LogParser, ProgressMarker,
    RunMonitor, Thermo, parse_log,
)


class FakeTTY(io.StringIO):
    def isatty(self):
        return True


def plain():
    stream = io.StringIO()
    return Progress("plain", stream), stream


def test_auto_mode_follows_the_stream():
    assert resolve_mode("auto", FakeTTY()) == "bar"
    assert resolve_mode("auto", io.StringIO()) == "plain"
    assert as_progress(None).mode == "off"
    with pytest.raises(ValueError, match="progress mode"):
        resolve_mode("fancy")


def test_plain_phase_prints_a_few_lines():
    prog, stream = plain()
    total = 1000
    with prog.phase("flow", total=total) as ph:
        for n in range(0, total + 1, 10):
            ph.update(n, exits=n // 10)
    lines = stream.getvalue().splitlines()
    # one line per reporting fraction plus the final one, however many updates
    assert len(lines) == len(PLAIN_FRACTIONS) + 1
    assert lines[0].startswith("flow: 25% (250/1000 steps), exits 25")
    assert lines[-1].startswith("flow: done, 1000/1000 steps, exits 100 (")
    assert "\r" not in stream.getvalue()


def test_plain_phase_without_total_and_failure():
    prog, stream = plain()
    with pytest.raises(RuntimeError):
        with prog.phase("settle") as ph:
            ph.update(3000, **{"KE/grain": "0.1"})
            raise RuntimeError("guard")
    assert stream.getvalue().splitlines() == [stream.getvalue().splitlines()[0]]
    assert stream.getvalue().startswith("settle: failed, 3000 steps, KE/grain 0.1 (")


def test_bar_mode_draws_in_place_and_keeps_the_final_bar():
    stream = FakeTTY()
    prog = Progress("auto", stream)
    assert prog.mode == "bar"
    with prog.phase("flow", total=200) as ph:
        for n in (50, 100, 200):
            ph.update(n, exits=n)
    text = stream.getvalue()
    assert "\r" in text
    final = text.split("\r")[-1] if not text.endswith("\n") else text.rstrip("\n").split("\r")[-1]
    assert "flow: 100%" in final and "200/200" in final and "exits 200" in final


def test_passes_restart_the_bar_and_count_in_the_final_line():
    prog, stream = plain()
    with prog.phase("run1", unit="frame") as ph:
        cb = ph.pass_callback()
        for _ in range(2):
            for k in range(1, 11):
                cb(k, 10)
    last = stream.getvalue().splitlines()[-1]
    assert last.startswith("run1: done, 20 frames in 2 passes")


def test_campaign_view_counts_runs():
    prog, stream = plain()
    camp = prog.campaign(total=3)
    camp.started("D6")
    camp.started("D8")
    camp.finished("D6")
    assert (len(camp.done), len(camp.running), camp.left) == (1, 1, 1)
    assert camp.eta() is not None and camp.eta() >= 0
    camp.failed("D8", "guard fired")
    camp.started("D10")
    camp.finished("D10")
    camp.close()
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("campaign: D6 done; done 1, running 1, failed 0, left 1, ETA")
    assert lines[1].startswith("campaign: D8 FAILED: guard fired; done 1, running 0, failed 1, left 1")
    assert lines[-1].startswith("campaign: failed, 3/3 runs, done 2, running 0, failed 1, left 0")
    camp.set_eta(125.0)
    assert camp.eta() == 125.0
    child = camp.child("D6")
    assert child.prefix == "D6 " and child.level == 1 and child.mode == "plain"


def test_format_duration():
    assert format_duration(4.24) == "4.2 s"
    assert format_duration(125) == "2:05"
    assert format_duration(3723) == "1:02:03"


# -- the log parser ------------------------------------------------------------------------------

LOG = """\
print "silo-lmp: settling until KE/grain < 0.001, checked every ${settle_chunk} steps, at most 200 times"
silo-lmp: settling until KE/grain < 0.001, checked every 1000 steps, at most 200 times
   Step        Atoms        KinEng       v_ke_grain       v_dmin
         0         325   102.89975      0.51449877     1e+20
      1000         325   7349.9705      36.749853      0.81298617
Loop time of 0.0462021 on 1 procs for 1000 steps with 325 atoms
silo-lmp: settle step 1000 KE/grain 3.674985e+01
WARNING: New thermo_style command, previous thermo_modify settings will be lost (src/output.cpp:904)
WARNING: Something odd happened (src/fix.cpp:12)
WARNING: Something odd happened (src/fix.cpp:12)
silo-lmp: settled at step 2000 KE/grain 8.019245e-04
silo-lmp: hole opened at step 2000 with 325 atoms
silo-lmp: flow of 1000 steps from step 2000
   Step        Atoms        KinEng       v_ke_grain       v_dmin       f_recycle
      2000         325   0.1603849      0.0008019245   0.50          0
      2500         325   41.109245      0.20554622     0.78181842     10
      3000         325   69.386044      0.34693022     0.7796689      20
silo-lmp: flow done at step 3000
"""


def test_parser_events():
    parser = LogParser()
    events = [ev for line in LOG.splitlines() for ev in parser.feed(line)]
    thermo = [e for e in events if isinstance(e, Thermo)]
    assert [t.step for t in thermo] == [0, 1000, 2000, 2500, 3000]
    assert thermo[-1].values["f_recycle"] == 20 and thermo[1].values["v_ke_grain"] == pytest.approx(36.749853)
    kinds = [e.kind for e in events if isinstance(e, ProgressMarker)]
    # the echoed `print` command is not a marker
    assert kinds == ["settle_start", "settle_check", "settled", "hole_opened", "flow_start", "flow_done"]
    assert [e.text for e in events if isinstance(e, LammpsWarning)][1] == "Something odd happened"


def test_parse_log_summary_and_nan():
    info = parse_log(LOG)
    assert (info.settle_steps, info.hole_opened_step, info.final_step, info.exits) == (2000, 2000, 3000, 20)
    assert info.settled is True and info.nan_in_thermo is False
    bad = LOG.replace("69.386044      0.34693022", "nan      nan")
    assert parse_log(bad).nan_in_thermo is True


def test_monitor_display_flux_and_warnings():
    prog, stream = plain()
    mon = RunMonitor(prog, dt=0.001, limits=GuardLimits(min_distance=0.47, max_ke_grain=60.0))
    for line in LOG.splitlines():
        mon.feed(line + "\n")
    mon.close()
    lines = stream.getvalue().splitlines()
    assert lines[0].startswith("settle: done, 2000 steps, KE/grain 0.000802 (rest < 0.001), at rest (")
    # flow window = FLUX_WINDOW_FRACTION of 1000 steps = 100 steps: only the last two samples (2500, 3000)
    assert FLUX_WINDOW_FRACTION * 1000 < 500
    assert lines[-1].startswith("flow: done, 1000/1000 steps, exits 20, flux 20/t (")   # 10 exits / 0.5 time
    warns = mon.warnings()
    assert any("closest pair came to 0.5" in w for w in warns)          # 0.50 < 1.1 * 0.47
    assert any("kinetic energy per grain reached 36.75" in w for w in warns)  # > 0.5 * 60
    assert "LAMMPS: Something odd happened (2 times)" in warns
    assert not any(EXPECTED_WARNINGS[0] in w for w in warns)
    assert mon.running_flux() == pytest.approx(10 / (500 * 0.001))


def test_monitor_not_at_rest_warning():
    mon = RunMonitor(Progress("off"))
    mon.feed("silo-lmp: NOT at rest after settling: KE/grain 2.5e-03 >= 0.001")
    (w,) = mon.warnings()
    assert "NOT at rest" in w and "0.0025" in w


def test_follower_passes_complete_lines_and_the_rest_at_stop(tmp_path):
    path = tmp_path / "log.lammps"
    got = []
    fol = LogFollower(path, got.append, poll_s=0.01).start()
    time.sleep(0.05)                       # the file does not exist yet
    with open(path, "w") as f:
        f.write("one\ntw")
        f.flush()
        deadline = time.monotonic() + 5
        while got != ["one"] and time.monotonic() < deadline:
            time.sleep(0.01)
        assert got == ["one"]              # "tw" is not a complete line yet
        f.write("o\nthree")
    fol.stop()
    assert got == ["one", "two", "three"]
    assert not any(t.name.startswith("follow ") for t in threading.enumerate())


def test_follower_reraises_sink_errors(tmp_path):
    path = tmp_path / "log"
    path.write_text("x\n")

    def sink(line):
        raise KeyError(line)

    fol = LogFollower(path, sink, poll_s=0.01).start()
    with pytest.raises(KeyError):
        fol.stop()


def test_monitor_flow_in_blocks_after_the_deck():
    # error-target runs (runner.blocks): the deck flows 0 steps, then blocks run after it
    log = LOG.replace("flow of 1000 steps", "flow of 0 steps").replace(
        "   Step        Atoms        KinEng       v_ke_grain       v_dmin       f_recycle\n",
        "silo-lmp: flow done at step 2000\n"
        "   Step        Atoms        KinEng       v_ke_grain       v_dmin       f_recycle\n")
    prog, stream = plain()
    mon = RunMonitor(prog, dt=0.001)
    for line in log.splitlines():
        mon.feed(line)
    mon.close()
    flow = [line for line in stream.getvalue().splitlines() if line.startswith("flow:")]
    assert len(flow) == 1 and flow[0].startswith("flow: done, 1000 steps, exits 20, flux ")
    assert parse_log(log).final_step == 3000 and parse_log(log).exits == 20
