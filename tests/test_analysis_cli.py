"""``silo-lmp analyze`` over a set of synthetic run folders: Beverloo fit and single-pass curves."""

import json

import numpy as np
import pytest

from silo_lmp.analysis import write_dump
from silo_lmp.cli import main as cli_main
from silo_lmp.run_folder import RunFolder, RunGeometry
from support.runs import fake_summary, write_fake_run

DT = 1e-3
C_TRUE, K_TRUE, D_GRAIN = 1.2, 1.5, 1.0
HOLES = (4.0, 6.0, 8.0, 10.0, 12.0, 14.0)
N_COLS, V, EVERY, N_FRAMES = 4, 6.0, 20, 201   # 4 time units per run
COLUMN_LENGTH = 20.0


def stream_run(folder, hole):
    """Run folder with a dump of a uniform stream of flux C (D - k d)^1.5 and its summary.json."""
    flux = C_TRUE * (hole - K_TRUE * D_GRAIN) ** 1.5
    spacing = N_COLS * V / flux
    per_col = int(np.ceil(COLUMN_LENGTH / spacing))
    period = per_col * spacing
    y0 = np.concatenate([np.arange(per_col) * spacing + 0.05 + c * spacing / N_COLS for c in range(N_COLS)])
    n = y0.size
    x0 = np.repeat(np.linspace(-hole / 3, hole / 3, N_COLS), per_col) + 25.0
    frames = []
    for k in range(N_FRAMES):
        y = -1.5 + np.mod(y0 - V * k * EVERY * DT + 1.5, period)
        frames.append({"step": k * EVERY, "box": ((0.0, 50.0), (-3.0, period + 1.0), (-0.5, 0.5)),
                       "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n), "mol": np.arange(1, n + 1),
                                 "x": x0, "y": y, "z": np.zeros(n), "vx": np.full(n, 0.01 * hole),
                                 "vy": np.full(n, -V), "vz": np.zeros(n), "omegaz": np.zeros(n)}})
    folder.mkdir()
    write_dump(folder / "dump.lammpstrj", frames)
    geo = RunGeometry(grain_model="disk", grain_diameter=D_GRAIN, base_y=0.0, hole_lo=25 - hole / 2,
                      hole_hi=25 + hole / 2, x_lo=0.0, x_hi=50.0, gravity=10.0, dt=DT, disk_diameter=1.0,
                      moment_of_inertia=0.125)
    write_fake_run(folder, fake_summary(geo, final=6000, wall_time_s=12.0), extra_files=["dump.lammpstrj"])
    return flux


def test_beverloo_over_run_folders(tmp_path, capsys):
    fluxes = [stream_run(tmp_path / f"D{h:g}", h) for h in HOLES]
    out = tmp_path / "out"
    rc = cli_main(["analyze", *[str(tmp_path / f"D{h:g}") for h in HOLES], "--out", str(out), "--quiet",
                   "--block-steps", "400", "--steady", "none", "--no-maps", "--bootstrap", "20",
                   "--min-ratio", "3", "--no-run-figures"])
    assert rc == 0, capsys.readouterr().err
    res = json.loads((out / "beverloo.json").read_text())
    runs = np.genfromtxt(out / "beverloo_runs.csv", delimiter=",", names=True)
    # each run's flux: counting a deterministic stream over 10 blocks of 0.4 time units; one grain per
    # block is the discreteness
    np.testing.assert_allclose(runs["flux"], fluxes, atol=1.0 / 0.4)
    p, e = res["flux_fit"]["params"], res["flux_fit"]["errors"]
    assert abs(p["k"] - K_TRUE) < max(3 * e["k"], 0.05)
    assert abs(p["C"] - C_TRUE) < max(3 * e["C"], 0.02)
    np.testing.assert_allclose(runs["vy"], -V, rtol=1e-5)
    assert res["vy_fit"]["params"]["k"] == p["k"]
    for f in ("beverloo_flux.png", "beverloo_exit_vy.png", "beverloo_exit_vx.png"):
        assert (out / f).is_file()
    # wall time from summary.json: 12 s for 6000 steps
    a = json.loads((out / "D10" / "analysis.json").read_text())
    assert a["wall_time_per_step"] == pytest.approx(12.0 / 6000)
    # the printed fit lines are beverloo.json's fit (headline errors with their method, chi2/dof, p)
    from silo_lmp.analysis.lines import fit_lines

    printed = capsys.readouterr().out
    for line in fit_lines("Beverloo (D/d >= 3)", res["flux_fit"], ("C", "k")):
        assert line in printed, (line, printed)


