"""What `silo-lmp run` prints (issue 12): progress in plain and terminal mode for both engines, the
end-of-run summary (its numbers are summary.json's), LAMMPS's output only with --verbose."""

import fcntl
import json
import os
import pty
import re
import struct
import subprocess
import sys
import termios
import threading

import pytest

from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene, dump_scene

ENGINES = ("python", "lmp")
FLOW_STEPS = 2000
#: a run's output without --verbose stays under "a few dozen lines" (issue 12); measured: 11
MAX_LINES = 30
#: lines that only LAMMPS prints (its banner, run timing): must not reach the user without --verbose
LAMMPS_ONLY = ("LAMMPS (", "Loop time of", "Setting up Verlet run", "Loaded 1 plugins")
RUN_TIMEOUT_S = 120
#: pseudo-terminal size (rows, columns): tqdm hides bars on a terminal of 0 rows
TTY_SIZE = (40, 120)


@pytest.fixture(scope="module")
def scene_file(tmp_path_factory):
    """200 disks, W = 15, D = 5 (settles in 7000 steps, < 1 s), 2000 flow steps."""
    s = Scene(name="tiny", grains=Grains(n=200), container=Container(width=15, hole=5),
              protocol=Protocol(flow=Flow(mode="recycle", steps=FLOW_STEPS)))
    path = tmp_path_factory.mktemp("scene") / "tiny.yaml"
    dump_scene(s, path)
    return path


def cli(*args):
    return [sys.executable, "-m", "silo_lmp.cli", *map(str, args)]


def exit_log_lines(run):
    return sum(1 for line in (run / "exits.log").read_text().splitlines() if line and not line.startswith("#"))


def check_recap(stdout: str, run, summary: dict) -> None:
    """The summary printed at the end says what summary.json says."""
    steps = summary["steps"]
    assert f"finished in {summary['wall_time_s']:.1f} s" in stdout
    assert f"settled   at step {steps['settle']}" in stdout
    assert (f"flow      steps {steps['hole_opened']} to {steps['final']} "
            f"({steps['final'] - steps['hole_opened']} steps), {summary['exits']} exits") in stdout
    for phase in ("settle", "flow"):   # LAMMPS's timer breakdown, as summary.json's timing has it
        t = summary["timing"]["phases"][phase]
        assert re.search(rf"{phase}:\s+Pair \S+ %, .* of {t['loop_s']:.3g} s run loop; "
                         rf"{t['builds_per_1000_steps']:.3g} neighbour builds / 1000 steps", stdout)
    files = re.search(r"files\s+(\S+)/: (.*)", stdout)
    assert files.group(1) == str(run)
    listed = set(files.group(2).split(", "))
    assert set(summary["files"]) | {"summary.json", "deck/"} == listed
    nxt = re.search(r"next\s+(silo-lmp analyze .*)", stdout).group(1)
    assert nxt.startswith(f"silo-lmp analyze {run} --out {run}/analysis --block-steps ")


def check_run_files(run) -> dict:
    summary = json.loads((run / "summary.json").read_text())
    assert summary["steps"]["final"] - summary["steps"]["hole_opened"] == FLOW_STEPS
    # the count the display shows is the recycler's, as written in its exit log
    assert summary["exits"] == exit_log_lines(run) > 0
    log = (run / "log.lammps").read_text()
    assert sum(1 for line in log.splitlines() if line.startswith("Loaded ") and "plugins from" in line) == 1
    return summary


@pytest.mark.parametrize("engine", ENGINES)
def test_plain_progress_and_summary(scene_file, tmp_path, engine):
    run = tmp_path / "run"
    p = subprocess.run(cli("run", scene_file, "--out", run, "--engine", engine), capture_output=True, text=True,
                       timeout=RUN_TIMEOUT_S, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    summary = check_run_files(run)
    err, out = p.stderr.splitlines(), p.stdout
    assert "\r" not in p.stderr                     # not a terminal: plain lines, no redrawn bar
    assert not [line for line in err + out.splitlines() if line.startswith(LAMMPS_ONLY)]
    assert len(err) + len(out.splitlines()) <= MAX_LINES
    settle = [line for line in err if line.startswith("settle:")]
    assert len(settle) == 1
    assert settle[0].startswith(f"settle: done, {summary['steps']['settle']} steps, KE/grain ")
    assert "(rest < 0.001), at rest" in settle[0]
    flow = [line for line in err if line.startswith("flow:")]
    assert [line.split(" (")[0].split(",")[0] for line in flow] == ["flow: 25%", "flow: 50%", "flow: 75%", "flow: done"]
    assert flow[-1].startswith(f"flow: done, {FLOW_STEPS}/{FLOW_STEPS} steps, exits {summary['exits']}, flux ")
    check_recap(out, run, summary)
    assert summary["engine"] == engine


def _run_on_a_terminal(argv, cwd):
    """Run with stderr on a pseudo-terminal (what a user sees); returns (returncode, stdout, terminal text)."""
    master, slave = pty.openpty()
    fcntl.ioctl(slave, termios.TIOCSWINSZ, struct.pack("HHHH", *TTY_SIZE, 0, 0))
    proc = subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=slave, stdin=subprocess.DEVNULL, cwd=cwd)
    os.close(slave)
    chunks = []

    def read():
        while True:
            try:
                data = os.read(master, 4096)
            except OSError:          # EIO: the child closed the terminal
                return
            if not data:
                return
            chunks.append(data)

    reader = threading.Thread(target=read)
    reader.start()
    stdout, _ = proc.communicate(timeout=RUN_TIMEOUT_S)
    reader.join(timeout=10)
    os.close(master)
    return proc.returncode, stdout.decode(), b"".join(chunks).decode("utf-8", errors="replace")


