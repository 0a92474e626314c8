"""Figs. 2-4 of the paper: flux, exit v_y and exit |v_x| against hole size, circular grains.

    python reproduction/fig02_04_beverloo.py [--runs DIR] [--workers N] [--no-run]

Runs (or resumes) the campaign ``campaigns/fig2_beverloo.yaml`` (N = 3000 disks, W = 50 d, D/d =
2..18, settle once, transient 2e4 steps + ten blocks of 1e4 steps) with ``silo_lmp.campaign``; its
set analysis fits the 3/2 law over D/d >= 6 (Fig. 2), the exit v_y with the same k (Fig. 3) and a
line for |v_x| (Fig. 4). This script only copies the campaign's figures and tables into
docs/reproduction/ (fig02_flux.png, fig03_exit_vy.png, fig04_exit_vx.png, fig02_04_runs.csv,
fig02_04_fits.json) and prints the fitted numbers. It also measures every finished run again with
the package's time-series estimator (``reports.run_measure.measure_run``: ``FluxResult.flux_error``,
``vy_error``, ``abs_vx_error``, blocking / autocorrelation, whichever is larger, with the effective
number of samples; docs/statistics.md) and writes them per hole to fig02_04_run_errors.csv, next to
the block standard errors of the campaign's table; ``reproduction/refit_tables.py`` fits with them. Units: lengths in d = r_c, flux in grains per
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
ERRORS_TABLE = "fig02_04_run_errors.csv"
COPIES = {"beverloo_flux.png": "fig02_flux.png", "beverloo_exit_vy.png": "fig03_exit_vy.png",
          "beverloo_exit_vx.png": "fig04_exit_vx.png", "beverloo_runs.csv": "fig02_04_runs.csv",
          "beverloo.json": "fig02_04_fits.json"}


def write_run_errors(runs: Path, measure, path: Path) -> None:
    """Per hole: flux, exit v_y and |v_x| with the block standard error and the package's series error
    (its method, effective samples, reliability flag); holes in the campaign's order."""
    import csv
    import numbers

    from silo_lmp.reports.set_report import measure_done_runs
    from silo_lmp.run_folder.campaign import CampaignFolder

    rows = []
    for m in measure_done_runs(CampaignFolder(runs).read_index(), measure):
        fr = m.flux
        if fr is None:
            continue
        row = {"run": m.name, "hole": m.values.get("container.hole", m.geometry.hole_hi - m.geometry.hole_lo),
               "d": m.geometry.grain_diameter, "flux": fr.flux.mean, "flux_block_sem": fr.flux.sem}
        for q, err, block in (("flux", fr.flux_error, None), ("vy", fr.vy_error, fr.vy.sem),
                              ("abs_vx", fr.abs_vx_error, fr.abs_vx.sem)):
            if q != "flux":
                row[q] = fr.mean_vy if q == "vy" else fr.mean_abs_vx
                row[f"{q}_block_sem"] = block
            row.update({f"{q}_error": err.error, f"{q}_error_method": err.method, f"{q}_n_eff": err.n_eff,
                        f"{q}_reliable": err.reliable})
        rows.append(row)
    with open(path, "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(float(v)) if isinstance(v, numbers.Real) and not isinstance(v, bool) else v)
                        for k, v in r.items()})


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=REPO / "runs" / "fig2_beverloo", help="campaign folder (not committed)")
    ap.add_argument("--workers", type=int, default=None, help="local Dask workers (default: every core)")
    ap.add_argument("--no-run", action="store_true",
                    help="do not run or resume: copy and measure a finished campaign (starts no LAMMPS)")
    a = ap.parse_args(argv)
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    spec = load_campaign(CAMPAIGN)
    if a.no_run:
        from silo_lmp.run_folder.campaign import CampaignFolder

        c = CampaignFolder(a.runs).read_index().counts
        counts = {"pending": c.pending, "queued": c.queued, "running": c.running, "done": c.done, "failed": c.failed}
        if c.done == 0 or c.done != sum(counts.values()):
            print(f"fig02_04: --no-run needs a finished campaign in {a.runs}; its runs: {counts}", file=sys.stderr)
            return 2
    else:
        res = run_campaign(spec, a.runs, workers=a.workers)
        if not res.ok:
            print("fig02_04: some runs failed; see", a.runs / "index.json", file=sys.stderr)
            return 1
    src = a.runs / "analysis" / "beverloo"
    OUT.mkdir(parents=True, exist_ok=True)
    for name, target in COPIES.items():
        shutil.copyfile(src / name, OUT / target)
    write_run_errors(a.runs, spec.measure, OUT / ERRORS_TABLE)
    fits = json.loads((src / "beverloo.json").read_text())
    f = fits["flux_fit"]
    print(f"Fig. 2: k = {f['params']['k']:.3f} +- {f['errors']['k']:.3f}, C = {f['params']['C']:.3f} +- "
          f"{f['errors']['C']:.3f}, chi2/dof = {f['chi2'] / f['dof']:.2f}; files in {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
