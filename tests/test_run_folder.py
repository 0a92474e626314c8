"""The run-folder contract and what silo-lmp may touch in a folder (docs/CONTRACTS.md).

User files survive every command; output names that would collide or leave the folder are
refused naming the key; the marker lists exactly what silo-lmp wrote; its hashes catch a
hand-edited deck; the typed summary round-trips; the deck's log lines parse back.
"""

import hashlib
import json
import os
from pathlib import Path

import pytest

from silo_lmp.cli import main as cli_main
from silo_lmp.deck import build, write_deck
from silo_lmp.run_folder import (
    FolderInTheWay, RunFolder, RunGeometry, RunSummary, SummaryError, log_lines, read_marker,
)
from silo_lmp.run_folder import files as F
from silo_lmp.run_folder.ownership import OutputFolder, file_hash, survey
from silo_lmp.runner import parse_log, run_scene
from silo_lmp.scene import Container, Dump, Flow, Grains, Outputs, Protocol, Restart, Scene, SceneError, dump_scene
from silo_lmp.scene import load_scene, scene_from_dict
from support.runs import fake_summary

USER_TEXT = "# my own notes, not silo-lmp's\n"


def tiny(mode="none", steps=0, outputs=None):
    """150 disks, W = 12, D = 4: settles in about a second."""
    return Scene(name="tiny", grains=Grains(n=150), container=Container(width=12, hole=4),
                 protocol=Protocol(flow=Flow(mode=mode, steps=steps)), outputs=outputs or Outputs()).normalised()


def snapshot(folder: Path) -> dict:
    """relative path -> sha256 of every file under ``folder``."""
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def user_folder(tmp_path) -> Path:
    """A folder as a user keeps it: their commented scene, a job script, their own dump, an analysis folder."""
    d = tmp_path / "mine"
    (d / "analysis").mkdir(parents=True)
    dump_scene(tiny(), d / "scene.yaml")
    (d / "scene.yaml").write_text("# my commented scene\n" + (d / "scene.yaml").read_text())
    (d / "restart.sh").write_text("#!/bin/sh\nsbatch job\n")
    (d / "old.lammpstrj").write_text("ITEM: TIMESTEP\n0\n")
    (d / "analysis" / "notes.txt").write_text(USER_TEXT)
    return d


# -- output names ------------------------------------------------------------------------------

@pytest.mark.parametrize("key,outputs,expect", [
    ("outputs.dump.file", Outputs(dump=Dump(file="exits.log")), "exits.log"),
    ("outputs.dump.file", Outputs(dump=Dump(file="summary.json")), "summary.json"),
    ("outputs.dump.file", Outputs(dump=Dump(file="scene.yaml")), "scene.yaml"),
    ("outputs.dump.file", Outputs(dump=Dump(file="log.lammps")), "log.lammps"),
    ("outputs.dump.file", Outputs(dump=Dump(file=".silo-lmp.json")), ".silo-lmp.json"),
    ("outputs.dump.file", Outputs(dump=Dump(file="deck")), "deck"),
    ("outputs.dump.file", Outputs(dump=Dump(file="../elsewhere")), "plain file name"),
    ("outputs.dump.file", Outputs(dump=Dump(file="/data/abs.lammpstrj")), "plain file name"),
    ("outputs.dump.file", Outputs(dump=Dump(file="sub/d.lammpstrj")), "plain file name"),
    ("outputs.dump.file", Outputs(dump=Dump(file="..")), "plain file name"),
    ("outputs.dump.file", Outputs(dump=Dump(file="walls.lammpstrj"), wall_forces=True), "wall-force dump"),
    ("outputs.restart.file", Outputs(restart=Restart(file="../r.*.bin")), "plain file name"),
    ("outputs.restart.file", Outputs(restart=Restart(file="summary.json")), "summary.json"),
    ("outputs.restart.file", Outputs(dump=Dump(file="restart.5.bin"), restart=Restart()), "outputs.dump.file"),
])
def test_output_names_that_collide_or_leave_the_folder_are_refused(key, outputs, expect):
    with pytest.raises(SceneError, match=rf"^{key.replace('.', r'[.]')} = .*{expect.replace('.', '[.]')}"):
        Scene(outputs=outputs).normalised()