def test_single_pass_curves(tmp_path):
    for h in HOLES[:3]:
        stream_run(tmp_path / f"D{h:g}", h)
    out = tmp_path / "out"
    rc = cli_main(["analyze", *[str(tmp_path / f"D{h:g}") for h in HOLES[:3]], "--out", str(out), "--quiet",
                   "--block-steps", "400", "--no-maps", "--no-beverloo", "--single-pass", "0.5", "--pdf",
                   "--no-run-figures"])
    assert rc == 0
    c = np.genfromtxt(out / "single_pass_D6.csv", delimiter=",", names=True)  # named after the run folder
    # scaling keeps the area: sum(scaled_flux * d(scaled_time)) = sum(flux * dt)
    dts, dt = np.diff(c["scaled_time"])[0], np.diff(c["time"])[0]
    assert np.sum(c["scaled_flux"]) * dts == pytest.approx(np.sum(c["flux"]) * dt, rel=1e-12)
    assert (out / "single_pass_scaled_flux.png").is_file() and (out / "single_pass_scaled_flux.pdf").is_file()


def test_runinfo_reads_the_runner_summary(tmp_path):
    """The typed summary as written by silo-lmp run: wall_time_s over steps.final; else log.lammps."""
    from silo_lmp.analysis.runinfo import rest_window, wall_time_per_step

    geo = RunGeometry("disk", 1.0, 0.0, -1.0, 1.0)
    run = write_fake_run(tmp_path / "a", fake_summary(geo, settle=800, hole_opened=1000, final=6000,
                                                      wall_time_s=30.0))
    assert wall_time_per_step(run) == pytest.approx(30.0 / 6000)
    assert run.summary.steps.hole_opened == 1000
    assert rest_window(run) is None   # the fake scene dumps no settle phase
    # no summary: the Loop time lines of log.lammps
    d = tmp_path / "b"
    d.mkdir()
    (d / "log.lammps").write_text("Loop time of 2.5 on 1 procs for 1000 steps with 10 atoms\n"
                                  "Loop time of 7.5 on 1 procs for 3000 steps with 10 atoms\n")
    assert wall_time_per_step(RunFolder(d)) == pytest.approx(10.0 / 4000)


def test_profiles_averaged_over_runs():
    from silo_lmp.reports.set_report import average_profiles

    h = np.linspace(0, 10, 11)
    runs = [{"depth": h + s, "p_total": 2.0 * (h + s), "p_wall": 1.0 * (h + s)} for s in (0.0, 0.3, -0.2)]
    a = average_profiles(runs, 1.0)
    # every run is p = 2 h (virial) and h (wall): the average is too, with no spread
    np.testing.assert_allclose(a["p_virial"], 2.0 * a["depth"], rtol=1e-12)
    np.testing.assert_allclose(a["p_wall"], a["depth"], rtol=1e-12)
    np.testing.assert_allclose(a["p_virial_std"], 0.0, atol=1e-12)
    assert a["depth"].max() <= 9.8 + 1e-12


