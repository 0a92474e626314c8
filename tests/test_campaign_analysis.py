"""The campaign's set analysis on finished run folders (no Dask): flux against width and head, single pass."""

import csv
import math

import numpy as np
import pytest

from silo_lmp.analysis import read_exit_log
from silo_lmp.campaign.driver import analyze_campaign
from silo_lmp.campaign.plan import build_plan
from silo_lmp.campaign.spec import campaign_from_dict
from silo_lmp.reports.run_measure import measure_run
from silo_lmp.run_folder import RunFolder
from silo_lmp.run_folder.campaign import CampaignIndex
from silo_lmp.runner import run_scene

BASE = {"name": "a", "grains": {"n": 150}, "container": {"width": 12, "hole": 4}, "protocol": {"flow": {"steps": 5000}}}


def _run_all(spec, folder):
    plan = build_plan(spec)
    runs = []
    for r in plan.runs:
        run_scene(r.scene, folder / "runs" / r.name, echo=False)
        runs.append({"name": r.name, "folder": str(folder / "runs" / r.name), "status": "done", "values": r.values})
    return CampaignIndex.from_dict({"campaign": spec.name, "runs": runs, "piles": []})


def analyze_set(spec, folder, index):
    return analyze_campaign(spec, folder, index)


def test_flux_against_width_and_head_at_constant_head(tmp_path):
    spec = campaign_from_dict({
        "scene": BASE, "sweep": {"grid": {"container.width": [12, 16]}, "derived": {"grains.n": "round(12.5 * container.width)"}},
        "measure": {"block_steps": 1000, "n_blocks": 4, "transient_steps": 1000},
        "analysis": {"flux_vs_width": True, "flux_vs_head": True, "error_budget": False, "figures": True}}, source="w.yaml")
    index = _run_all(spec, tmp_path)
    res = analyze_set(spec, tmp_path, index)
    w = np.array(res["flux_vs_width"]["rows"])
    assert sorted(w[:, 0]) == [12.0, 16.0]  # W / d
    h = np.array(res["flux_vs_head"]["rows"])
    # no flow dump: every head is the settled-height estimate of the run's own scene, N disk areas
    # (pi d^2 / 4, d = r_c = 1) at packing 0.8 over W, computed here by hand from each run's summary;
    # N proportional to W keeps it constant (the paper's Fig. 7 set-up): 12.5 pi / 4 / 0.8 = 12.27 d
    assert set(res["flux_vs_head"]["head_source"].values()) == {"estimated"}
    by_width = {}
    for r in index.runs:
        s = RunFolder(r.folder).summary
        d = s.geometry.grain_diameter
        by_width[s.geometry.width] = (s.n_grains * math.pi * d * d / 4 / (0.8 * s.geometry.width) / d, s)
        assert by_width[s.geometry.width][0] == pytest.approx(12.5 * math.pi / 4 / 0.8, rel=1e-12)
    for row in res["flux_vs_head"]["rows"]:
        width = next(x[0] for x in w if x[2] == row[2])      # the same run's row in flux_vs_width (d = 1)
        est, s = by_width[width]
        assert row[0] == pytest.approx(est, rel=1e-12)
        assert row[1] == pytest.approx(s.geometry.hole / s.geometry.grain_diameter)
    assert h[0, 0] == pytest.approx(h[1, 0], rel=1e-12)
    # the flux drawn is each run's measured flux and its error (series_error's flux_err, not the paper's
    # block SEM: issue 20), the same numbers as the index's results
    flux = {}
    for r in index.runs:
        m = measure_run(r.name, r.folder, spec.measure)
        flux[m.geometry.width] = (m.key.flux, m.key.flux_err)
    for row in res["flux_vs_head"]["rows"] + res["flux_vs_width"]["rows"]:
        assert (row[2], row[3]) in flux.values() and row[2] > 0 and row[3] > 0
    assert sorted(r[2] for r in res["flux_vs_width"]["rows"]) == sorted(f for f, _ in flux.values())
    for f in ("flux_vs_width.csv", "flux_vs_width.png", "flux_vs_head.csv", "flux_vs_head.png", "runs.csv"):
        assert (tmp_path / "analysis" / f).is_file(), f


