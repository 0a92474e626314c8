"""Kill a run process (its whole process group, SIGKILL) once its folder holds the checkpoints a test
waits for: the shared step of the resume tests (test_resume.py, test_resume_budget.py)."""

from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

from silo_lmp.run_folder import files as F
from silo_lmp.runner.resume import checkpoints


def kill_at_checkpoint(proc: subprocess.Popen, out: Path, ready, timeout: float, poll: float) -> list:
    """Poll ``checkpoints(out)`` every ``poll`` s until ``ready(checkpoints)`` is true, then kill -9 the
    process group of ``proc`` (started with start_new_session=True); fail if the run ends first, if
    nothing is ready within ``timeout`` s, or if the run finished anyway. Returns the checkpoints."""
    t0 = time.monotonic()
    try:
        while time.monotonic() - t0 < timeout:
            if ready(checkpoints(out)):
                break
            if proc.poll() is not None:
                raise AssertionError(f"the run ended before it could be killed: {proc.stderr.read().decode()[-2000:]}")
            time.sleep(poll)
        else:
            raise AssertionError("no checkpoint in time")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / F.SUMMARY_FILE).exists(), "the run finished before the kill"
    return checkpoints(out)
