"""Shared by the flux figures' scripts (Figs. 5-8): run a committed campaign (resumable) and read
its results table. Run folders go where --runs says (outside the repository); the figure and its
small data go to docs/reproduction/."""

from __future__ import annotations

import argparse
import csv
import json
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs" / "reproduction"


def parse_args(doc: str, campaign: str, default_runs: str, extra=None) -> argparse.Namespace:
    """The scripts' common options; ``extra(parser)`` adds a script's own."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    if extra is not None:
        extra(ap)
    ap.add_argument("--runs", default=default_runs, help=f"campaign folder (default {default_runs})")
    ap.add_argument("--workers", type=int, default=1, help="runs at a time (default 1)")
    ap.add_argument("--no-run", action="store_true", help="only draw from the finished runs in --runs")
    ap.add_argument("--out", default=str(DOCS), help="where the figure and its data go (default docs/reproduction)")
    a = ap.parse_args()
    a.campaign = ROOT / "campaigns" / campaign
    return a


def run(args) -> float | None:
    """Run (or resume) the campaign into args.runs; returns the driver's wall time in seconds (None with
    --no-run: a redraw measures nothing)."""
    if args.no_run:
        return None
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    t0 = time.time()
    res = run_campaign(load_campaign(args.campaign), args.runs, workers=args.workers)
    failed = [r["name"] for r in res.index["runs"] if r["status"] != "done"]
    if failed:
        print(f"not finished: {', '.join(failed)} (see {args.runs}/index.json)")
    return time.time() - t0


def runs_table(runs) -> list[dict]:
    """Rows of DIR/analysis/runs.csv (numbers as floats where they parse), plus each run's status."""
    rows = []
    with open(Path(runs) / "analysis" / "runs.csv", newline="") as f:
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
    idx = json.loads((Path(runs) / "index.json").read_text())
    w = sum((r.get("wall_time_s") or 0.0) for r in idx["runs"])
    p = sum((q.get("wall_time_s") or 0.0) for q in idx.get("piles", []))
    return {"runs_s": w, "piles_s": p, "total_s": w + p, "n_runs": len(idx["runs"]),
            "done": sum(r["status"] == "done" for r in idx["runs"])}
