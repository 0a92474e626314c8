"""Figs. 16-17: single pass, flux x D^(-3/2) against scaled time (area kept) and exit v_y against time.

    python reproduction/fig16_single_pass.py [--runs DIR] [--scaled-bin 15.8]

Campaign campaigns/fig16_single_pass.yaml (disks, N = 2500, W = 50, D = 6..28, one pile settled once)
on one worker into DIR/fig16 (reused when every run is done); curves from each run's exit log with
silo_lmp.analysis.single_pass_curve, in bins of the same scaled width (--scaled-bin time x D^(3/2),
i.e. bin = scaled-bin / D^(3/2) time units). Writes docs/reproduction/fig16_single_pass_scaled_flux.png,
fig17_single_pass_vy.png (v_y in bins of 1 time unit), fig16_single_pass.csv and fig16_single_pass.json.
Each run ends when no grain has left for the campaign's jam window (protocol.flow.jam_time): the json
gives per hole the grains left inside, when the last one left, and from the run's dump (every 10 time
units) whether the heaps left behind are at rest (count inside unchanged over the last frames, largest
displacement between the last two, kinetic energy per grain).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from common import (DEFAULT_RUNS, Timer, campaign_wall_time, figure, run_campaign_once, save, summary_of, write_csv,
                    write_json)

CAMPAIGN = "fig16_single_pass.yaml"
#: the early regime (the central wedge flowing out directly) ends when this fraction of the grains
#: that will leave have left; the collapse of the scaled curves is measured before it
EARLY_FRACTION = 0.7
#: bin of the exit v_y against time (Fig. 17), time units
VY_BIN = 1.0
#: Figs. 16-17 show times up to this multiple of the latest end of the early regime
SHOW_EARLY_TIMES = 3.0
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
        for e in index.runs:
            s = summary_of(e.folder)
            g, st = s.geometry, s.steps
            dt, D = g.dt, g.hole
            ev = read_exit_log(Path(e.folder) / "exits.log", dt)
            c = single_pass_curve(ev, D, st.hole_opened * dt, st.final * dt, a.scaled_bin / D**1.5)
            curves.append(c)
            by_hole[D] = ev
            t_span[D] = (st.final - st.hole_opened) * dt
            n_out = int(c.series.counts.sum())
            cum = np.cumsum(c.series.counts)
            t_early = float(c.series.edges[1:][np.searchsorted(cum, EARLY_FRACTION * n_out)] - c.series.edges[0])
            early = c.time < t_early
            rows.append({"run": e.name, "D": D, "n_out": n_out, "n_grains": s.n_grains,
                         **remaining(Path(e.folder), s), **left_over_time(ev, st.hole_opened * dt,
                                                                          t_span[D], s.n_grains),
                         "flow_state": s.flow.state, "t_end": (st.final - st.hole_opened) * dt,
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
        # the runs go on until the heaps stop (hundreds of time units of a sparse trickle, shown in
        # fig16_single_pass_remaining.png): the panels show the discharge itself
        t_show = SHOW_EARLY_TIMES * max(r["scaled_t_early"] for r in rows)
        ax.set_xlim(0, t_show)
        ax2.set_xlim(0, t_show)
        save(fig, "fig16_single_pass_scaled_flux.png")
        fig, ax = figure(1, 5.5, 4.0)
        # v_y in bins of the same plain time (VY_BIN) for every hole: the paper's Fig. 17 axis is plain time
        for c, ev in zip(curves, events):
            cv = single_pass_curve(ev, c.hole, c.series.edges[0], c.series.edges[0] + t_span[c.hole], VY_BIN)
            ax.plot(cv.time, cv.vy, "-", lw=1, label=f"D = {c.hole:g}")
        ax.set_xlabel("time since opening")
        ax.set_ylabel("mean exit $v_y$")
        ax.set_title("Fig. 17: single pass, exit vertical velocity", fontsize="small")
        ax.set_xlim(0, SHOW_EARLY_TIMES * max(r["t_early"] for r in rows))
        ax.legend(fontsize="small")
        save(ax.figure, "fig17_single_pass_vy.png")
        # how the discharge ends: the fraction still inside against time, every hole
        fig, ax = figure(1, 5.5, 4.0)
        for c, ev in zip(curves, events):
            n = rows[[r["D"] for r in rows].index(c.hole)]["n_grains"]
            t = np.sort(np.asarray(ev.time) - c.series.edges[0])
            ax.step(np.r_[t, t_span[c.hole]], 1.0 - np.r_[np.arange(1, t.size + 1), t.size] / n, where="post",
                    lw=1, label=f"D = {c.hole:g}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("time since opening")
        ax.set_ylabel("fraction of the grains still inside")
        ax.set_title("single pass: the end of the discharge", fontsize="small")
        ax.legend(fontsize="small")
        save(ax.figure, "fig16_single_pass_remaining.png")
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


#: times since the opening (time units) at which the grains still inside are counted
LEFT_TIMES = (25, 50, 100, 200, 300, 400, 500, 600)
#: the exit rate at the end of a run is measured over its last this many time units
LATE_WINDOW = 100.0


def left_over_time(ev, t_open: float, t_end: float, n: int) -> dict:
    """Grains still inside at LEFT_TIMES (those before the run's end) and the exit rate over the run's
    last LATE_WINDOW time units (grains per time unit): does the remaining fraction still change?"""
    t = np.asarray(ev.time) - t_open
    left = {f"{tt:g}": int(n - np.sum(t <= tt)) for tt in LEFT_TIMES if tt <= t_end + 1e-9}
    late = float(np.sum(t > t_end - LATE_WINDOW) / LATE_WINDOW) if t_end > LATE_WINDOW else None
    return {"n_left_at_time": left, "exit_rate_last_100": late}


#: frames at the end of a run over which the number of grains inside must not change
REST_FRAMES = 3


def remaining(folder: Path, s) -> dict:
    """The end of one single pass: how it stopped, the grains left in the silo and whether they are at rest,
    from its summary (``RunSummary``) and dump (grains inside = centre above the base's drop line and between the walls;
    lengths in d, energies in m g d per grain)."""
    from silo_lmp.analysis import open_trajectory
    from silo_lmp.run_folder import RunFolder

    run = RunFolder(folder)
    g = run.geometry
    d = g.grain_diameter
    fl, st = s.flow, s.steps
    n = s.n_grains
    out = {"stopped": fl.state, "last_exit_time": (fl.last_exit_step - st.hole_opened) * g.dt
           if fl.last_exit_step is not None else None, "n_left": n - int(s.exits),
           "fraction_left": (n - int(s.exits)) / n}
    with open_trajectory(run.dump_file, g) as traj:
        frames = [traj.frame(k) for k in range(max(0, traj.n_frames - REST_FRAMES), traj.n_frames)]
        inside = [(f.y > g.base_y - 2 * d) & (f.x > g.x_lo) & (f.x < g.x_hi) for f in frames]
        a, b = frames[-2], frames[-1]
        both = inside[-2] & inside[-1]
        disp = np.hypot(b.x[both] - a.x[both], b.y[both] - a.y[both]) / d
        ke = 0.5 * b.mass[inside[-1]] * (b.vx[inside[-1]] ** 2 + b.vy[inside[-1]] ** 2)
        out.update({
            "rest_frames_times": [float(f.time - st["hole_opened"] * g.dt) for f in frames],
            "n_inside_last_frames": [int(m.sum()) for m in inside],
            "max_displacement_last_two_frames_d": float(np.max(disp)) if disp.size else 0.0,
            "median_displacement_last_two_frames_d": float(np.median(disp)) if disp.size else 0.0,
            "moved_over_0.1d_last_two_frames": int(np.sum(disp > 0.1)),
            "ke_per_grain_last_frame_mgd": float(np.mean(ke) / (g.gravity * d)) if ke.size else 0.0})
    return out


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
