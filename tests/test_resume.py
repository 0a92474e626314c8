"""A run killed mid-flow (kill -9) resumes from its last checkpoint (issue 21 item 2; docs/CONTRACTS.md).

The reference is the same scene (same seed) run through. The checkpoints are LAMMPS restart files
written at flow-chunk ends, where the uninterrupted run also does a full setup (neighbour lists
rebuilt, forces recomputed), and the restart file holds every state the continuation depends on
(positions, velocities and spins exactly, the recycler's counts, random stream and exited grains,
the static-friction history). So the resumed run is not just statistically the same process: on
the same engine and rank count its exit log and dump are the uninterrupted run's, byte for byte,
which is what these tests assert (the strongest check there is: any lost state shows up as a
different trajectory within a few hundred steps). The flux is then equal trivially; it is also
compared within its error as the contract states it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from silo_lmp.run_folder import RunFolder
from silo_lmp.run_folder import files as F
from silo_lmp.run_folder.exit_log import read_exit_rows
from silo_lmp.runner import run_scene
from silo_lmp.runner.resume import ResumeError, checkpoints, cut_dump
from silo_lmp.scene import Container, Dump, Flow, Grains, Outputs, Protocol, Scene, dump_scene
from support.kill import kill_at_checkpoint

#: flow chunks (jam windows) of this many steps; a checkpoint after every one
CHUNK = 1000
FLOW = 24000


def scene(friction: float | None = None, restart_every=CHUNK) -> Scene:
    """200 disks, W = 15, D = 5 (settles in a few thousand steps); dumps every 500 steps."""
    return Scene(name="resume", grains=Grains(n=200, friction_kt=friction), container=Container(width=15, hole=5),
                 protocol=Protocol(flow=Flow(mode="recycle", steps=FLOW, restart_every=restart_every)),
                 outputs=Outputs(dump=Dump(every=500))).normalised()


VARS = {"jam_steps": CHUNK}


def _runner_script(scene_file: Path, out: Path, engine: str, np_: int, variables=VARS) -> str:
    return ("import sys\n"
            "from silo_lmp.scene import load_scene\n"
            "from silo_lmp.runner import run_scene\n"
            f"run_scene(load_scene({str(scene_file)!r}), {str(out)!r}, engine={engine!r}, np={np_}, "
            f"variables={variables!r})\n")


def run_and_kill(sc: Scene, out: Path, engine: str, np_: int, after: int = 3, timeout: float = 120,
                 variables=VARS) -> int:
    """Start the run in its own process group, kill -9 the whole group once ``after`` checkpoints are
    listed; returns the number of checkpoints listed at the kill."""
    scene_file = out.parent / f"{out.name}.yaml"
    dump_scene(sc, scene_file)
    proc = subprocess.Popen([sys.executable, "-c", _runner_script(scene_file, out, engine, np_, variables)],
                            start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    return len(kill_at_checkpoint(proc, out, lambda ck: len(ck) >= after, timeout, 0.02))


def frames(path: Path) -> list[int]:
    steps, lines = [], path.read_text().splitlines()
    for i, line in enumerate(lines):
        if line == "ITEM: TIMESTEP":
            steps.append(int(lines[i + 1]))
    return steps


def block_flux(rows, start: int, end: int, block: int = 4000) -> tuple[float, float]:
    """Exits per step in blocks of ``block`` steps after the first two: mean and standard error."""
    steps = np.array([r[0] for r in rows])
    edges = np.arange(start + 2 * block, end + 1, block)
    counts = np.histogram(steps, bins=edges)[0] / block
    return counts.mean(), counts.std(ddof=1) / np.sqrt(counts.size)


def check_resumed(ref: RunFolder, res: RunFolder, killed_after: int) -> None:
    s_ref, s_res = ref.summary, res.summary
    assert len(s_res.resumed) == 1
    ck = s_res.resumed[0]
    # the wall time of both parts: the killed one up to its checkpoint (its line), then the resumed one
    assert len(s_res.wall_time_parts_s) == 2 and s_res.wall_time_parts_s[0] == pytest.approx(ck["wall_time_s"], abs=1e-3)
    assert 0 < s_res.wall_time_parts_s[0] and s_res.wall_time_s == pytest.approx(sum(s_res.wall_time_parts_s), abs=2e-3)
    assert s_ref.wall_time_parts_s == (s_ref.wall_time_s,)
    assert ck["flow_chunk"] >= killed_after - 1   # the last finished checkpoint (maybe one more was being written)
    S = ck["step"]
    rows_ref, rows_res = read_exit_rows(ref.exit_log), read_exit_rows(res.exit_log)
    # exits are events: none lost or counted twice around the restart step, and the recycler's cumulative
    # count agrees with the log's lines
    assert len(rows_res) == s_res.exits
    assert len({(r[0], r[1]) for r in rows_res}) == len(rows_res)
    assert [r for r in rows_res if r[0] <= S] == [r for r in rows_ref if r[0] <= S]
    assert sum(1 for r in rows_res if r[0] <= S) == ck["exits"]
    # the dump: each frame once, in order, every 500 steps of the flow
    fr = frames(res.dump_file)
    assert fr == sorted(set(fr)) and fr == frames(ref.dump_file)
    # the same process: the flux within its error ...
    opened, final = s_ref.steps.hole_opened, s_ref.steps.final
    assert s_res.steps.final == final and s_res.steps.hole_opened == opened
    # LAMMPS's timing sums both parts of the log: every step counted once, as in the run that ran through
    assert s_res.timing.parts == 2 and s_ref.timing.parts == 1
    assert s_res.timing.flow.steps == s_ref.timing.flow.steps == final - opened
    assert s_res.timing.settle.steps == s_ref.timing.settle.steps
    f_ref, e_ref = block_flux(rows_ref, opened, final)
    f_res, e_res = block_flux(rows_res, opened, final)
    assert abs(f_res - f_ref) <= 3 * np.hypot(e_ref, e_res)
    # ... and here exactly the same trajectory (module docstring): exit log and dump byte for byte
    assert rows_res == rows_ref
    assert res.dump_file.read_bytes() == ref.dump_file.read_bytes()


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "run"
    return run_scene(scene(), out, engine="python", variables=VARS)


def test_kill9_resume_python_engine(reference, tmp_path):
    out = tmp_path / "run"
    n = run_and_kill(scene(), out, "python", 1)
    res = run_scene(scene(), out, engine="python", variables=VARS, resume=True)
    check_resumed(reference, res, n)


def test_kill9_resume_lmp_engine(reference, tmp_path):
    out = tmp_path / "run"
    n = run_and_kill(scene(), out, "lmp", 1)
    res = run_scene(scene(), out, engine="lmp", variables=VARS, resume=True)
    check_resumed(reference, res, n)


@pytest.mark.mpi
def test_kill9_resume_two_ranks(tmp_path):
    ref = run_scene(scene(), tmp_path / "ref", engine="lmp", np=2, variables=VARS)
    out = tmp_path / "run"
    n = run_and_kill(scene(), out, "lmp", 2)
    res = run_scene(scene(), out, engine="lmp", np=2, variables=VARS, resume=True)
    check_resumed(ref, res, n)


def test_kill9_resume_static_friction_history(tmp_path):
    """With static friction (grains.friction_kt) the tangential springs of every contact are in the
    restart file (fix wca/history per-atom restart): the resumed pile feels the same contact forces,
    so the trajectory, exit log included, is the uninterrupted one. (Checked by hand: with the springs
    dropped when the restart file is read, the exit logs part after about 50 exits and this test fails.)"""
    sc = scene(friction=200.0)
    ref = run_scene(sc, tmp_path / "ref", engine="python", variables=VARS)
    out = tmp_path / "run"
    n = run_and_kill(sc, out, "python", 1)
    res = run_scene(sc, out, engine="python", variables=VARS, resume=True)
    check_resumed(ref, res, n)


def test_resume_refusals(reference, tmp_path):
    with pytest.raises(ResumeError, match="finished"):
        run_scene(scene(), reference.path, engine="python", variables=VARS, resume=True)
    with pytest.raises(ResumeError, match="not a silo-lmp run folder"):
        run_scene(scene(), tmp_path / "new", engine="python", variables=VARS, resume=True)
    with pytest.raises(ResumeError, match="no checkpoints"):
        run_scene(scene(restart_every="none"), tmp_path / "new", engine="python", variables=VARS, resume=True)


def test_cut_dump_drops_frames_after_the_step(tmp_path):
    p = tmp_path / "d.lammpstrj"
    frame = "ITEM: TIMESTEP\n{}\nITEM: NUMBER OF ATOMS\n1\nITEM: ATOMS id x\n1 0.5\n"
    p.write_text(frame.format(100) + frame.format(200) + frame.format(300)[:30])   # the last one cut by a kill
    assert cut_dump(p, 200) == 2
    assert p.read_text() == frame.format(100) + frame.format(200)


def test_campaign_rerun_of_a_killed_run_resumes(reference, tmp_path):
    """A campaign reruns a killed run (its worker died, the job hit its wall time) through ``run_one``:
    the run continues from its last checkpoint instead of from zero."""
    from silo_lmp.campaign.runone import run_one

    # a campaign's runs carry no --var: the jam window (one flow chunk) is the scene's protocol.flow.jam_time
    sc = scene().replace({"protocol.flow.jam_time": CHUNK * scene().dt})
    out = tmp_path / "run"
    n = run_and_kill(sc, out, "python", 1, variables={})
    options = {"ranks": 1, "engine": "python", "flow": None, "settle_once": False, "pile": None}
    res = run_one(sc, out, options)
    assert len(res.summary.resumed) == 1 and res.summary.resumed[0]["flow_chunk"] >= n - 1
    assert res.is_complete and res.summary.exits == len(read_exit_rows(res.exit_log))


def test_resume_cli_refuses_a_finished_run(reference, tmp_path, capsys):
    from silo_lmp.cli import main as cli_main

    scene_file = tmp_path / "s.yaml"
    dump_scene(scene(), scene_file)
    rc = cli_main(["run", str(scene_file), "--out", str(reference.path), "--resume", "--var", f"jam_steps={CHUNK}"])
    err = capsys.readouterr().err
    assert rc == 2 and "finished" in err and "rerun without --resume" in err
    assert reference.is_complete   # nothing touched


def test_resume_refuses_other_knobs(tmp_path):
    out = tmp_path / "run"
    run_and_kill(scene(), out, "python", 1, after=1)
    with pytest.raises(ResumeError, match="jam_steps"):
        run_scene(scene(), out, engine="python", variables={"jam_steps": 2 * CHUNK}, resume=True)
    with pytest.raises(ResumeError, match="another scene"):
        run_scene(scene().replace({"seed": 7}), out, engine="python", variables=VARS, resume=True)


def test_campaign_keeps_a_resumable_folder(tmp_path):
    """The campaign empties a failed run's folder before its rerun, unless it can be resumed."""
    from silo_lmp.campaign.execute import resumable
    from silo_lmp.run_folder.log_lines import CHECKPOINT

    folder = tmp_path / "runs" / "r1"
    folder.mkdir(parents=True)
    task = {"kind": "run", "folder": str(folder), "options": {"flow": None}}
    assert not resumable(task)                      # no checkpoint
    line = CHECKPOINT.deck(file=F.CHECKPOINT_FILES[0], step=9000, steps=24000, start=7000, jam=1000, chunk=2,
                           chunks=1, exits=30, kicks=0, wall=12.5)
    (folder / F.CHECKPOINT_INDEX).write_text(line + "\n")
    assert not resumable(task)                      # listed, but its file is gone
    (folder / F.CHECKPOINT_FILES[0]).write_bytes(b"restart")
    assert resumable(task)
    assert resumable({**task, "options": {"flow": {"target_error": 0.01}}})   # an error target resumes too
    assert not resumable({**task, "kind": "pile"})
    (folder / F.CHECKPOINT_INDEX).write_text(line[:40] + "\n")   # a line cut by the kill does not count
    assert not resumable(task)


