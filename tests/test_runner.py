"""Runner and run-time physics of the decks: settling, walls, plug, rigid triangles, guards."""

import dataclasses
import json
import math
import os
import re

import numpy as np
import pytest

from silo_lmp.cli import main as cli_main
from silo_lmp.deck import write_deck
from silo_lmp.deck.fill import triangle_body
from silo_lmp.physics.contact import wca_energy
from silo_lmp.lmp import new_lammps
from silo_lmp.run_folder import SUMMARY_VERSION, FolderInTheWay, RunFolder, RunSummary
from silo_lmp.runner import RunError, run_scene
from silo_lmp.scene import (
    Container, Dump, Flow, Grains, Guards, Outputs, Protocol, Scene, SceneError, Settle, SiloLayout, dump_scene, load_scene,
)

CONTRACT_KEYS = {"grain_model", "grain_diameter", "base_y", "hole_lo", "hole_hi", "x_lo", "x_hi", "width",
                 "hole", "gravity", "dt", "disk_diameter", "moment_of_inertia", "mass"}


def small(mode="recycle", steps=2000, **kw):
    """200 disks, W = 15, D = 5: settles in a few thousand steps (< 1 s)."""
    return Scene(name="small", grains=Grains(n=200), container=Container(width=15, hole=5),
                 protocol=Protocol(flow=Flow(mode=mode, steps=steps), **kw)).normalised()


def run_in_process(scene, tmp_path, variables=()):
    """Write the deck, run it in-process and return the open LAMMPS instance."""
    deck = write_deck(scene, tmp_path / "deck")
    args = ["-log", "none", "-screen", "none", "-var", "deck_dir", str(deck.parent)]
    for k, v in variables:
        args += ["-var", k, str(v)]
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = new_lammps(args)
        lmp.file(str(deck))
    finally:
        os.chdir(cwd)
    return lmp


def atoms(lmp):
    n = lmp.get_natoms()
    ids = np.asarray(lmp.numpy.extract_atom("id"))[:n].copy()
    order = np.argsort(ids)
    x = np.asarray(lmp.numpy.extract_atom("x"))[:n][order].copy()
    v = np.asarray(lmp.numpy.extract_atom("v"))[:n][order].copy()
    t = np.asarray(lmp.numpy.extract_atom("type"))[:n][order].copy()
    m = np.asarray(lmp.numpy.extract_atom("rmass"))[:n][order].copy()
    return ids[order], x, v, t, m


def data_positions(deck_dir):
    """(type, x, y) of every atom as written in silo.data, in id order."""
    text = (deck_dir / "silo.data").read_text()
    block = text.split("Atoms # sphere\n\n", 1)[1].split("\n\n", 1)[0]
    rows = sorted((int(c[0]), int(c[1]), float(c[4]), float(c[5])) for c in (r.split() for r in block.splitlines()))
    return np.array([r[1:] for r in rows])


def test_settle_reaches_rest_walls_fixed_plug_removed_n_constant(tmp_path):
    s = small(mode="none")
    layout = SiloLayout(s)
    lmp = run_in_process(s, tmp_path)
    try:
        ids, x, v, t, m = atoms(lmp)
        grains = t == 1
        # rest criterion, recomputed independently from the velocities: KE per grain < rest_ke
        ke = 0.5 * (m[grains, None] * v[grains] ** 2).sum() / s.grains.n
        assert ke < s.protocol.settle.rest_ke
        # walls and plug did not move: bit-identical to the data file, which is the geometry
        start = data_positions(tmp_path / "deck")
        assert np.array_equal(x[t == 2][:, :2], start[start[:, 0] == 2][:, 1:])
        assert np.array_equal(x[t == 3][:, :2], start[start[:, 0] == 3][:, 1:])
        assert np.allclose(start[start[:, 0] == 2][:, 1:], np.array(layout.base + layout.sides), rtol=0, atol=1e-10)
        # no grain fell through the plugged hole
        assert x[grains, 1].min() > 0.0
        n0 = lmp.get_natoms()
        # open hole already done by the deck: run the flow and see grains leave below the base
        lmp.command("run 600")
        ids2, x2, *_ = atoms(lmp)
        assert lmp.get_natoms() == n0 and np.array_equal(ids2, ids)
        assert (x2[t == 1, 1] < 0.0).sum() > 0, "no grain passed the opened hole"
        assert np.array_equal(x2[t == 3][:, :2], start[start[:, 0] == 3][:, 1:])
        assert np.array_equal(x2[t == 2][:, :2], start[start[:, 0] == 2][:, 1:])
    finally:
        lmp.close()


