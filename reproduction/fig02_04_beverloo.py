"""Figs. 2-4 of the paper: flux, exit v_y and exit |v_x| against hole size, circular grains.

    python reproduction/fig02_04_beverloo.py [--runs DIR] [--workers N]

Runs (or resumes) the campaign ``campaigns/fig2_beverloo.yaml`` (N = 3000 disks, W = 50 d, D/d =
2..18, settle once, transient 2e4 steps + ten blocks of 1e4 steps) with ``silo_lmp.campaign``; its
set analysis fits the 3/2 law over D/d >= 6 (Fig. 2), the exit v_y with the same k (Fig. 3) and a
line for |v_x| (Fig. 4). This script only copies the campaign's figures and tables into
docs/reproduction/ (fig02_flux.png, fig03_exit_vy.png, fig04_exit_vx.png, fig02_04_runs.csv,
fig02_04_fits.json) and prints the fitted numbers. Units: lengths in d = r_c, flux in grains per
time unit r_c sqrt(m/epsilon), velocities in r_c per time unit.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
CAMPAIGN = REPO / "campaigns" / "fig2_beverloo.yaml"
OUT = REPO / "docs" / "reproduction"
#: campaign analysis file -> report file
COPIES = {"beverloo_flux.png": "fig02_flux.png", "beverloo_exit_vy.png": "fig03_exit_vy.png",
          "beverloo_exit_vx.png": "fig04_exit_vx.png", "beverloo_runs.csv": "fig02_04_runs.csv",
          "beverloo.json": "fig02_04_fits.json"}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=REPO / "runs" / "fig2_beverloo", help="campaign folder (not committed)")
    ap.add_argument("--workers", type=int, default=None, help="local Dask workers (default: every core)")
    a = ap.parse_args(argv)
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    res = run_campaign(load_campaign(CAMPAIGN), a.runs, workers=a.workers)
    if not res.ok:
        print("fig02_04: some runs failed; see", a.runs / "index.json", file=sys.stderr)
        return 1
    src = a.runs / "analysis" / "beverloo"
    OUT.mkdir(parents=True, exist_ok=True)
    for name, target in COPIES.items():
        shutil.copyfile(src / name, OUT / target)
    fits = json.loads((src / "beverloo.json").read_text())
    f = fits["flux_fit"]
    print(f"Fig. 2: k = {f['params']['k']:.3f} +- {f['errors']['k']:.3f}, C = {f['params']['C']:.3f} +- "
          f"{f['errors']['C']:.3f}, chi2/dof = {f['chi2'] / f['dof']:.2f}; files in {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