def final_states(terminal: str) -> list[str]:
    """What stays on screen: the last redraw of each line."""
    return [line.rstrip("\r").split("\r")[-1] for line in terminal.replace("\r\n", "\n").split("\n")]


@pytest.mark.parametrize("engine", ENGINES)
def test_terminal_bars(scene_file, tmp_path, engine):
    run = tmp_path / "run"
    rc, out, term = _run_on_a_terminal(cli("run", scene_file, "--out", run, "--engine", engine), tmp_path)
    assert rc == 0, term[-3000:]
    summary = check_run_files(run)
    assert "\r" in term.replace("\r\n", "\n")       # bars redrawn in place
    screen = [line for line in final_states(term) if line.strip()]
    assert not [line for line in screen if line.startswith(LAMMPS_ONLY)]
    settle = [line for line in screen if line.startswith("settle:")]
    flow = [line for line in screen if line.startswith("flow:")]
    assert len(settle) == 1 and len(flow) == 1, screen
    assert settle[0].startswith(f"settle: {summary['steps']['settle']} steps [") and "at rest" in settle[0]
    assert flow[0].startswith("flow: 100%|") and f"{FLOW_STEPS}/{FLOW_STEPS}" in flow[0]
    assert f"exits {summary['exits']}" in flow[0] and "steps/s" in flow[0]
    check_recap(out, run, summary)


def test_quiet_on_a_terminal_prints_plain_lines(scene_file, tmp_path):
    run = tmp_path / "run"
    rc, out, term = _run_on_a_terminal(cli("run", scene_file, "--out", run, "--quiet"), tmp_path)
    assert rc == 0, term[-3000:]
    assert "\r" not in term.replace("\r\n", "\n")
    lines = [line for line in term.replace("\r\n", "\n").splitlines() if line]
    assert lines[0].startswith("settle: done") and lines[-1].startswith("flow: done")
    check_recap(out, run, check_run_files(run))


def test_verbose_shows_lammps_output_instead(scene_file, tmp_path):
    run = tmp_path / "run"
    p = subprocess.run(cli("run", scene_file, "--out", run, "-v"), capture_output=True, text=True,
                       timeout=RUN_TIMEOUT_S, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    assert "Loop time of" in p.stdout and "silo-lmp: settled at step" in p.stdout
    assert p.stdout.count("Loaded 1 plugins") == 1
    assert not [line for line in p.stderr.splitlines() if line.startswith(("settle:", "flow:"))]
    check_recap(p.stdout, run, check_run_files(run))


def test_warnings_are_shown_at_the_end(scene_file, tmp_path):
    # not at rest after one settle chunk of 100 steps, with settle_strict = 0: the run goes on
    run = tmp_path / "run"
    p = subprocess.run(cli("run", scene_file, "--out", run, "--var", "settle_chunk=100", "--var",
                           "settle_max_chunks=1", "--var", "settle_strict=0", "--var", "flow_steps=200"),
                       capture_output=True, text=True, timeout=RUN_TIMEOUT_S, cwd=tmp_path)
    assert p.returncode == 0, p.stderr[-3000:]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["settled"] is False
    (w,) = [w for w in summary["warnings"] if "NOT at rest" in w]
    tail = p.stdout.splitlines()
    i = tail.index("  warnings  1:") if "  warnings  1:" in tail else tail.index(
        f"  warnings  {len(summary['warnings'])}:")
    assert f"    - {w}" in tail[i + 1:]
    assert tail[-1].startswith("  next ")            # the warnings close the summary, just before "next"
