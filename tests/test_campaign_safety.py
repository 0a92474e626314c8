"""A campaign never loses a file and never hangs on a missing engine (issue 21 item 3).

On a one-run campaign of 150 disks (seconds): a plan-time refusal writes nothing; a finished
campaign's run folders hold only what silo-lmp wrote (so ``--rerun-all`` may empty them); a changed
run option is refused; a file of the user in a run folder that must be rerun is never removed, the
rerun is refused naming it. Without LAMMPS: ``--cluster slurm`` without a working Slurm and
``--scheduler`` to a closed port give one line within seconds.
"""

import os
import time
from pathlib import Path

import pytest
import yaml

from silo_lmp.cli import main as cli_main
from silo_lmp.run_folder import RunFolder
from silo_lmp.run_folder.campaign import CampaignFolder
from silo_lmp.run_folder.ownership import survey

#: one run of 150 disks, 3000 flow steps
ONE_RUN = {"name": "one", "scene": {"name": "one", "grains": {"n": 150}, "container": {"width": 12, "hole": 4},
                                     "protocol": {"flow": {"steps": 3000}}},
           "measure": {"block_steps": 500, "n_blocks": 4, "transient_steps": 500, "sample_steps": 250}}
#: seconds within which a missing engine must be reported (the probes' own timeouts are 5-10 s)
QUICK_S = 15


def _write(path: Path, data: dict) -> Path:
    path.write_text(yaml.safe_dump(data))
    return path


def _campaign(capsys, *argv) -> tuple[int, str]:
    rc = cli_main(["campaign", *map(str, argv), "--quiet", "--workers", "1", "--no-analysis"])
    return rc, capsys.readouterr().err


def test_a_campaign_removes_only_what_silo_lmp_wrote(tmp_path, capsys):
    out = tmp_path / "camp"
    # a plan-time refusal leaves nothing behind: the corrected file is then accepted as new
    bad = _write(tmp_path / "one.yaml", {**ONE_RUN, "measure": {**ONE_RUN["measure"], "transient_steps": 3000}})
    rc, err = _campaign(capsys, bad, "--out", out)
    assert rc == 2 and "measure.transient_steps = 3000" in err and "protocol.flow.steps = 3000" in err
    assert not out.exists()
    good = _write(tmp_path / "one.yaml", ONE_RUN)
    assert _campaign(capsys, good, "--out", out)[0] == 0
    cf = CampaignFolder(out)
    assert cf.is_campaign and cf.marker.files["campaign.yaml"] is not None
    run = RunFolder(cf.run_dir("one"))
    # everything in a finished run folder is listed by its marker: a rerun may empty it
    assert survey(run.path).foreign == [] and survey(run.path).edited == []
    attempt = run.summary.campaign["attempt"]
    # an added error target is refused like a changed base scene, naming it; nothing rerun
    target = _write(tmp_path / "target.yaml", {**ONE_RUN, "run": {"flow": {"target_error": 0.05, "block_steps": 500,
                                                                          "min_blocks": 2, "max_steps": 4000}}})
    rc, err = _campaign(capsys, target, "--out", out)
    assert rc == 2 and "run.flow" in err and "run options differ" in err and "--rerun-all" in err
    assert RunFolder(cf.run_dir("one")).summary.campaign["attempt"] == attempt
    # a user's file in a run folder that must be rerun (its summary gone: a partial run): refused, kept
    notes = run.path / "my_notes.txt"
    notes.write_text("mine\n")
    run.summary_file.unlink()
    for extra in ((), ("--rerun-all",)):
        rc, err = _campaign(capsys, good, "--out", out, *extra)
        assert rc == 2 and "my_notes.txt" in err and "never removes a file it did not write" in err, err
        assert notes.read_text() == "mine\n"
    # moved away, the run reruns; --rerun-all then reruns a finished campaign (its folders are silo-lmp's)
    notes.unlink()
    assert _campaign(capsys, good, "--out", out)[0] == 0
    second = RunFolder(cf.run_dir("one")).summary.campaign["attempt"]
    assert second != attempt
    assert _campaign(capsys, good, "--out", out, "--rerun-all")[0] == 0
    assert RunFolder(cf.run_dir("one")).summary.campaign["attempt"] not in (attempt, second)


def _fake_commands(folder: Path, script: str, names=("sbatch", "squeue", "scancel", "sinfo")) -> Path:
    folder.mkdir()
    for n in names:
        p = folder / n
        p.write_text("#!/bin/sh\n" + script)
        p.chmod(0o755)
    return folder


@pytest.mark.parametrize("kind", ["missing", "no_controller", "hangs"])
def test_cluster_slurm_without_a_working_slurm_is_one_line_within_seconds(kind, tmp_path, capsys, monkeypatch):
    from silo_lmp.campaign import engine

    good = _write(tmp_path / "one.yaml", ONE_RUN)
    if kind == "missing":
        bin_dir = _fake_commands(tmp_path / "bin", "", names=())
    elif kind == "no_controller":
        bin_dir = _fake_commands(tmp_path / "bin", "echo 'slurm_load_partitions: Unable to contact slurm controller "
                                 "(connect failure)' >&2; exit 1\n")
    else:
        import shutil

        bin_dir = _fake_commands(tmp_path / "bin", f"{shutil.which('sleep')} 60\n")
        monkeypatch.setattr(engine, "PROBE_TIMEOUT_S", 2)
    monkeypatch.setenv("PATH", str(bin_dir))
    t0 = time.perf_counter()
    rc, err = _campaign(capsys, good, "--out", tmp_path / "out", "--cluster", "slurm")
    assert time.perf_counter() - t0 < QUICK_S
    assert rc == 2 and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
    expect = {"missing": "sbatch, squeue, scancel, sinfo not found on PATH",
              "no_controller": "Unable to contact slurm controller", "hangs": "did not answer within 2 s"}[kind]
    assert err.startswith("silo-lmp campaign: error: --cluster slurm: ") and expect in err, err
    assert not (tmp_path / "out").exists()


def test_scheduler_at_a_closed_port_is_one_line_within_seconds(tmp_path, capsys):
    import socket

    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()   # nothing listens there now
    good = _write(tmp_path / "one.yaml", ONE_RUN)
    t0 = time.perf_counter()
    rc, err = _campaign(capsys, good, "--out", tmp_path / "out", "--scheduler", f"tcp://127.0.0.1:{port}")
    assert time.perf_counter() - t0 < QUICK_S
    assert rc == 2 and f"--scheduler tcp://127.0.0.1:{port}: cannot connect" in err, err
    assert not (tmp_path / "out").exists()


def test_a_power_tower_in_a_derived_key_is_refused_at_once(tmp_path, capsys):
    bad = _write(tmp_path / "tower.yaml", {**ONE_RUN, "sweep": {"derived": {"grains.n": "10**10**10"}}})
    t0 = time.perf_counter()
    rc, err = _campaign(capsys, bad, "--out", tmp_path / "out")
    assert time.perf_counter() - t0 < 5
    assert rc == 2 and "sweep.derived.grains.n = '10**10**10'" in err
    assert not (tmp_path / "out").exists() and os.listdir(tmp_path) == ["tower.yaml"]