def test_foreign_dump_with_other_column_names_and_types(tmp_path, capsys):
    """A dump from elsewhere: spin in c_spin, an extra stream of type-2 atoms that are not grains."""
    run = tmp_path / "src"
    flux = stream_run(run, 8.0)
    from silo_lmp.analysis import scan_dump

    text = (run / "dump.lammpstrj").read_text().replace(" omegaz", " c_spin")
    (tmp_path / "foreign.lammpstrj").write_text(text)
    base = ["analyze", str(tmp_path / "foreign.lammpstrj"), "--quiet", "--base-y", "0", "--hole", "21", "29",
            "--walls", "0", "50", "--grain-diameter", "1", "--dt", str(DT), "--block-steps", "400",
            "--steady", "none", "--no-run-figures", "--inertia", "0.125"]
    rc = cli_main(base + ["--out", str(tmp_path / "o1"), "--column", "omegaz=c_spin"])
    assert rc == 0, capsys.readouterr().err
    s = json.loads((tmp_path / "o1" / "foreign" / "analysis.json").read_text())
    assert s["flux_dump"]["flux"]["mean"] == pytest.approx(flux, abs=1 / 0.4)
    assert "ke_rot" in s["maps"]["fields"]  # the renamed spin column was found
    # without the mapping the spin is missing: no rotational map, but no silent zero either
    rc = cli_main(base + ["--out", str(tmp_path / "o2")])
    assert rc == 0
    s2 = json.loads((tmp_path / "o2" / "foreign" / "analysis.json").read_text())
    assert "ke_rot" not in s2["maps"]["fields"]
    # grain types: mark every second column's atoms as type 2 and keep only type 1
    idx = scan_dump(tmp_path / "foreign.lammpstrj")
    n = idx.n_atoms
    lines = text.splitlines(keepends=True)
    out = []
    k = 0
    for ln in lines:
        parts = ln.split()
        if len(parts) == len(idx.columns) and parts[0].isdigit() and not ln.startswith("ITEM"):
            i = int(parts[0])
            if (i - 1) // (n // N_COLS) % 2 == 1:
                parts[1] = "2"
            ln = " ".join(parts) + "\n"
        out.append(ln)
        k += 1
    (tmp_path / "typed.lammpstrj").write_text("".join(out))
    rc = cli_main([*base[:2], str(tmp_path / "typed.lammpstrj"), *base[3:], "--out", str(tmp_path / "o3"),
                   "--grain-types", "1"])
    assert rc == 0
    s3 = json.loads((tmp_path / "o3" / "typed" / "analysis.json").read_text())
    assert s3["flux_dump"]["flux"]["mean"] == pytest.approx(flux / 2, abs=1 / 0.4)


def test_run_folder_with_exit_log_only(tmp_path, capsys):
    """A run folder with an exit log but no dump (e.g. the default scene without a dump) gets the
    flux statistics from the log: a uniform stream of known flux, one exit every 1/FLUX time units."""
    flux, t_open, t_end = 40.0, 2.0, 12.0
    folder = tmp_path / "logonly"
    folder.mkdir()
    times = np.arange(t_open + 0.5 / flux, t_end, 1.0 / flux)
    steps = np.round(times / DT).astype(int)
    lines = ["# silo-lmp exit log v1", "# columns: step id x vx vy"]
    lines += [f"{s} {k % 50 + 1} 25.0 0.3 -4.0" for k, s in enumerate(steps)]
    (folder / "exits.log").write_text("\n".join(lines) + "\n")
    geo = RunGeometry(grain_model="disk", grain_diameter=D_GRAIN, base_y=0.0, hole_lo=20.0, hole_hi=30.0,
                      x_lo=0.0, x_hi=50.0, gravity=10.0, dt=DT, disk_diameter=1.0, moment_of_inertia=0.125)
    write_fake_run(folder, fake_summary(geo, settle=int(t_open / DT), hole_opened=int(t_open / DT),
                                        final=int(t_end / DT), wall_time_s=6.0), extra_files=["exits.log"])
    out = tmp_path / "out"
    rc = cli_main(["analyze", str(folder), "--out", str(out), "--quiet", "--block-steps", "1000",
                   "--steady", "none"])
    assert rc == 0, capsys.readouterr().err
    res = json.loads((out / "logonly" / "analysis.json").read_text())
    assert res["flux_source"] == "log" and res["dump"] is None
    fl = res["flux_log"]
    # 10 blocks of 1 time unit inside [t_open, t_end]: exactly FLUX exits in each block
    assert fl["flux"]["n_blocks"] == 10
    np.testing.assert_allclose(fl["flux"]["mean"], flux, atol=1.0)
    np.testing.assert_allclose(fl["mean_vy"], -4.0)
    np.testing.assert_allclose(fl["mean_abs_vx"], 0.3)
    assert (out / "logonly" / "flux.png").is_file()


def test_run_folder_without_dump_or_log_is_a_clear_error(tmp_path, capsys):
    folder = tmp_path / "empty"
    write_fake_run(folder, fake_summary(RunGeometry("disk", 1.0, 0.0, -1.0, 1.0), final=1000))
    rc = cli_main(["analyze", str(folder), "--out", str(tmp_path / "out"), "--quiet"])
    assert rc == 2
    assert "neither dump.lammpstrj nor exits.log" in capsys.readouterr().err
