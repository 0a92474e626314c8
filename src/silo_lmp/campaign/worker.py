"""``python -m silo_lmp.campaign.worker TASK.json``: one run of a campaign in its own process.

Started by ``execute`` for every run, so that a LAMMPS error or crash ends this process
only. Reads the task (scene, options, folders), runs it, and writes the result (status,
message) atomically next to the task file; exit status 0 when done, 1 when failed.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import threading
import time
import traceback
from pathlib import Path

from ..scene import scene_from_dict
from ..run_folder.jsonfile import write_json


#: seconds between two checks that the process that started this one is still alive
WATCH_S = 0.5


def _watch_parent() -> None:
    """Kill this process group (this process, mpirun and its ranks) once the parent dies.

    Runs in a thread: the lammps module releases the GIL in LAMMPS calls, so this works
    while LAMMPS runs in the main thread."""
    parent = os.getppid()

    def loop():
        while True:
            time.sleep(WATCH_S)
            if os.getppid() != parent:
                os.killpg(os.getpgid(0), signal.SIGKILL)

    threading.Thread(target=loop, daemon=True, name="silo-lmp-watch-parent").start()


def result_path(task_path: Path) -> Path:
    return task_path.with_name(task_path.name.replace(".task.json", ".result.json"))


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    task_path = Path(argv[0])
    _watch_parent()
    task = json.loads(task_path.read_text())
    t0 = time.time()
    out = {"name": task["name"], "kind": task["kind"], "started": t0, "attempt": task["attempt"]}
    try:
        from .runone import run_one, run_pile

        scene = scene_from_dict(task["scene"])
        record = {"name": task["name"], "hash": task["hash"], "options": task["options"],
                  "attempt": task["attempt"], "campaign": task["campaign"]}
        if task["kind"] == "pile":
            s = run_pile(scene, task["folder"], task["options"], record)
        else:
            s = run_one(scene, task["folder"], task["options"], task.get("pile_folder"), record)
        summary = s.summary
        out.update(status="done", wall_time_s=summary.wall_time_s, steps=summary.steps_dict())
        code = 0
    except Exception as exc:  # every failure is this run's, reported with its message
        from ..runner import RunError

        msg = str(exc) if isinstance(exc, (RunError, ValueError, FileNotFoundError)) else \
            f"{type(exc).__name__}: {exc}"
        out.update(status="failed", error=msg, traceback=traceback.format_exc(limit=8))
        code = 1
    out["finished"] = time.time()
    write_json(result_path(task_path), out, indent=1)
    return code


if __name__ == "__main__":
    sys.exit(main())
