"""A killed campaign leaves no run behind, whatever moment it is killed at (issue 21, item 1).

The driver (``silo-lmp campaign``) or one of its Dask workers is killed at three moments:

* **hand-out**: the index says a run is queued and no run process exists yet (the Dask worker is
  about to start one, or is starting one);
* **start-up**: a run's process has just started (its ``state/NAME.running`` marker appeared;
  LAMMPS is not running yet);
* **mid-run**: a run's process has run for a while.

After a driver is killed (SIGTERM or SIGKILL), no ``silo_lmp.campaign.worker`` process of that
campaign may be alive ``GONE_WITHIN_S`` seconds later (the issue's measure: "still running 5 s
after the driver died"). After a Dask worker is killed, the run processes it started are gone
within the same time. Every interrupted campaign then resumes to the end (rerun of the same
command). The default suite tries each moment once; ``-m validate`` repeats every combination.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
import yaml

from silo_lmp.run_folder.campaign import CampaignFolder
from silo_lmp.cli import main as cli_main

REPO = Path(__file__).resolve().parents[1]
TINY = REPO / "campaigns" / "tiny.yaml"
#: the issue's bar: a run process still alive this long after its driver or worker died is an orphan
GONE_WITHIN_S = 5.0
#: seconds a campaign may take to reach the moment asked for (cluster start-up on a loaded machine)
REACH_S = 120
#: a run is "mid-run" once its marker is this old (the tests' runs of 60000 steps last several seconds)
MIDRUN_S = 1.0
MOMENTS = ("handout", "startup", "midrun")


def _env():
    env = dict(os.environ)
    src = str(REPO / "src")
    env["PYTHONPATH"] = src + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _campaign_file(tmp_path: Path) -> Path:
    """tiny.yaml with runs long enough (60000 flow steps, a few seconds) to be killed in the middle: with
    20000 steps an unloaded machine finished a run before its marker was MIDRUN_S old."""
    data = yaml.safe_load(TINY.read_text())
    data["scene"]["protocol"]["flow"]["steps"] = 60000
    p = tmp_path / "kill.yaml"
    p.write_text(yaml.safe_dump(data))
    return p


def _run_processes(out: Path) -> list[psutil.Process]:
    """Every live run process of the campaign in ``out`` (found by its task path: its parent may be gone)."""
    found = []
    key = str(out / "state")
    for p in psutil.process_iter(["cmdline", "status"]):
        try:
            cmd = " ".join(p.info["cmdline"] or [])
            if "silo_lmp.campaign.worker" in cmd and key in cmd and p.info["status"] != psutil.STATUS_ZOMBIE:
                found.append(p)
        except psutil.Error:
            continue
    return found


def _markers(out: Path) -> list[Path]:
    return sorted((out / "state").glob("*.running")) if (out / "state").is_dir() else []


def _reached(moment: str, out: Path) -> bool:
    if moment == "handout":
        try:
            idx = CampaignFolder(out).read_index()
        except (OSError, ValueError):  # not written yet
            return False
        return any(r.status == "queued" for r in idx.runs) and not _run_processes(out)
    marks = _markers(out)
    if moment == "startup":
        return bool(marks)
    now = time.time()
    try:
        return any(now - m.stat().st_mtime >= MIDRUN_S for m in marks)
    except OSError:  # the run ended meanwhile
        return False


def _start(campaign: Path, out: Path, workers: int) -> subprocess.Popen:
    cmd = [sys.executable, "-m", "silo_lmp.cli", "campaign", str(campaign), "--out", str(out), "--quiet",
           "--workers", str(workers)]
    return subprocess.Popen(cmd, env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _wait_for(moment: str, proc: subprocess.Popen, out: Path) -> None:
    t_end = time.time() + REACH_S
    while time.time() < t_end:
        if proc.poll() is not None:
            pytest.fail(f"the campaign ended (status {proc.returncode}) before the {moment} moment")
        if _reached(moment, out):
            return
        time.sleep(0.01)
    pytest.fail(f"the campaign did not reach the {moment} moment within {REACH_S} s")


def _assert_gone(out: Path, since: float, what: str) -> None:
    """No run process of ``out`` alive GONE_WITHIN_S after ``since``."""
    while time.time() < since + GONE_WITHIN_S:
        if not _run_processes(out):
            return
        time.sleep(0.1)
    alive = [" ".join(p.cmdline()) for p in _run_processes(out)]
    if alive:
        for p in _run_processes(out):  # do not leave them to the next test
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except OSError:
                pass
        pytest.fail(f"{what}: still running {GONE_WITHIN_S} s later: {alive}")


def _resume_to_the_end(campaign: Path, out: Path) -> None:
    assert cli_main(["campaign", str(campaign), "--out", str(out), "--quiet", "--workers", "1"]) == 0
    assert [r.status for r in CampaignFolder(out).read_index().runs] == ["done"] * 4


def _kill_driver(campaign: Path, tmp_path: Path, moment: str, sig: int, workers: int = 1) -> None:
    out = tmp_path / f"driver-{moment}-{sig}"
    proc = _start(campaign, out, workers)
    try:
        _wait_for(moment, proc, out)
        proc.send_signal(sig)
        proc.wait(60)
        died = time.time()
    finally:
        if proc.poll() is None:
            proc.kill()
    _assert_gone(out, died, f"driver killed with {signal.Signals(sig).name} at {moment}")
    _resume_to_the_end(campaign, out)


def _dask_workers(driver: psutil.Process) -> list[psutil.Process]:
    """The LocalCluster's worker processes (children of the driver that run Dask, not the resource tracker)."""
    out = []
    for c in driver.children():
        try:
            cmd = " ".join(c.cmdline())
        except psutil.Error:
            continue
        if "multiprocessing" in cmd and "resource_tracker" not in cmd:
            out.append(c)
    return out


