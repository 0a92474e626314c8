"""Shared plumbing of the field and single-pass reproduction scripts (Figs. 3, 9-17).

Runs come from committed scene / campaign files through the package (``silo_lmp.runner.run_scene``,
``silo_lmp.campaign``); a finished run folder is reused, so rerunning a script only redoes the
analysis. Figures and small data go to docs/reproduction/. Wall times are those of this machine.
"""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
OUT = REPO / "docs" / "reproduction"
#: run folders (not committed: runs/ is git-ignored); SILO_REPRO_RUNS moves them elsewhere
DEFAULT_RUNS = Path(os.environ.get("SILO_REPRO_RUNS", REPO / "runs" / "repro-fields"))


def run_scene_once(scene_file: str, folder: Path) -> dict:
    """Run ``scenes/<scene_file>`` into ``folder`` unless a finished run is there; return its summary."""
    from silo_lmp.runner import run_scene
    from silo_lmp.scene import load_scene

    summary = folder / "summary.json"
    if not summary.is_file():
        run_scene(load_scene(REPO / "scenes" / scene_file), folder, progress="plain")
    return json.loads(summary.read_text())


def open_flow_run(scene_file: str, folder: Path, skip: float):
    """Run ``scenes/<scene_file>`` into ``folder`` once, open its dump; returns (summary, RunFolder,
    geometry, trajectory, first frame index ``skip`` time units after the hole opened)."""
    import numpy as np

    from silo_lmp.analysis import open_trajectory
    from silo_lmp.run_folder import RunFolder

    summ = run_scene_once(scene_file, folder)
    run = RunFolder(folder)
    g = run.geometry
    traj = open_trajectory(run.dump_file, g)
    t_open = summ["steps"]["hole_opened"] * g.dt
    return summ, run, g, traj, int(np.searchsorted(traj.times, t_open + skip))


def campaign_done(folder: Path) -> bool:
    """Every run of the campaign in ``folder`` finished (its index says so)."""
    idx = folder / "index.json"
    if not idx.is_file():
        return False
    runs = json.loads(idx.read_text())["runs"]
    return bool(runs) and all(r["status"] == "done" for r in runs)


def run_campaign_once(campaign_file: str, folder: Path) -> dict:
    """Run ``campaigns/<campaign_file>`` into ``folder`` on one worker unless every run is done (a single
    pass that stopped by itself would be rerun by a resume: it is shorter than its step budget);
    return the index."""
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    if not campaign_done(folder):
        run_campaign(load_campaign(REPO / "campaigns" / campaign_file), folder, workers=1)
    return json.loads((folder / "index.json").read_text())


def campaign_wall_time(index: dict) -> float:
    """Seconds of one core spent by the campaign's runs and piles (their summaries' wall_time_s)."""
    total = 0.0
    for e in list(index["runs"]) + list(index.get("piles", [])):
        s = Path(e["folder"]) / "summary.json"
        if s.is_file():
            total += json.loads(s.read_text()).get("wall_time_s") or 0.0
    return total


class Timer:
    """Wall time of the analysis step (seconds)."""

    def __enter__(self):
        self.t0 = time.perf_counter()
        return self

    def __exit__(self, *exc):
        self.seconds = time.perf_counter() - self.t0


def write_json(name: str, data: dict) -> Path:
    from silo_lmp.analysis.outputs import write_json as _write

    OUT.mkdir(parents=True, exist_ok=True)
    p = OUT / name
    _write(p, data)
    return p


def write_csv(name: str, cols: dict) -> Path:
    from silo_lmp.analysis.outputs import write_csv as _write

    OUT.mkdir(parents=True, exist_ok=True)
    p = OUT / name
    _write(p, cols)
    return p


def save(fig, name: str) -> Path:
    OUT.mkdir(parents=True, exist_ok=True)
    p = OUT / name
    fig.savefig(p, dpi=110, bbox_inches="tight")
    return p


def figure(ncols: int = 1, width: float = 5.0, height: float = 4.0):
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * ncols, height))
    axes = fig.subplots(1, ncols)
    return fig, axes
