"""The Dask task: one run (or pile) in its own process, ``python -m silo_lmp.campaign.worker``.

A LAMMPS error, a guard, a segfault or an out-of-memory kill ends that process only: the
task returns ``status: failed`` with the message (the run's own, or how the process ended
plus the last lines it printed) and the folder, and the campaign goes on. The process runs
in its own session (process group) tied to the Dask worker and to the campaign driver
(``lifeline``): a worker whose driver is gone starts nothing, the run's process kills its
group (LAMMPS, or mpirun and its ranks) as soon as either dies, and the worker kills the
groups it started when it closes, so a killed worker or driver leaves nothing running that
could write into a folder later. LAMMPS
screen output goes to DIR/state/NAME.out, never to the terminal.
"""

from __future__ import annotations

import json
import os
import signal
import socket
import subprocess
import sys
import time
import uuid
from pathlib import Path

from ..run_folder.errors import FolderInTheWay
from ..run_folder.jsonfile import is_staging_name, write_json
from ..run_folder.ownership import clear, survey
from .lifeline import GROUPS, driver_alive
from .worker import result_path

#: lines of the process's output quoted when it died without a result
TAIL_LINES = 20
#: seconds to wait for a killed process group to go away
KILL_WAIT_S = 5.0


def _is_our_worker(pid: int, task_path: Path) -> bool:
    try:
        cmd = Path(f"/proc/{pid}/cmdline").read_bytes().split(b"\0")
    except OSError:
        return False
    return b"silo_lmp.campaign.worker" in cmd and str(task_path).encode() in cmd


def kill_stale(marker: Path, task_path: Path) -> bool:
    """Kill the process group of an earlier attempt of this task if it still runs (its
    driver or worker was killed); True if one was killed."""
    try:
        pid = int(json.loads(marker.read_text())["pid"])
    except (OSError, ValueError, KeyError, TypeError):
        return False
    if not _is_our_worker(pid, task_path):
        return False
    try:
        os.killpg(pid, signal.SIGKILL)
    except ProcessLookupError:
        return False
    t_end = time.time() + KILL_WAIT_S
    while time.time() < t_end and _is_our_worker(pid, task_path):
        time.sleep(0.05)
    return True


def check_rerun_folder(folder: Path, what: str, edited_ok: bool = False):
    """The survey of a run (or pile) folder about to be emptied for a rerun: FolderInTheWay naming the
    files silo-lmp did not write (its ownership marker decides, docs/CONTRACTS.md; never removed), and
    the files it wrote that were edited since (unless ``edited_ok``: --rerun-all replaces them)."""
    s = survey(folder)
    foreign = [p for p in s.foreign if not is_staging_name(p.name)]   # a write killed half-way is ours
    names = lambda ps: ", ".join(str(p.relative_to(folder)) + ("/" if p.is_dir() else "") for p in ps[:8]) \
        + (f" and {len(ps) - 8} more" if len(ps) > 8 else "")   # noqa: E731
    if foreign:
        raise FolderInTheWay(
            f"{folder}: holds {names(foreign)}, not written by silo-lmp: {what} must be rerun, which empties its "
            "folder first, and silo-lmp never removes a file it did not write (not even with --rerun-all); move "
            f"{'it' if len(foreign) == 1 else 'them'} away, then rerun the same command")
    if s.edited and not edited_ok:
        raise FolderInTheWay(
            f"{folder}: {names(s.edited)} {'was' if len(s.edited) == 1 else 'were'} written by silo-lmp and changed "
            f"since: {what} must be rerun, which would replace {'it' if len(s.edited) == 1 else 'them'}; copy "
            "what you need elsewhere, then rerun with --rerun-all (or use another --out)")
    return s


def fresh_folder(folder: Path, owner: Path) -> None:
    """Empty ``folder`` (a run or pile folder directly inside ``owner``, DIR/runs or DIR/piles) of what
    silo-lmp wrote there (its ownership marker); FolderInTheWay, touching nothing, if it holds
    anything else."""
    folder, owner = Path(folder).resolve(), Path(owner).resolve()
    if folder.parent != owner:
        raise ValueError(f"{folder}: a campaign only clears folders directly inside {owner}")
    if folder.exists():
        s = check_rerun_folder(folder, f"run {folder.name}", edited_ok=True)   # the driver refused edited ones
        clear(s)
        for p in s.foreign:   # only staging names of a killed atomic write are left in s.foreign
            p.unlink(missing_ok=True)
        if folder.exists() and not any(folder.iterdir()):
            folder.rmdir()
    folder.mkdir(parents=True, exist_ok=True)