def test_triangles_stay_rigid_and_do_not_self_interact(tmp_path):
    s = Scene(name="tri", grains=Grains(model="triangle", n=30), container=Container(width=20, hole=8),
              protocol=Protocol(flow=Flow(mode="none"))).normalised()
    g = s.grains
    body = triangle_body(g.spacing, g.r_c)
    ref = np.linalg.norm(body[:, None, :] - body[None, :, :], axis=2)
    # centre-to-corner distance < r_c: an intra-grain pair WOULD feel Eq. (3) without the exclusion
    assert ref[0, 3] < g.r_c
    lmp = run_in_process(s, tmp_path, [("settle_chunk", 2000), ("settle_max_chunks", 2), ("settle_strict", 0)])
    try:
        lmp.command("run 1000")  # flow with the hole open
        _, x, _, t, _ = atoms(lmp)
        pos = x[t == 1][:, :2].reshape(g.n, 4, 2)
        dist = np.linalg.norm(pos[:, :, None, :] - pos[:, None, :, :], axis=3)
        assert np.abs(dist - ref[None]).max() < 1e-8
        assert np.abs(x[t == 1][:, 2]).max() == 0.0
    finally:
        lmp.close()
    # one isolated triangle: zero pair energy (intra pairs excluded), it falls freely
    one = Scene(name="one", grains=Grains(model="triangle", n=1), container=Container(width=20, hole=8),
                protocol=Protocol(flow=Flow(mode="none"))).normalised()
    lmp = run_in_process(one, tmp_path / "one", [("settle_chunk", 1), ("settle_max_chunks", 1),
                                                ("settle_strict", 0)])
    try:
        lmp.command("compute pe_test all pe")
        lmp.command("thermo_style custom step c_pe_test")
        lmp.command("run 0")
        assert lmp.extract_compute("pe_test", 0, 0) == 0.0
        # control: with only the wall exclusions the same grain has the energy of its
        # three centre-corner pairs at rho = 1.6 r_c / sqrt(3) (Eq. 3, shifted WCA)
        lmp.command("neigh_modify exclude none")
        for pair in ("2 2", "2 3", "3 3", "1 3"):
            lmp.command(f"neigh_modify exclude type {pair}")
        lmp.command("run 0")
        rho = ref[0, 3]
        assert lmp.extract_compute("pe_test", 0, 0) == pytest.approx(3 * wca_energy(rho), rel=1e-9)
    finally:
        lmp.close()


def test_run_scene_python_writes_contract_summary(tmp_path):
    s = small(mode="periodic", steps=500)
    out = tmp_path / "run"
    run = run_scene(s, out, engine="python", echo=False)
    assert isinstance(run, RunFolder) and run.path == out.resolve() and run.is_complete
    data = json.loads((out / "summary.json").read_text())
    assert RunSummary.from_dict(data) == run.summary and data["version"] == SUMMARY_VERSION
    assert set(data["geometry"]) == CONTRACT_KEYS
    g = run.geometry
    assert g.hole == 5.0 and g.width == 15.0 and g.grain_model == "disk" and g.hole_lo == -2.5
    summ = run.summary
    assert summ.settled is True and summ.steps.final == summ.steps.settle + 500 == summ.steps.hole_opened + 500
    assert summ.seeds.fill == s.seed and summ.versions["lammps"] and summ.rest_ke_per_grain < s.protocol.settle.rest_ke
    assert load_scene(run.scene_file) == s and run.scene_dict == run.summary.scene
    assert run.scene_file.is_file() and run.deck_file.is_file() and run.log_file.is_file()
    assert not list(out.glob("*.tmp*")) and not list(out.glob(".*.tmp*"))


@pytest.mark.mpi
def test_run_scene_mpirun_two_ranks_recycle(tmp_path):
    out = tmp_path / "run2"
    summ = run_scene(small(steps=1500), out, np=2, echo=False).summary
    assert summ.engine == "lmp" and summ.np == 2 and summ.settled
    # LAMMPS's timer breakdown of both phases, from the 2-rank log (docs/CONTRACTS.md "timing")
    flow = summ.timing.flow
    assert flow.procs == 2 and flow.steps == summ.flow_steps == 1500 and summ.timing.settle.procs == 2
    assert flow.sections_s["Comm"] > 0 and sum(flow.sections_pct.values()) == pytest.approx(100, abs=0.1)
    assert (out / "exits.log").read_text().startswith("# silo-lmp exit log v1")