def test_auto_interval_from_the_settle_speed(tmp_path):
    """restart_every auto: ckpt_chunks = round(300 s x the settle phase's steps per second / jam_steps),
    at least 1; the settle speed is checked against the whole run's speed measured here (same run:
    a ratio, not an absolute time)."""
    from silo_lmp.deck import write_deck
    from silo_lmp.lmp import new_lammps
    from silo_lmp.scene.model import RESTART_WALL_S

    sc = scene(restart_every="auto").replace({"protocol.flow.steps": 2000})
    deck = write_deck(sc, tmp_path / "deck")
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        t0 = time.perf_counter()
        lmp = new_lammps(["-log", "none", "-screen", "none", "-var", "deck_dir", str(deck.parent),
                          "-var", "jam_steps", "100"])
        lmp.file(str(deck))
        wall = time.perf_counter() - t0
        rate, chunks = lmp.extract_variable("settle_rate"), lmp.extract_variable("ckpt_chunks")
        steps = lmp.extract_global("ntimestep")
        lmp.close()
    finally:
        os.chdir(cwd)
    assert chunks == max(1, round(RESTART_WALL_S * rate / 100))
    assert 0.3 < rate / (steps / wall) < 10   # settling and flowing cost about the same per step


def test_resume_rigid_triangles(tmp_path):
    """Rigid triangles (fix rigid/small re-derives its bodies at every setup, reinit yes): a copy of a
    finished run's folder without its summary, resumed from the last checkpoint, ends with the same exit log."""
    import shutil

    sc = Scene(name="tri", grains=Grains(model="triangle", n=100), container=Container(width=40, hole=13),
               protocol=Protocol(flow=Flow(mode="recycle", steps=12000, restart_every=3000))).normalised()
    v = {"jam_steps": 3000}
    ref = run_scene(sc, tmp_path / "ref", engine="python", variables=v)
    shutil.copytree(ref.path, tmp_path / "cut")
    (tmp_path / "cut" / F.SUMMARY_FILE).unlink()
    res = run_scene(sc, tmp_path / "cut", engine="python", variables=v, resume=True)
    assert res.summary.resumed and res.summary.resumed[0]["flow_chunk"] == 3
    assert read_exit_rows(res.exit_log) == read_exit_rows(ref.exit_log) and res.summary.exits == ref.summary.exits


@pytest.mark.parametrize("mode", ["single", "periodic"])
def test_resume_single_pass_and_periodic(tmp_path, mode):
    """The recycler's other modes: parked grains and their parking pitch (single pass), exited grains
    waiting to be re-armed (periodic y) are in the restart file; a copy of a finished run's folder without
    its summary, resumed from its last checkpoint, ends with the same exit log."""
    import shutil

    sc = scene().replace({"protocol.flow.mode": mode, "protocol.flow.steps": 8000})
    ref = run_scene(sc, tmp_path / "ref", engine="python", variables=VARS)
    assert checkpoints(ref.path), "no checkpoint written"
    shutil.copytree(ref.path, tmp_path / "cut")
    (tmp_path / "cut" / F.SUMMARY_FILE).unlink()
    res = run_scene(sc, tmp_path / "cut", engine="python", variables=VARS, resume=True)
    assert res.summary.resumed
    assert read_exit_rows(res.exit_log) == read_exit_rows(ref.exit_log) and res.summary.exits == ref.summary.exits