def resumable(task: dict) -> bool:
    """Whether ``task`` is a run killed mid-flow that its rerun continues from its last checkpoint
    (``runone.run_one``): its folder is then kept, not emptied (docs/campaigns.md)."""
    from ..run_folder import RunFolder
    from ..runner.resume import last_checkpoint

    folder = Path(task["folder"])
    return (task.get("kind") == "run" and folder.is_dir()
            and last_checkpoint(folder) is not None and not RunFolder(folder).is_complete)


def _describe(rc: int) -> str:
    if rc < 0:
        try:
            return f"signal {signal.Signals(-rc).name}"
        except ValueError:
            return f"signal {-rc}"
    return f"exit status {rc}"


def _tail(path: Path) -> str:
    try:
        lines = path.read_text(errors="replace").splitlines()
    except OSError:
        return ""
    return "\n".join(lines[-TAIL_LINES:])


def _worker_address() -> str | None:
    """Address of the Dask worker running this task (None outside a worker)."""
    try:
        from distributed import get_worker

        return get_worker().address
    except (ImportError, ValueError):
        return None


def child_env() -> dict:
    """The environment of a run's process: this one, with the folder of the silo_lmp package that
    this process imported first on PYTHONPATH (so that the run uses the same code, also when it
    came from a relative PYTHONPATH or a source checkout)."""
    import silo_lmp

    env = dict(os.environ)
    root = str(Path(silo_lmp.__file__).resolve().parents[1])
    parts = [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join([root] + [p for p in parts if p != root])
    return env


def execute(task: dict, pile_result: dict | None = None) -> dict:
    """Run ``task`` (from ``driver``) in a child process; returns its result dict (never raises
    for a failed run). ``pile_result``: the result of the pile this run starts from."""
    t0 = time.time()
    base = {"name": task["name"], "kind": task["kind"], "folder": task["folder"], "host": socket.gethostname(),
            "started": t0, "dask_worker": _worker_address()}
    if pile_result is not None and pile_result.get("status") != "done":
        return {**base, "status": "failed", "finished": time.time(), "task_wall_s": 0.0,
                "error": f"its pile {pile_result.get('name')} failed: {pile_result.get('error')}"}
    if not driver_alive(task.get("driver")):  # a worker outliving its driver hands out nothing, clears nothing
        return {**base, "status": "failed", "finished": time.time(), "task_wall_s": 0.0,
                "error": f"not started: the campaign driver (pid {task['driver']['pid']}) is gone"}
    state = Path(task["state_dir"])
    state.mkdir(parents=True, exist_ok=True)
    task_path = state / f"{task['name']}.task.json"
    marker = state / f"{task['name']}.running"
    out_path = state / f"{task['name']}.out"
    kill_stale(marker, task_path)
    res_path = result_path(task_path)
    res_path.unlink(missing_ok=True)
    task = {**task, "attempt": uuid.uuid4().hex[:12]}
    if not resumable(task):
        try:
            fresh_folder(Path(task["folder"]), Path(task["owner_dir"]))
        except FolderInTheWay as exc:   # a file of someone else appeared since the driver checked: kept
            return {**base, "status": "failed", "finished": time.time(), "task_wall_s": round(time.time() - t0, 3),
                    "error": str(exc)}
    write_json(task_path, task, indent=1)
    with open(out_path, "w") as log:
        cmd = [sys.executable, "-m", "silo_lmp.campaign.worker", str(task_path), "--parent", str(os.getpid())]
        if task.get("driver"):
            cmd += ["--driver", json.dumps(task["driver"])]
        proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=log, stderr=subprocess.STDOUT,
                                cwd=task["folder"], start_new_session=True, env=child_env())
        GROUPS.add(proc.pid)  # its own session: the group id is its pid
        try:
            write_json(marker, {"pid": proc.pid, "host": base["host"], "started": t0, "attempt": task["attempt"]},
                       indent=1)
            rc = proc.wait()
        finally:
            GROUPS.reap(proc.pid)  # whatever is left of the group (an mpirun whose parent was killed)
    marker.unlink(missing_ok=True)
    try:
        res = json.loads(res_path.read_text())
    except (OSError, ValueError):
        res = {"status": "failed", "error": f"the run's process ended with {_describe(rc)} without a result; "
                                            f"last output ({out_path}):\n{_tail(out_path)}"}
    res["process_started"] = res.pop("started", None)  # the run's process; "started" is this task's start
    res.update(base)
    res.update(returncode=rc, worker_pid=proc.pid, attempt=task["attempt"], finished=time.time(),
               task_wall_s=round(time.time() - t0, 3))
    return res