def test_yaml_output_names_are_checked_like_python_ones():
    with pytest.raises(SceneError, match=r"^s\.yaml: outputs\.dump\.file = 'exits\.log'"):
        scene_from_dict({"outputs": {"dump": {"file": "exits.log"}}}, source="s.yaml")


# -- ownership rules (no LAMMPS) ------------------------------------------------------------

def test_marker_hashes_and_survey(tmp_path):
    d = tmp_path / "out"
    with OutputFolder(d, "analysis", hash_all=True):
        (d / "a.csv").write_text("x\n1\n")
        (d / "sub").mkdir()
        (d / "sub" / "b.json").write_text("{}")
    m = read_marker(d)
    assert m.kind == "analysis" and m.dirs == ["sub"]
    assert m.files == {"a.csv": file_hash(d / "a.csv"), "sub/b.json": file_hash(d / "sub" / "b.json")}
    (d / "mine.txt").write_text(USER_TEXT)
    (d / "a.csv").write_text("edited\n")
    s = survey(d)
    assert s.edited == [d / "a.csv"] and s.foreign == [d / "mine.txt"] and d / "sub" / "b.json" in s.ours


def test_output_folder_refuses_foreign_files_and_keeps_them_with_overwrite(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    (d / "mine.txt").write_text(USER_TEXT)
    with pytest.raises(FolderInTheWay, match=r"mine\.txt, not written by silo-lmp.*--overwrite"):
        with OutputFolder(d, "analysis"):
            pass
    assert sorted(os.listdir(d)) == ["mine.txt"]
    with OutputFolder(d, "analysis", overwrite=True, hash_all=True):
        (d / "new.csv").write_text("1\n")
    assert (d / "mine.txt").read_text() == USER_TEXT
    assert set(read_marker(d).files) == {"new.csv"}
    # a second session removes only what silo-lmp wrote
    with OutputFolder(d, "analysis", overwrite=True):
        pass
    assert sorted(os.listdir(d)) == [F.MARKER_FILE, "mine.txt"]


def test_a_name_taken_by_someone_elses_file_is_refused_even_with_overwrite(tmp_path):
    d = tmp_path / "deck"
    d.mkdir()
    (d / "in.silo").write_text("# my own deck\n")
    for overwrite in (False, True):
        with pytest.raises(FolderInTheWay, match=r"in\.silo is not silo-lmp's and in the way"):
            write_deck(tiny(), d, overwrite=overwrite)
    assert (d / "in.silo").read_text() == "# my own deck\n" and sorted(os.listdir(d)) == ["in.silo"]


def test_writers_never_replace_a_kept_file_of_someone_else(tmp_path):
    from silo_lmp.analysis.outputs import write_json

    d = tmp_path / "out"
    d.mkdir()
    (d / "beverloo.json").write_text(USER_TEXT)
    with OutputFolder(d, "analysis", overwrite=True):
        with pytest.raises(FolderInTheWay, match="beverloo.json: not written by silo-lmp"):
            write_json(d / "beverloo.json", {"k": 2.2})
    assert (d / "beverloo.json").read_text() == USER_TEXT


# -- deck folders ---------------------------------------------------------------------------

def test_deck_marker_lists_exactly_the_deck_and_detects_a_hand_edit(tmp_path, capsys):
    d = tmp_path / "mydeck"
    d.mkdir()
    (d / "job.sh").write_text(USER_TEXT)        # a deck folder may hold other files: kept
    f = tmp_path / "s.yaml"
    dump_scene(tiny(), f)
    assert cli_main(["deck", str(f), "-o", str(d)]) == 0
    m = read_marker(d)
    assert m.kind == "deck" and set(m.files) == {"in.silo", "silo.data"}
    assert all(m.files[n] == file_hash(d / n) for n in m.files)
    assert (d / "in.silo").read_text() == build(tiny()).text and (d / "job.sh").read_text() == USER_TEXT
    # regenerating an untouched deck is fine
    assert cli_main(["deck", str(f), "-o", str(d)]) == 0
    # a hand edit is detected by its hash: refused, untouched, until --overwrite
    edited = (d / "in.silo").read_text() + "# my change\n"
    (d / "in.silo").write_text(edited)
    capsys.readouterr()
    assert cli_main(["deck", str(f), "-o", str(d)]) == 2
    err = capsys.readouterr().err
    assert "in.silo was written by silo-lmp and changed since" in err and "--overwrite" in err
    assert (d / "in.silo").read_text() == edited
    assert cli_main(["deck", str(f), "-o", str(d), "--overwrite"]) == 0
    assert (d / "in.silo").read_text() == build(tiny()).text and (d / "job.sh").read_text() == USER_TEXT


def test_deck_into_a_file_is_a_clear_error(tmp_path, capsys):
    (tmp_path / "x").write_text(USER_TEXT)
    assert cli_main(["deck", "--default", "-o", str(tmp_path / "x")]) == 2
    assert "exists and is not a folder" in capsys.readouterr().err
    assert (tmp_path / "x").read_text() == USER_TEXT


# -- run folders ----------------------------------------------------------------------------

def test_run_into_a_users_folder_stops_and_touches_nothing(tmp_path, capsys):
    d = user_folder(tmp_path)
    before = snapshot(d)
    assert cli_main(["run", str(d / "scene.yaml"), "--out", str(d), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "scene.yaml is not silo-lmp's and in the way" in err
    assert snapshot(d) == before
    # --overwrite never replaces a file silo-lmp did not write: still refused
    assert cli_main(["run", str(d / "scene.yaml"), "--out", str(d), "--quiet", "--overwrite"]) == 2
    assert snapshot(d) == before


def test_run_beside_user_files_with_overwrite_keeps_them_and_lists_exactly_its_own(tmp_path, capsys):
    d = user_folder(tmp_path)
    scene_file = tmp_path / "scene_elsewhere.yaml"
    os.replace(d / "scene.yaml", scene_file)
    before = snapshot(d)
    assert cli_main(["run", str(scene_file), "--out", str(d), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "analysis/" in err and "restart.sh" in err and "old.lammpstrj" in err and "--overwrite" in err
    assert snapshot(d) == before
    assert cli_main(["run", str(scene_file), "--out", str(d), "--quiet", "--overwrite"]) == 0
    after = snapshot(d)
    assert {k: after[k] for k in before} == before        # every user file intact
    m = read_marker(d)
    written = set(after) - set(before) - {F.MARKER_FILE}
    assert m.kind == "run" and set(m.files) | {f"deck/{n}" for n in ("in.silo", "silo.data", F.MARKER_FILE)} \
        == written
    assert set(m.files) == {"scene.yaml", "summary.json", "log.lammps"} and m.dirs == ["deck"]
    assert m.files["scene.yaml"] == file_hash(d / "scene.yaml")
    run = RunFolder(d)
    assert run.is_complete and load_scene(run.scene_file) == tiny()


def test_rerun_removes_only_what_silo_lmp_wrote(tmp_path):
    d = tmp_path / "run"
    outs = Outputs(dump=Dump(every=200, phases=("settle",)))
    run_scene(tiny(outputs=outs), d, echo=False)
    assert (d / "dump.lammpstrj").is_file() and "dump.lammpstrj" in read_marker(d).files
    (d / "mine.txt").write_text(USER_TEXT)
    with pytest.raises(FolderInTheWay, match=r"mine\.txt"):
        run_scene(tiny(), d, echo=False)
    assert (d / "dump.lammpstrj").is_file()
    run = run_scene(tiny(), d, echo=False, overwrite=True)
    assert not (d / "dump.lammpstrj").exists() and (d / "mine.txt").read_text() == USER_TEXT
    assert run.is_complete and run.dump_file is None


def test_rerun_with_the_folders_own_scene_and_analysis(tmp_path):
    """`silo-lmp run DIR/scene.yaml --out DIR --analyze` twice: the normalised scene and the analysis
    are silo-lmp's, so the second run replaces them; an edited scene.yaml is never replaced."""
    d = tmp_path / "run"
    run_scene(tiny(mode="recycle", steps=400), d, echo=False)
    assert cli_main(["run", str(d / "scene.yaml"), "--out", str(d), "--quiet", "--analyze"]) == 0
    assert (d / "analysis" / "run" / F.ANALYSIS_FILE).is_file()
    assert cli_main(["run", str(d / "scene.yaml"), "--out", str(d), "--quiet", "--analyze"]) == 0
    text = (d / "scene.yaml").read_text() + "# my comment\n"
    (d / "scene.yaml").write_text(text)
    with pytest.raises(FolderInTheWay, match="is the scene being run"):
        run_scene(tiny(mode="recycle", steps=400), d, echo=False, overwrite=True, scene_file=d / "scene.yaml")
    assert (d / "scene.yaml").read_text() == text


def test_analyze_out_replaces_only_its_own_outputs(tmp_path, capsys):
    d = tmp_path / "run"
    run_scene(tiny(mode="recycle", steps=400), d, echo=False)
    out = tmp_path / "results"
    out.mkdir()
    (out / "mine.txt").write_text(USER_TEXT)
    assert cli_main(["analyze", str(d), "--out", str(out), "--quiet", "--no-beverloo"]) == 2
    assert "mine.txt" in capsys.readouterr().err and sorted(os.listdir(out)) == ["mine.txt"]
    os.remove(out / "mine.txt")
    # blocks that fit the 400-step flow (else the flux is not measured: exit status 1)
    short = ["--block-steps", "100", "--sample-steps", "20", "--steady", "none"]
    assert cli_main(["analyze", str(d), "--out", str(out), "--quiet", "--no-figures", *short]) == 0
    res = out / "run" / F.ANALYSIS_FILE
    res.write_text("{}")   # edited: refused until --overwrite
    assert cli_main(["analyze", str(d), "--out", str(out), "--quiet", "--no-figures", *short]) == 2
    assert "changed since" in capsys.readouterr().err and res.read_text() == "{}"
    assert cli_main(["analyze", str(d), "--out", str(out), "--quiet", "--no-figures", "--overwrite", *short]) == 0
    assert json.loads(res.read_text())["exits_log"]["n_total"] >= 0


# -- the typed summary and the log lines ----------------------------------------------------

def test_summary_round_trip_and_clear_errors(tmp_path):
    g = RunGeometry("disk", 1.0, 0.0, -2.0, 2.0, -6.0, 6.0, 10.0, 1e-3, 1.0, 0.125)
    s = fake_summary(g, settle=100, hole_opened=100, final=600, wall_time_s=3.0)
    p = s.write(tmp_path / "summary.json")
    assert RunSummary.read(p) == s and s.flow_steps == 500 and s.wall_time_per_step == pytest.approx(3.0 / 600)
    d = s.to_dict()
    assert d["geometry"]["hole"] == 4.0 and d["geometry"]["width"] == 12.0
    v1 = dict(d)
    del v1["version"]                    # summaries before the typed summary: version 1, same keys
    assert RunSummary.from_dict(v1) == s
    with pytest.raises(SummaryError, match="summary version 99"):
        RunSummary.from_dict(dict(d, version=99))
    with pytest.raises(SummaryError, match=r"geometry: unknown key\(s\) \['holes'\]"):
        RunSummary.from_dict(dict(d, geometry=dict(d["geometry"], holes=3)))
    (tmp_path / "bad.json").write_text("{not json")
    with pytest.raises(SummaryError, match="bad.json: not valid JSON"):
        RunSummary.read(tmp_path / "bad.json")


def test_log_lines_rendered_by_the_deck_parse_back():
    deck = build(tiny(mode="recycle", steps=100)).text
    for line in (log_lines.SETTLE_CHECK, log_lines.HOLE_OPENED, log_lines.FLOW_DONE):
        assert line.deck(**{f: f"$({f})" for f in line.fields}).split(" $(")[0] in deck
    printed = ("silo-lmp: settle step 1000 KE/grain 3.2e-03\n"
               "silo-lmp: settled at step 3000 KE/grain 1.500000e-06\n"
               "silo-lmp: hole opened at step 3000 with 612 atoms\n"
               "silo-lmp: flow done at step 3100\n")
    info = parse_log(printed)
    assert (info.settled, info.settle_steps, info.hole_opened_step, info.atoms, info.final_step) == \
        (True, 3000, 3000, 612, 3100)
    assert info.rest_ke_per_grain == pytest.approx(1.5e-6) and not info.nan_in_thermo
    assert parse_log("silo-lmp: NOT at rest after settling: KE/grain 1e-2 >= 1e-3\n").settled is False
