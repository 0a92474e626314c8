"""The one helper module of the reproduction scripts (Figs. 2-17), on the package's typed readers.

Runs come from committed scene / campaign files through the package (``silo_lmp.runner.run_scene``,
``silo_lmp.campaign``); a finished run folder is reused, so rerunning a script only redoes the
analysis. Run folders go where --runs says (outside the repository); figures and small data go to
docs/reproduction/. Campaign folders and run folders are read through ``silo_lmp.run_folder``
(``CampaignFolder``/``CampaignIndex``, ``RunFolder``/``RunSummary``). Wall times are those of this machine.
"""

from __future__ import annotations

import argparse
import csv
import os
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
ROOT = REPO
OUT = REPO / "docs" / "reproduction"
DOCS = OUT
#: run folders (not committed: runs/ is git-ignored); SILO_REPRO_RUNS moves them elsewhere
DEFAULT_RUNS = Path(os.environ.get("SILO_REPRO_RUNS", REPO / "runs" / "repro-fields"))


def read_index(folder):
    """The typed index (``CampaignIndex``) of the campaign in ``folder``."""
    from silo_lmp.run_folder.campaign import CampaignFolder

    return CampaignFolder(folder).read_index()


def summary_of(folder):
    """The typed summary (``RunSummary``) of the run in ``folder``."""
    from silo_lmp.run_folder import RunFolder

    return RunFolder(folder).summary


def not_done(folder) -> list[str]:
    """Names of the campaign's runs that did not finish."""
    return [r.name for r in read_index(folder).runs if r.status != "done"]


def parse_args(doc: str, campaign: str, default_runs: str, extra=None, argv=None,
               from_table: bool = False) -> argparse.Namespace:
    """The scripts' common options; ``extra(parser)`` adds a script's own; ``from_table``: the script can
    re-fit from its committed table (option --from-table); argv: None = sys.argv."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    if extra is not None:
        extra(ap)
    ap.add_argument("--runs", default=default_runs, help=f"campaign folder (default {default_runs})")
    ap.add_argument("--workers", type=int, default=1, help="runs at a time (default 1)")
    ap.add_argument("--no-run", action="store_true", help="only draw from the finished runs in --runs")
    ap.add_argument("--out", default=str(DOCS), help="where the figure and its data go (default docs/reproduction)")
    if from_table:
        ap.add_argument("--from-table", action="store_true",
                        help="no runs: re-fit and redraw from the committed per-run table in docs/reproduction/ "
                             "(the run folders are not committed); implies --no-run")
    a = ap.parse_args(argv)
    a.from_table = bool(getattr(a, "from_table", False))
    a.no_run = a.no_run or a.from_table
    a.campaign = ROOT / "campaigns" / campaign
    return a


def run(args, spec=None) -> float | None:
    """Run (or resume) the campaign into args.runs (``spec``: a ``CampaignSpec`` to run instead of the file
    args.campaign); returns the driver's wall time in seconds (None with --no-run: a redraw measures nothing)."""
    if args.no_run:
        return None
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    t0 = time.time()
    res = run_campaign(spec if spec is not None else load_campaign(args.campaign), args.runs, workers=args.workers)
    failed = [r.name for r in res.index.runs if r.status != "done"]
    if failed:
        print(f"not finished: {', '.join(failed)} (see {args.runs}/index.json)")
    return time.time() - t0


def runs_table(runs) -> list[dict]:
    """Rows of DIR/analysis/runs.csv (numbers as floats where they parse), plus each run's status."""
    from silo_lmp.run_folder.campaign import CampaignFolder

    return table_rows(CampaignFolder(runs).runs_table)


def table_rows(path) -> list[dict]:
    """Rows of a CSV table (numbers as floats where they parse): a campaign's runs.csv or a committed
    per-run table of docs/reproduction/ (``--from-table``)."""
    rows = []
    with open(path, newline="") as f:
        for r in csv.DictReader(f):
            out = {}
            for k, v in r.items():
                try:
                    out[k] = float(v)
                except (TypeError, ValueError):
                    out[k] = v
            rows.append(out)
    return rows


def campaign_wall(runs) -> dict:
    """Wall time of the runs and piles in the index (seconds of one core each, as they ran here)."""
    idx = read_index(runs)
    w = sum((r.wall_time_s or 0.0) for r in idx.runs)
    p = sum((q.wall_time_s or 0.0) for q in idx.piles or ())
    return {"runs_s": w, "piles_s": p, "total_s": w + p, "n_runs": len(idx.runs),
            "done": sum(r.status == "done" for r in idx.runs)}


def run_scene_once(scene_file: str, folder: Path):
    """Run ``scenes/<scene_file>`` into ``folder`` unless a finished run is there; return its ``RunSummary``."""
    from silo_lmp.run_folder import RunFolder
    from silo_lmp.runner import run_scene
    from silo_lmp.scene import load_scene

    if not RunFolder(folder).has_summary:
        run_scene(load_scene(REPO / "scenes" / scene_file), folder, progress="plain")
    return summary_of(folder)


def open_flow_run(scene_file: str, folder: Path, skip: float):
    """Run ``scenes/<scene_file>`` into ``folder`` once, open its dump; returns (RunSummary, RunFolder,
    geometry, trajectory, first frame index ``skip`` time units after the hole opened)."""
    import numpy as np

    from silo_lmp.analysis import open_trajectory
    from silo_lmp.run_folder import RunFolder

    summ = run_scene_once(scene_file, folder)
    run = RunFolder(folder)
    g = run.geometry
    traj = open_trajectory(run.dump_file, g)
    t_open = summ.steps.hole_opened * g.dt
    return summ, run, g, traj, int(np.searchsorted(traj.times, t_open + skip))


def campaign_done(folder: Path) -> bool:
    """Every run of the campaign in ``folder`` finished (its index says so)."""
    from silo_lmp.run_folder.campaign import CampaignFolder

    if not CampaignFolder(folder).has_index:
        return False
    runs = read_index(folder).runs
    return bool(runs) and all(r.status == "done" for r in runs)


def run_campaign_once(campaign_file: str, folder: Path):
    """Run ``campaigns/<campaign_file>`` into ``folder`` on one worker unless every run is done (a single
    pass that stopped by itself would be rerun by a resume: it is shorter than its step budget);
    return the typed index."""
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    if not campaign_done(folder):
        run_campaign(load_campaign(REPO / "campaigns" / campaign_file), folder, workers=1)
    return read_index(folder)


def campaign_wall_time(index) -> float:
    """Seconds of one core spent by the campaign's runs and piles (their summaries' wall_time_s)."""
    from silo_lmp.run_folder import RunFolder

    total = 0.0
    for e in list(index.runs) + list(index.piles or ()):
        rf = RunFolder(e.folder)
        if rf.has_summary:
            total += rf.summary.wall_time_s or 0.0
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
