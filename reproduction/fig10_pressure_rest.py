"""Figs. 10-11: pressure against depth at rest, virial (v) and side-wall (s) estimates, five runs each.

    python reproduction/fig10_pressure_rest.py [--runs DIR]                # Fig. 10: disks, W = 16, 30, 50
    python reproduction/fig10_pressure_rest.py --triangles [--runs DIR]    # Fig. 11: triangles, W = 16

Campaign campaigns/fig10_pressure_rest_disks.yaml (or fig11_pressure_rest_triangles.yaml) on one worker
into DIR/fig10 (DIR/fig11), reused when every run is done. Per run, the last frame of the settle dump
(the pile at rest) with silo_lmp.analysis.PressureProfile (strips of --dy grain diameters; the wall
disks' half of the grain-wall virials included from walls.lammpstrj) and the force balance
(wall_force_balance); per width the mean and spread over the runs (reports.average_profiles). Writes
docs/reproduction/fig10_pressure_rest.png/.csv/.json (fig11_... with --triangles).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common import DEFAULT_RUNS, Timer, campaign_wall_time, figure, run_campaign_once, save, write_csv, write_json

#: the linear fit of pressure against depth leaves out the top (loose surface layer) and the bottom
#: strips (the base row), in grain diameters
FIT_TOP, FIT_BOTTOM = 3.0, 2.0


def analyze_run(run_dir: Path, dy: float) -> dict:
    from silo_lmp.analysis import PressureProfile, open_trajectory, open_wall_forces, wall_force_balance
    from silo_lmp.run_folder import RunFolder

    run = RunFolder(run_dir)
    g = run.geometry
    s = run.summary
    traj = open_trajectory(run.dump_file, g)
    walls = open_wall_forces(run_dir / "walls.lammpstrj", g)
    pp = PressureProfile(traj, g, dy=dy * g.grain_diameter, walls=walls).run(start=-1)
    t = pp.table()
    fr, wf = traj.frame(-1), walls.frame(-1)
    n_atoms = int(round(float(np.sum(fr.mass)) / g.mass))
    bal = wall_force_balance(wf.atoms, g, n_atoms)
    area_dy = g.width * dy * g.grain_diameter
    integral = float(np.sum(t["sigma_xx"]) * area_dy)
    wall_half = float(-np.sum(wf.atoms["sxx"]))
    return {"width": g.width, "d": g.grain_diameter, "gravity": g.gravity, "n_grains": s.n_grains,
            "n_atoms": n_atoms, "step": int(traj.steps[-1]), "settle_step": s.steps.settle,
            "y_surface": pp.results.y_surface, "wall_virial_included": pp.results.wall_virial_included,
            "profile": {"depth": t["depth"], "p_total": t["p_total"], "p_wall": t["p_wall"]},
            "sigma_xx_integral": integral, "wall_half_xx": wall_half,
            "wall_half_fraction": wall_half / integral if integral else float("nan"),
            "side_fraction": bal["side_fraction"], "load_over_weight": bal["load_over_weight"]}


def slope(depth, p, d, h_max):
    sel = (depth > FIT_TOP * d) & (depth < h_max - FIT_BOTTOM * d) & np.isfinite(p)
    b, a = np.polyfit(depth[sel], p[sel], 1)
    return float(b), float(a), [float(depth[sel].min()), float(depth[sel].max())]


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the campaign (outside the repo)")
    ap.add_argument("--triangles", action="store_true", help="Fig. 11 (triangles, W = 16) instead of Fig. 10")
    ap.add_argument("--dy", type=float, default=None, help="strip height in grain diameters (disks 1, triangles 0.5)")
    a = ap.parse_args(argv)

    from silo_lmp.reports.set_report import average_profiles

    fig_no, campaign = ((11, "fig11_pressure_rest_triangles.yaml") if a.triangles
                        else (10, "fig10_pressure_rest_disks.yaml"))
    dy = a.dy if a.dy is not None else (0.5 if a.triangles else 1.0)
    folder = Path(a.runs) / f"fig{fig_no}"
    index = run_campaign_once(campaign, folder)
    with Timer() as tm:
        per = [analyze_run(Path(e.folder), dy) for e in index.done_runs()]
        by_w: dict = {}
        for r in per:
            by_w.setdefault(r["width"], []).append(r)
        fig, ax = figure(1, 6.0, 4.5)
        cols: dict = {"width": [], "depth": [], "p_virial": [], "p_virial_std": [], "p_wall": [], "p_wall_std": [],
                      "n_runs": []}
        summary = {}
        for i, (w, rs) in enumerate(sorted(by_w.items())):
            d = rs[0]["d"]
            avg = average_profiles([r["profile"] for r in rs], dy * d)
            h = avg["depth"]
            ax.errorbar(h / d, avg["p_virial"], avg["p_virial_std"], fmt="o-", ms=3, lw=0.8, color=f"C{i}",
                        label=f"W = {w:g} (v)")
            ax.errorbar(h / d, avg["p_wall"], avg["p_wall_std"], fmt="s--", ms=3, lw=0.8, mfc="none", color=f"C{i}",
                        label=f"W = {w:g} (s)")
            for k in cols:
                cols[k] += list(np.full(h.size, w) if k == "width" else np.round(np.asarray(avg[k], float), 6))
            h_max = float(h.max())
            # per-run slopes: their spread is the error of the slope
            sv = [slope(np.asarray(r["profile"]["depth"]), np.asarray(r["profile"]["p_total"]), d, h_max)[0] for r in rs]
            sw = [slope(np.asarray(r["profile"]["depth"]), np.asarray(r["profile"]["p_wall"]), d, h_max)[0] for r in rs]
            # linearity: slope of the run-averaged profile over the upper and the lower half of the fit range
            lo_h, hi_h = FIT_TOP * d, h_max - FIT_BOTTOM * d
            mid_h = 0.5 * (lo_h + hi_h)
            halves = {}
            for key in ("p_virial", "p_wall"):
                p = np.asarray(avg[key], float)
                up = (h >= lo_h) & (h <= mid_h) & np.isfinite(p)
                dn = (h >= mid_h) & (h <= hi_h) & np.isfinite(p)
                halves[key] = [float(np.polyfit(h[up], p[up], 1)[0]), float(np.polyfit(h[dn], p[dn], 1)[0])]
            rho_g = float(np.mean([r["n_atoms"] * 1.0 * r["gravity"] / (w * (r["y_surface"])) for r in rs]))
            summary[f"{w:g}"] = {
                "runs": len(rs), "n_grains": rs[0]["n_grains"], "surface_height_over_d": float(np.mean([r["y_surface"] for r in rs]) / d),
                "slope_virial": float(np.mean(sv)), "slope_virial_sd": float(np.std(sv, ddof=1)),
                "slope_wall": float(np.mean(sw)), "slope_wall_sd": float(np.std(sw, ddof=1)),
                "rho_g_mean_column": rho_g,
                "slope_virial_over_rho_g": float(np.mean(sv) / rho_g), "slope_wall_over_rho_g": float(np.mean(sw) / rho_g),
                "slopes_upper_lower_half": halves,
                "mean_wall_over_virial_lower_half": float(np.nanmean(
                    (np.asarray(avg["p_wall"]) / np.asarray(avg["p_virial"]))[(h >= mid_h) & (h <= hi_h)])),
                "side_fraction": float(np.mean([r["side_fraction"] for r in rs])),
                "side_fraction_sd": float(np.std([r["side_fraction"] for r in rs], ddof=1)),
                "wall_half_fraction": float(np.mean([r["wall_half_fraction"] for r in rs])),
                "wall_virial_included": all(r["wall_virial_included"] for r in rs),
                "at_rest_last_frame": all(r["step"] == r["settle_step"] for r in rs),
                "load_over_weight": [round(r["load_over_weight"], 5) for r in rs],
            }
        what = "triangles, W = 16 sigma" if a.triangles else "disks, N = 50 W (same head)"
        ax.set_xlabel("depth h below the upper surface (grain diameters d)")
        ax.set_ylabel("pressure (force / length)")
        ax.set_title(f"Fig. {fig_no}: pressure at rest, {what}; v virial, s side wall; "
                     f"bars: spread of {len(per) // max(1, len(by_w))} runs", fontsize="small")
        ax.legend(fontsize="x-small")
        save(fig, f"fig{fig_no}_pressure_rest.png")
        write_csv(f"fig{fig_no}_pressure_rest.csv", {k: np.asarray(v, float) for k, v in cols.items()})
    write_json(f"fig{fig_no}_pressure_rest.json", {
        "widths": summary, "dy_over_d": dy, "fit_range": {"top_d": FIT_TOP, "bottom_d": FIT_BOTTOM},
        "wall_time_runs_s": round(campaign_wall_time(index), 1), "wall_time_analysis_s": round(tm.seconds, 1)})
    print(json.dumps(summary, indent=1))


if __name__ == "__main__":
    main()
