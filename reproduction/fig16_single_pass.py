"""Figs. 16-17: single pass, flux x D^(-3/2) against scaled time (area kept) and exit v_y against time.

    python reproduction/fig16_single_pass.py [--runs DIR] [--scaled-bin 15.8]

Campaign campaigns/fig16_single_pass.yaml (disks, N = 2500, W = 50, D = 6..28, one pile settled once)
on one worker into DIR/fig16 (reused when every run is done); curves from each run's exit log with
silo_lmp.analysis.single_pass_curve, in bins of the same scaled width (--scaled-bin time x D^(3/2),
i.e. bin = scaled-bin / D^(3/2) time units). Writes docs/reproduction/fig16_single_pass_scaled_flux.png,
fig17_single_pass_vy.png (v_y in bins of 1 time unit), fig16_single_pass.csv and fig16_single_pass.json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from fields_common import DEFAULT_RUNS, Timer, campaign_wall_time, figure, run_campaign_once, save, write_csv, write_json

CAMPAIGN = "fig16_single_pass.yaml"
#: the early regime (the central wedge flowing out directly) ends when this fraction of the grains
#: that will leave have left; the collapse of the scaled curves is measured before it
EARLY_FRACTION = 0.7
#: bin of the exit v_y against time (Fig. 17), time units
VY_BIN = 1.0
#: k of the paper-protocol 3/2-law fit (docs/validation.md), in d = 1
K_ANNULUS = 2.16


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the campaign (outside the repo)")
    ap.add_argument("--scaled-bin", type=float, default=0.5 * 10**1.5,
                    help="bin width in scaled time t D^(3/2) (default: 0.5 time units at D = 10)")
    a = ap.parse_args(argv)

    from silo_lmp.analysis import read_exit_log, single_pass_curve

    folder = Path(a.runs) / "fig16"
    index = run_campaign_once(CAMPAIGN, folder)
    with Timer() as tm:
        curves, rows, t_span, by_hole = [], [], {}, {}
        for e in index["runs"]:
            s = json.loads((Path(e["folder"]) / "summary.json").read_text())
            g, st = s["geometry"], s["steps"]
            dt, D = g["dt"], g["hole"]
            ev = read_exit_log(Path(e["folder"]) / "exits.log", dt)
            c = single_pass_curve(ev, D, st["hole_opened"] * dt, st["final"] * dt, a.scaled_bin / D**1.5)
            curves.append(c)
            by_hole[D] = ev
            t_span[D] = (st["final"] - st["hole_opened"]) * dt
            n_out = int(c.series.counts.sum())
            cum = np.cumsum(c.series.counts)
            t_early = float(c.series.edges[1:][np.searchsorted(cum, EARLY_FRACTION * n_out)] - c.series.edges[0])
            early = c.time < t_early
            rows.append({"run": e["name"], "D": D, "n_out": n_out, "n_grains": s["scene"]["grains"]["n"],
                         "flow_state": (s.get("flow") or {}).get("state"), "t_end": (st["final"] - st["hole_opened"]) * dt,
                         "t_early": t_early, "scaled_t_early": t_early * D**1.5,
                         "scaled_flux_early_mean": float(np.sum(c.series.counts[early]) / (t_early * D**1.5)),
                         "vy_early_mean": float(np.nanmean(np.where(early, c.vy, np.nan))),
                         "vy_late_mean": float(np.nanmean(np.where(~early, c.vy, np.nan)))})
        curves.sort(key=lambda c: c.hole)
        events = [by_hole[c.hole] for c in curves]
        rows.sort(key=lambda r: r["D"])
        collapse = collapse_measure(curves)
        # the same with the empty annulus kept: D - k d instead of D in both scalings (k of the Fig. 2 fit)
        eff = [single_pass_curve(ev, c.hole - K_ANNULUS, c.series.edges[0], c.series.edges[0] + t_span[c.hole],
                                 a.scaled_bin / (c.hole - K_ANNULUS) ** 1.5) for c, ev in zip(curves, events)]
        collapse_annulus = collapse_measure(eff)
        fig, (ax, ax2) = figure(2, 5.0, 4.0)
        for c, ce in zip(curves, eff):
            ax.plot(c.scaled_time, c.scaled_flux, "-", lw=1, label=f"D = {c.hole:g}")
            ax2.plot(ce.scaled_time, ce.scaled_flux, "-", lw=1, label=f"D = {c.hole:g}")
        ax.set_xlabel(r"scaled time $t\,D^{3/2}$")
        ax.set_ylabel(r"scaled flux $D^{-3/2}\,dN/dt$")
        ax.set_title("Fig. 16: single pass, N = 2500, W = 50 (disks)", fontsize="small")
        ax.legend(fontsize="small")
        ax2.set_xlabel(r"$t\,(D - k d)^{3/2}$")
        ax2.set_ylabel(r"$(D - k d)^{-3/2}\,dN/dt$")
        ax2.set_title(f"the same with the empty annulus, k = {K_ANNULUS}", fontsize="small")
        save(fig, "fig16_single_pass_scaled_flux.png")
        fig, ax = figure(1, 5.5, 4.0)
        # v_y in bins of the same plain time (VY_BIN) for every hole: the paper's Fig. 17 axis is plain time
        for c, ev in zip(curves, events):
            cv = single_pass_curve(ev, c.hole, c.series.edges[0], c.series.edges[0] + t_span[c.hole], VY_BIN)
            ax.plot(cv.time, cv.vy, "-", lw=1, label=f"D = {c.hole:g}")
        ax.set_xlabel("time since opening")
        ax.set_ylabel("mean exit $v_y$")
        ax.set_title("Fig. 17: single pass, exit vertical velocity", fontsize="small")
        ax.legend(fontsize="small")
        save(ax.figure, "fig17_single_pass_vy.png")
        cols = {"D": [], "time": [], "flux": [], "scaled_time": [], "scaled_flux": [], "vy": [], "count": []}
        for c in curves:
            for k, v in (("time", c.time), ("flux", c.flux), ("scaled_time", c.scaled_time),
                         ("scaled_flux", c.scaled_flux), ("vy", c.vy), ("count", c.series.counts)):
                cols[k] += list(np.round(v, 6))
            cols["D"] += [c.hole] * c.time.size
        write_csv("fig16_single_pass.csv", {k: np.array(v) for k, v in cols.items()})
    write_json("fig16_single_pass.json", {"runs": rows, "collapse": collapse, "collapse_with_annulus_k2.16": collapse_annulus,
                                          "scaled_bin": a.scaled_bin,
                                          "wall_time_runs_s": round(campaign_wall_time(index), 1),
                                          "wall_time_analysis_s": round(tm.seconds, 1)})
    for r in rows:
        print(r)
    print(collapse)
    print(collapse_annulus)


def collapse_measure(curves) -> dict:
    """How well the scaled curves overlap: coefficient of variation across holes of the scaled flux on the
    common scaled bins of the early regime (up to the earliest scaled time at which some curve has let out
    EARLY_FRACTION of its grains)."""
    t_stop = min(c.scaled_time[np.searchsorted(np.cumsum(c.series.counts),
                                               EARLY_FRACTION * c.series.counts.sum())] for c in curves)
    n = min(int(np.sum(c.scaled_time <= t_stop)) for c in curves)
    f = np.array([c.scaled_flux[:n] for c in curves])
    cv = np.std(f, axis=0, ddof=1) / np.mean(f, axis=0)
    return {"early_scaled_time": float(t_stop), "bins": n, "cv_median": float(np.median(cv)),
            "cv_by_bin": np.round(cv, 4).tolist(), "holes": [c.hole for c in curves],
            "early_scaled_flux_by_hole": {f"{c.hole:g}": float(np.mean(c.scaled_flux[:n])) for c in curves}}


if __name__ == "__main__":
    main()