def test_single_pass_curves_count_every_grain_that_left(tmp_path):
    spec = campaign_from_dict({
        "scene": {**BASE, "protocol": {"flow": {"mode": "single", "steps": 3000}}},
        "sweep": {"grid": {"container.hole": [3.5, 4.5]}},
        "analysis": {"single_pass": {"bin_time": 0.25}, "error_budget": False, "figures": False}}, source="s.yaml")
    index = _run_all(spec, tmp_path)
    res = analyze_set(spec, tmp_path, index)
    assert res["single_pass"]["runs"] == ["hole3.5", "hole4.5"]
    for r in index.runs:
        with open(tmp_path / "analysis" / "single_pass" / f"single_pass_{r.name}.csv") as f:
            rows = list(csv.DictReader(f))
        # the area under the flux curve is the number of grains that left (bins of 0.25 time units from
        # the opening; the last bin is closed, so an exit at the very last step counts too)
        area = sum(float(x["flux"]) for x in rows) * 0.25
        ev = read_exit_log(f"{r.folder}/exits.log", 1e-3)
        steps = RunFolder(r.folder).summary.steps
        opened, final = steps.hole_opened * 1e-3, steps.final * 1e-3
        assert area == pytest.approx(np.sum((ev.time >= opened - 1e-9) & (ev.time <= final + 1e-9)), abs=1e-9)
        assert area > 0


def test_flux_against_head_uses_the_measured_surface_when_the_flow_is_dumped(tmp_path):
    """With a flow dump the head is the measured surface (analysis.head.run_head), not the settled-height
    estimate (N hull areas at packing 0.8 over W, which is too high for soft disks under g = 10); checked
    on a flat lattice written into one run's dump: R rows of unit spacing from half a diameter above the
    base have their surface R - 1/2 above it in every frame."""
    from silo_lmp.analysis import write_dump
    from silo_lmp.analysis.head import run_head
    from silo_lmp.run_folder import RunFolder
    from silo_lmp.scene import scene_from_dict
    from silo_lmp.scene.geometry import settled_height

    dumped = {**BASE, "outputs": {"dump": {"every": 500, "phases": ["flow"]}}}
    spec = campaign_from_dict({
        "scene": dumped, "sweep": {"grid": {"container.hole": [3.5, 4.5]}},
        "measure": {"block_steps": 1000, "n_blocks": 3, "transient_steps": 1000},
        "analysis": {"flux_vs_head": True, "error_budget": False, "figures": False}}, source="h.yaml")
    index = _run_all(spec, tmp_path)
    res = analyze_set(spec, tmp_path, index)["flux_vs_head"]
    assert set(res["head_source"].values()) == {"measured"}
    estimate = settled_height(scene_from_dict(BASE))
    folders = {r.name: r.folder for r in index.runs}
    for name, row in zip(sorted(folders), sorted(res["rows"], key=lambda r: r[1])):
        h, spread = run_head(folders[name], 1000)
        assert row[0] == pytest.approx(h)            # d = 1
        assert 0 < h < 0.9 * estimate                 # the estimate runs high
    # the analytic case: a flat lattice in place of one run's dump
    rf = RunFolder(folders["hole3.5"])
    g = rf.geometry
    opened = rf.summary.steps.hole_opened
    rows = 7
    xs, ys = np.meshgrid(np.arange(g.x_lo + 0.5, g.x_hi - 0.49, 1.0), g.base_y + 0.5 + np.arange(rows))
    n = xs.size
    atoms = {"id": np.arange(1, n + 1), "type": np.ones(n), "x": xs.ravel(), "y": ys.ravel(), "z": np.zeros(n),
             "vx": np.zeros(n), "vy": np.zeros(n), "vz": np.zeros(n)}
    box = ((g.x_lo - 1, g.x_hi + 1), (g.base_y - 5, g.base_y + 30), (-0.5, 0.5))
    frames = [{"step": opened + 500 * k, "box": box, "atoms": atoms} for k in range(6)]
    write_dump(rf.dump_file, frames)
    h, spread = run_head(rf.path, 1000)           # frames at opened + 1000, 1500, 2000, 2500
    assert (h, spread) == (pytest.approx(rows - 0.5), pytest.approx(0.0, abs=1e-12))
    assert run_head(rf.path, 10 ** 6) is None     # no frame after such a transient