def _kill_worker(campaign: Path, tmp_path: Path, moment: str) -> None:
    out = tmp_path / f"worker-{moment}"
    proc = _start(campaign, out, 1)
    try:
        _wait_for(moment, proc, out)
        driver = psutil.Process(proc.pid)
        workers = _dask_workers(driver)
        assert workers, "no Dask worker process found under the driver"
        runs_before = {p.pid for p in _run_processes(out)}
        for w in workers:
            try:
                w.kill()
            except psutil.Error:
                pass
        died = time.time()
        # the run processes of the killed worker end (the nanny may start a new worker and a new run)
        while time.time() < died + GONE_WITHIN_S and any(psutil.pid_exists(p) and
                                                          psutil.Process(p).status() != psutil.STATUS_ZOMBIE
                                                          for p in runs_before):
            time.sleep(0.1)
        left = [p for p in runs_before if psutil.pid_exists(p) and psutil.Process(p).status() != psutil.STATUS_ZOMBIE]
        assert not left, f"Dask worker killed at {moment}: its run processes {left} still run {GONE_WITHIN_S} s later"
    finally:
        proc.send_signal(signal.SIGTERM)
        try:
            proc.wait(60)
        except subprocess.TimeoutExpired:
            proc.kill()
    _assert_gone(out, time.time(), f"driver stopped after a worker kill at {moment}")
    _resume_to_the_end(campaign, out)


@pytest.mark.parametrize("moment,sig", [("handout", signal.SIGKILL), ("startup", signal.SIGTERM),
                                        ("midrun", signal.SIGKILL)])
def test_a_killed_driver_leaves_no_run_behind(tmp_path, moment, sig):
    _kill_driver(_campaign_file(tmp_path), tmp_path, moment, sig)


def test_a_killed_dask_worker_leaves_no_run_behind(tmp_path):
    _kill_worker(_campaign_file(tmp_path), tmp_path, "startup")


def test_a_worker_outliving_its_driver_starts_nothing_and_clears_nothing(tmp_path):
    """The hand-out check on its own: a task whose driver is gone is not started and its folder kept."""
    from silo_lmp.campaign.execute import execute
    from silo_lmp.campaign.lifeline import driver_identity

    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    ident = {**driver_identity(), "pid": dead.pid}
    folder = tmp_path / "runs" / "r"
    folder.mkdir(parents=True)
    (folder / "mine.txt").write_text("a user's file")
    task = {"kind": "run", "name": "r", "folder": str(folder), "owner_dir": str(tmp_path / "runs"),
            "state_dir": str(tmp_path / "state"), "driver": ident}
    res = execute(task)
    assert res["status"] == "failed" and "driver" in res["error"] and str(dead.pid) in res["error"]
    assert (folder / "mine.txt").read_text() == "a user's file"
    assert not (tmp_path / "state").exists()
    # the same identity with a live pid but another start time is a recycled pid: gone too
    from silo_lmp.campaign.lifeline import driver_alive

    assert driver_alive(driver_identity())
    assert not driver_alive({**driver_identity(), "start": driver_identity()["start"] - 100.0})


def test_a_run_process_whose_parent_is_already_gone_exits_at_once(tmp_path):
    """--parent names a process that is not the real parent (it died before the child looked): exit 3,
    before reading the task (the task file does not even exist)."""
    from silo_lmp.campaign.lifeline import GONE_EXIT

    t0 = time.time()
    rc = subprocess.run([sys.executable, "-m", "silo_lmp.campaign.worker", str(tmp_path / "none.task.json"),
                         "--parent", "1"], env=_env(), capture_output=True, timeout=60).returncode
    assert rc == GONE_EXIT
    assert time.time() - t0 < 30


@pytest.mark.validate
@pytest.mark.parametrize("rep", range(5))
@pytest.mark.parametrize("moment", MOMENTS)
@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_killing_the_driver_many_times(tmp_path, moment, sig, rep):
    _kill_driver(_campaign_file(tmp_path), tmp_path, moment, sig, workers=2)


@pytest.mark.validate
@pytest.mark.parametrize("rep", range(3))
@pytest.mark.parametrize("moment", MOMENTS)
def test_killing_a_dask_worker_many_times(tmp_path, moment, rep):
    _kill_worker(_campaign_file(tmp_path), tmp_path, moment)