def test_overlap_guard_stops_the_run_with_a_clear_error(tmp_path):
    # a guard distance just below contact (0.98 r_c) is crossed by the first collisions
    s = small(guards=Guards(min_distance=0.98 * Grains().r_c, every=10))
    with pytest.raises(RunError, match="excessive overlap"):
        run_scene(s, tmp_path / "g", engine="python", echo=False)
    assert not (tmp_path / "g" / "summary.json").exists()


def test_unstable_run_is_stopped_by_a_guard_not_written(tmp_path):
    # dt far beyond 2/omega_max (forced past the pre-run check): the run-time guards must stop it
    s = Scene(name="blowup", dt=0.05, grains=Grains(n=200), container=Container(width=15, hole=5)).normalised()
    with pytest.raises(RunError, match=r"excessive overlap|NaN|unstable|lost") as ei:
        run_scene(s, tmp_path / "b", engine="python", echo=False, check_dt=False)
    # the pre-run warning is not lost: it comes with the error (there is no summary to hold it)
    assert "warning: dt = 0.05 is unstable" in str(ei.value)
    assert not (tmp_path / "b" / "summary.json").exists()


def test_not_at_rest_is_an_error_when_strict(tmp_path):
    s = small(settle=Settle(chunk=100, max_chunks=2))
    with pytest.raises(RunError, match="not at rest"):
        run_scene(s, tmp_path / "r", engine="python", echo=False)


def test_unstable_dt_refused_before_running(tmp_path):
    with pytest.raises(SceneError, match=r"^dt = "):
        run_scene(Scene(dt=0.01).normalised(), tmp_path / "dt", echo=False)
    assert not (tmp_path / "dt").exists()


def test_cli_deck_and_bad_scene_message(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    dump_scene(small(mode="none"), f)
    assert cli_main(["deck", str(f), "-o", str(tmp_path / "d")]) == 0
    assert (tmp_path / "d" / "in.silo").is_file() and (tmp_path / "d" / "silo.data").is_file()
    bad = tmp_path / "bad.yaml"
    bad.write_text("grains: {n: -3}\n")
    assert cli_main(["deck", str(bad), "-o", str(tmp_path / "e")]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml: grains.n = -3" in err and "positive integer" in err


def test_cli_run_then_analyze_exit_log_agrees_with_recycler_count(tmp_path, capsys):
    """`silo-lmp run SCENE --analyze`: the analysis of the run folder counts exactly the exits the
    recycler logged (the log's line count), and its flux is that count over the measured span."""
    f = tmp_path / "s.yaml"
    dump_scene(small(steps=3000), f)
    out = tmp_path / "run"
    assert cli_main(["run", str(f), "--out", str(out), "--quiet", "--analyze"]) == 0
    res = json.loads((out / "analysis" / "run" / "analysis.json").read_text())
    n_log = sum(1 for line in (out / "exits.log").read_text().splitlines() if not line.startswith("#"))
    assert n_log > 0 and res["exits_log"]["n_total"] == n_log
    assert res["flux_source"] == "log" and res["flux_log"]["flux"]["mean"] > 0


def test_rerun_into_a_run_folder_clears_the_previous_outputs(tmp_path):
    """A second run into the same folder must not leave the first run's dump, exit log or analysis
    beside its results (they would be analyzed with the new scene's geometry)."""
    out = tmp_path / "run"
    first = small(steps=300)
    first = dataclasses.replace(first, outputs=Outputs(dump=Dump(every=100))).normalised()
    run_scene(first, out, engine="python", echo=False)
    assert (out / "dump.lammpstrj").is_file()
    summ = run_scene(small(mode="periodic", steps=200), out, engine="python", echo=False).summary
    assert not (out / "dump.lammpstrj").exists()
    assert "dump.lammpstrj" not in summ.files
    # the periodic-y run logs exits itself; the log is the new run's, not the old one
    log = (out / "exits.log")
    assert not log.exists() or log.stat().st_mtime >= (out / "scene.yaml").stat().st_mtime


def test_run_refuses_a_non_empty_folder_that_is_not_a_run_folder(tmp_path):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("precious")
    with pytest.raises(FolderInTheWay, match=r"notes\.txt.*not written by silo-lmp.*--overwrite"):
        run_scene(small(steps=100), out, engine="python", echo=False)
    assert (out / "notes.txt").read_text() == "precious" and sorted(os.listdir(out)) == ["notes.txt"]
