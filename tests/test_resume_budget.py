"""An error-target run (runner.blocks: the flow driven block after block from Python) killed mid-flow
(kill -9) resumes from its last checkpoint (issue 21 item 2; docs/CONTRACTS.md), and a resumed run's
summary counts the wall time of all its parts.

The reference is the same scene and error target run through. As in test_resume.py, the checkpoints
are written where the uninterrupted run does a full LAMMPS setup (between two flow chunks), and the
restart file holds every state the continuation depends on; the budget's own state (flow steps done,
chunks done, the checks so far) is the checkpoint's line plus the check lines kept in the cut log. So
the resumed run is the same process: the exit log and the dump are the uninterrupted run's byte for
byte, the checks are at the same flow steps with the same flux and error, and it stops at the same
check for the same reason.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from silo_lmp.run_folder import files as F
from silo_lmp.run_folder.exit_log import read_exit_rows
from silo_lmp.run_folder.log_lines import BUDGET_CHECK
from silo_lmp.runner import run_scene
from silo_lmp.runner.blocks import FlowBudget, budget_hooks, budget_variables
from silo_lmp.runner.resume import ResumeError, checkpoints
from silo_lmp.runner.run import wall_parts
from silo_lmp.scene import Container, Dump, Flow, Grains, Outputs, Protocol, Scene, dump_scene
from support.kill import kill_at_checkpoint

#: flow chunks (jam windows) of this many steps; a checkpoint after every one
CHUNK = 1000
VARS = {**budget_variables(), "jam_steps": CHUNK}
#: 150 disks, W = 12, D = 4.5 (about 16 exits per 1000 steps: the error after n blocks of 1000 steps is
#: about 0.16 / sqrt(n), so a 4 % target is checked at 3, 5, 8, 12, 18 blocks and met at 18 or 27)
SCENE = Scene(name="rb", grains=Grains(n=150), container=Container(width=12, hole=4.5),
              protocol=Protocol(flow=Flow(steps=5000, restart_every=CHUNK)),
              outputs=Outputs(dump=Dump(every=500))).normalised()
BUDGET = dict(target_error=0.04, block_steps=1000, min_blocks=3, max_steps=60000, transient_steps=1000)


def _script(scene_file: Path, out: Path, variables=VARS) -> str:
    return ("from silo_lmp.scene import load_scene\n"
            "from silo_lmp.runner import run_scene\n"
            "from silo_lmp.runner.blocks import FlowBudget, budget_hooks\n"
            f"s = load_scene({str(scene_file)!r})\n"
            f"run_scene(s, {str(out)!r}, engine='python', hooks=budget_hooks(s, FlowBudget(**{BUDGET!r})), "
            f"variables={variables!r})\n")


def run_and_kill(out: Path, after_chunk: int, timeout: float = 120) -> int:
    """Start the error-target run in its own process group; kill -9 the group once a checkpoint after flow
    chunk ``after_chunk`` is listed (past the first check: the budget then has checks to restore)."""
    scene_file = out.parent / f"{out.name}.yaml"
    dump_scene(SCENE, scene_file)
    proc = subprocess.Popen([sys.executable, "-c", _script(scene_file, out)], start_new_session=True,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    ck = kill_at_checkpoint(proc, out, lambda ck: bool(ck) and ck[-1].chunk >= after_chunk, timeout, 0.01)
    return ck[-1].chunk


def _budget(**kw):
    return budget_hooks(SCENE, FlowBudget(**{**BUDGET, **kw}))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    return run_scene(SCENE, out, engine="python", hooks=_budget(), variables=VARS)


def test_error_target_run_writes_checkpoints_and_check_lines(reference):
    """Checkpoints every flow chunk (restart_every = one chunk), never after the last; one check line per check."""
    fb = reference.summary.extra["flow_budget"]
    ck = checkpoints(reference.path)
    opened = reference.summary.steps.hole_opened
    assert fb["stopped"] == "target" and len(fb["history"]) >= 3
    assert [c.chunk for c in ck] == list(range(1, fb["flow_steps"] // CHUNK))   # one per chunk, not after the last
    assert all(c.step == opened + c.chunk * CHUNK and c.start == opened and c.flow_steps == 0 for c in ck)
    # the deck's two files in turn (deck/checkpoint.py: file floor(chunk / every) % 2 + 1)
    assert [c.file for c in ck[:3]] == [F.CHECKPOINT_FILES[1], F.CHECKPOINT_FILES[0], F.CHECKPOINT_FILES[1]]
    assert all(b.wall >= a.wall for a, b in zip(ck, ck[1:]))
    lines = BUDGET_CHECK.find_all(reference.log_file.read_text())
    assert [int(x["steps"]) for x in lines] == [h["flow_steps"] for h in fb["history"]]
    assert [float(x["flux"]) for x in lines] == [h["flux"] for h in fb["history"]]


def test_kill9_mid_flow_of_an_error_target_run_resumes(reference, tmp_path):
    out = tmp_path / "run"
    fb_ref = reference.summary.extra["flow_budget"]
    first_check_chunk = fb_ref["history"][0]["flow_steps"] // CHUNK
    killed_at = run_and_kill(out, first_check_chunk + 1)
    res = run_scene(SCENE, out, engine="python", hooks=_budget(), variables=VARS, resume=True)
    s_ref, s = reference.summary, res.summary
    # resumed once, from the last checkpoint listed at the kill (or the one before, if a write was cut)
    assert len(s.resumed) == 1 and killed_at - 1 <= s.resumed[0]["flow_chunk"] <= killed_at
    S = s.resumed[0]["step"]
    # the exit log: no exit lost or counted twice, the recycler's count is the log's lines, and it is the
    # uninterrupted run's byte for byte (module docstring); the dump too
    rows = read_exit_rows(res.exit_log)
    assert len(rows) == s.exits and len(set(rows)) == len(rows)
    assert sum(1 for r in rows if r[0] <= S) == s.resumed[0]["exits"]
    assert res.exit_log.read_bytes() == reference.exit_log.read_bytes()
    assert res.dump_file.read_bytes() == reference.dump_file.read_bytes()
    # the budget: the same checks, the same stop, the same flux and error
    fb = s.extra["flow_budget"]
    strip = lambda h: {k: v for k, v in h.items() if k != "wall_s"}   # noqa: E731
    assert [strip(h) for h in fb["history"]] == [strip(h) for h in fb_ref["history"]]
    for k in ("stopped", "flow_steps", "blocks", "flux", "flux_sem", "rel_error", "n_eff", "reliable"):
        assert fb[k] == fb_ref[k], k
    assert s.steps.final == s_ref.steps.final and s.flow_steps == s_ref.flow_steps
    # wall time: both parts, the killed one up to its checkpoint; the flow's wall times go on from it
    assert len(s.wall_time_parts_s) == 2 and s.wall_time_s == pytest.approx(sum(s.wall_time_parts_s), abs=2e-3)
    assert s.wall_time_parts_s[0] == pytest.approx(s.resumed[0]["wall_time_s"], abs=1e-3)
    assert s.wall_time_parts_s[0] > 0
    assert s.wall_time_s > s.wall_time_parts_s[1]
    restored = [h for h in fb["history"] if h["flow_steps"] <= S - s.steps.hole_opened]
    assert restored and all(h["wall_s"] <= s.wall_time_parts_s[0] for h in restored)
    assert all(b["wall_s"] >= a["wall_s"] for a, b in zip(fb["history"], fb["history"][1:]))
    assert fb["flow_wall_s"] >= fb["history"][-1]["wall_s"]


def test_resume_refuses_another_error_target(reference, tmp_path):
    out = tmp_path / "run"
    run_and_kill(out, 2)
    with pytest.raises(ResumeError, match="another error target"):
        run_scene(SCENE, out, engine="python", hooks=_budget(target_error=0.05), variables=VARS, resume=True)
    # the fixed-length run of the same scene (silo-lmp run --resume): refused, naming the error target
    for v in ({"jam_steps": CHUNK}, VARS):
        with pytest.raises(ResumeError, match="had an error target"):
            run_scene(SCENE, out, engine="python", variables=v, resume=True)
    # nothing was cut: the folder still resumes with its own target
    res = run_scene(SCENE, out, engine="python", hooks=_budget(), variables=VARS, resume=True)
    assert res.exit_log.read_bytes() == reference.exit_log.read_bytes()


def test_campaign_rerun_of_a_killed_error_target_run_resumes(tmp_path):
    """A campaign's rerun of a killed error-target run (``run_one`` with ``run.flow``) keeps its folder and
    continues it: the same exit log and flux as the campaign's run of it that was not killed."""
    from silo_lmp.campaign.execute import resumable
    from silo_lmp.campaign.runone import run_one

    sc = SCENE.replace({"protocol.flow.jam_time": CHUNK * SCENE.dt})   # a campaign's runs carry no --var
    options = {"ranks": 1, "engine": "python", "flow": BUDGET, "settle_once": False, "pile": None}
    ref = run_one(sc, tmp_path / "ref", options)
    out = tmp_path / "run"
    scene_file = tmp_path / "run.yaml"
    dump_scene(sc, scene_file)
    proc = subprocess.Popen([sys.executable, "-c", _script(scene_file, out, budget_variables())],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 120 and not [c for c in checkpoints(out) if c.chunk >= 6]:
            assert proc.poll() is None, "the run ended before it could be killed"
            time.sleep(0.01)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert not (out / F.SUMMARY_FILE).exists()
    assert resumable({"kind": "run", "folder": str(out), "options": {"flow": BUDGET}})   # kept for the rerun
    res = run_one(sc, out, options)
    assert len(res.summary.resumed) == 1 and res.is_complete
    assert res.exit_log.read_bytes() == ref.exit_log.read_bytes()
    assert res.summary.extra["flow_budget"]["flux"] == ref.summary.extra["flow_budget"]["flux"]


def test_wall_parts():
    """The parts of a twice-resumed run: the wall times at the checkpoints are cumulative."""
    assert wall_parts([], 5.0) == [5.0]
    assert wall_parts([3.0, 7.5], 2.0) == [3.0, 4.5, 2.0]
    assert sum(wall_parts([3.0, 7.5], 2.0)) == 9.5
