"""Figs. 9, 14, 15: pressure, translational and rotational kinetic-energy maps of a flowing silo.

    python reproduction/fig09_fields.py [--runs DIR] [--bin 2] [--skip 10]
    python reproduction/fig09_fields.py --triangles      # Figs. 14-15 for the paper's triangles

Scene scenes/fig09_disks_flow_D10_W50_N4000.yaml (disks, W = 50, N = 4000, D = 10, continuous feed),
run with silo_lmp.runner.run_scene into DIR/fig09 (reused when finished); maps with
silo_lmp.analysis.FieldMaps over the frames from --skip time units after the opening (the steady
flow), bins of --bin d. Writes docs/reproduction/fig09_pressure_map.png, fig14_ke_trans_map.png,
fig15_ke_rot_map.png, fig09_fields.csv (the maps) and fig09_fields.json (the numbers quoted in
docs/reproduction.md, with the wall times). The pressure map includes the container disks' half of
every grain-wall pair virial (the run's walls.lammpstrj, scene outputs.wall_forces; FieldMaps(walls=));
the json also gives the map without it, near the walls, to show what that half changes.

--triangles: scene scenes/fig14_triangles_flow_D16_W80_N2000.yaml (the paper's triangles, W = 5 D,
D = 5 d, N = 2000, continuous feed) into DIR/fig14_triangles, the two kinetic-energy maps only
(default bins of 1 d, skip 30 time units): fig14_ke_trans_map_triangles.png,
fig15_ke_rot_map_triangles.png, fig14_15_triangles_fields.csv and fig14_15_triangles.json (the same
numbers as for the disks, with the energies also in m g d).
"""

from __future__ import annotations

import argparse

import numpy as np

from common import DEFAULT_RUNS, Timer, figure, open_flow_run, save, write_csv, write_json

#: bins this close (grain diameters) to a side wall are left out of horizontal averages (the paper:
#: "the behavior very close to the walls is an artifact of the spatial coarse graining")
WALL_MARGIN = 3.0

#: the two set-ups: scene file, run folder, default bin (d) and skip (time units), figure and data names
VARIANTS = {
    "disks": dict(scene="fig09_disks_flow_D10_W50_N4000.yaml", folder="fig09", bin=2.0, skip=10.0,
                  what="disks, W = 50, N = 4000, D = 10 (flowing)",
                  figs=(("pressure", "fig09_pressure_map.png", 9), ("ke_trans", "fig14_ke_trans_map.png", 14),
                        ("ke_rot", "fig15_ke_rot_map.png", 15)),
                  csv="fig09_fields.csv", json="fig09_fields.json"),
    # triangles with g = 1 are slow: the flow settles into its steady state later (Figs. 5-6: 2e4 steps)
    "triangles": dict(scene="fig14_triangles_flow_D16_W80_N2000.yaml", folder="fig14_triangles", bin=1.0,
                      skip=30.0, what="triangles, W = 5 D, N = 2000, D = 5 d (flowing)",
                      figs=(("ke_trans", "fig14_ke_trans_map_triangles.png", 14),
                            ("ke_rot", "fig15_ke_rot_map_triangles.png", 15)),
                      csv="fig14_15_triangles_fields.csv", json="fig14_15_triangles.json"),
}
LABELS = {"pressure": "pressure (force / length)", "ke_trans": "translational KE per grain",
          "ke_rot": "rotational KE per grain"}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the run folders (outside the repo)")
    ap.add_argument("--triangles", action="store_true", help="the triangles' kinetic-energy maps (Figs. 14-15)")
    ap.add_argument("--bin", type=float, default=None, help="bin size of the maps, in grain diameters "
                    "(default 2 for disks, 1 for triangles)")
    ap.add_argument("--skip", type=float, default=None, help="time units after the opening left out (transient; "
                    "default 10 for disks, 30 for triangles)")
    a = ap.parse_args(argv)
    v = VARIANTS["triangles" if a.triangles else "disks"]
    bin_d = v["bin"] if a.bin is None else a.bin
    skip = v["skip"] if a.skip is None else a.skip

    from pathlib import Path

    from silo_lmp.analysis import FieldMaps, Grid, open_wall_forces
    from silo_lmp.analysis.pressure_profile import free_surface_height
    from silo_lmp.plotting import plot_map

    folder = Path(a.runs) / v["folder"]
    with Timer() as tm:
        summ, run, g, traj, start = open_flow_run(v["scene"], folder, skip)
        d = g.grain_diameter
        last = traj.frame(-1)
        inside = (last.x > g.x_lo) & (last.x < g.x_hi)
        y_surf = free_surface_height(last.x[inside], last.y[inside], g.x_lo, g.x_hi, 2.0 * d)
        grid = Grid.regular(g.x_lo, g.x_hi, g.base_y - 2 * bin_d * d, y_surf + bin_d * d, bin_d * d)
        stress = traj.has("sxx")
        walls = open_wall_forces(run.wall_forces_file, g) if stress and run.wall_forces_file.is_file() else None
        maps = FieldMaps(traj, grid, walls=walls).run(start=start)
        res = numbers(maps, g, y_surf)
        if stress:
            res.update(pressure_numbers(maps, g, y_surf))
        if walls is not None:
            res.update(wall_half_effect(maps, FieldMaps(traj, grid).run(start=start), g))
        res.update(frames=[int(traj.steps[start]), int(traj.steps[-1])], n_frames=int(maps.results.n_frames),
                   bin=bin_d * d, y_surface=y_surf, moment_of_inertia=g.moment_of_inertia,
                   exits_in_window=exits_between(run.exit_log, traj.steps[start], traj.steps[-1]))
        empty = maps.number_density == 0
        for field, name, fig_no in v["figs"]:
            fig, ax = figure(1, 6.0, 5.5)
            plot_map(getattr(maps, field), maps.x_centres, maps.y_centres, ax=ax, label=LABELS[field],
                     empty_mask=empty)
            ax.axhline(g.base_y, color="w", lw=0.5)
            ax.plot([g.hole_lo, g.hole_hi], [g.base_y, g.base_y], "r-", lw=2)
            ax.set_title(f"Fig. {fig_no}: {v['what']}", fontsize="small")
            save(fig, name)
        write_csv(v["csv"], {k: np.round(c, 6) for k, c in maps.tables().items()})
    res["wall_time_run_s"] = summ.wall_time_s
    res["wall_time_analysis_s"] = round(tm.seconds, 1)
    write_json(v["json"], res)
    print({k: x for k, x in res.items() if not isinstance(x, (list, dict))})


def exits_between(exit_log, step_lo: int, step_hi: int) -> int:
    """Exits in the exit log between two steps (the maps' window)."""
    from silo_lmp.analysis import read_exit_log

    ev = read_exit_log(exit_log, 1.0)   # dt = 1: times are steps
    t = np.asarray(ev.time)
    return int(np.sum((t > step_lo) & (t <= step_hi)))


def wall_half_effect(maps, grains_only, g) -> dict:
    """What the walls' half of the grain-wall virials adds: its share of the integral, and the mean pressure
    of the bins along the side walls (first bin column each side, above the base) and along the base (the
    row holding the base line, outside the hole) with and without it."""
    chk = maps.virial_check()
    x, y = maps.x_centres, maps.y_centres
    side = np.zeros(x.size, bool)
    side[[0, -1]] = True
    above = y > g.base_y + np.diff(maps.y_edges)[0]
    base_row = (maps.y_edges[:-1] <= g.base_y) & (maps.y_edges[1:] > g.base_y)
    off_hole = (x < g.hole_lo) | (x > g.hole_hi)
    out = {"wall_virial_included": bool(maps.wall_virial_included), "virial_check": chk,
           "wall_half_share_of_virial": chk["direct_walls"] / chk["direct"]}
    for nm, m in (("with_walls", maps), ("grains_only", grains_only)):
        out[f"pressure_side_wall_bins_{nm}"] = float(np.nanmean(m.pressure[side][:, above]))
        out[f"pressure_base_row_bins_{nm}"] = float(np.nanmean(m.pressure[off_hole][:, base_row]))
    return out


def _layout(maps, g):
    """(d, D, hole centre, bin centres x and y, their meshgrid X and Y, the columns at least
    WALL_MARGIN grain diameters from the side walls) of a map of the silo ``g``."""
    d = g.grain_diameter
    x, y = maps.x_centres, maps.y_centres
    X, Y = np.meshgrid(x, y, indexing="ij")
    bulk_x = (x > g.x_lo + WALL_MARGIN * d) & (x < g.x_hi - WALL_MARGIN * d)
    return d, g.hole_hi - g.hole_lo, 0.5 * (g.hole_lo + g.hole_hi), x, y, X, Y, bulk_x


def pressure_numbers(maps, g, y_surf: float) -> dict:
    """Fig. 9's numbers: hydrostatic slope of the pressure, the normal stresses, its drop over the hole."""
    d, D, xc, x, y, X, Y, bulk_x = _layout(maps, g)
    P, rho = maps.pressure, maps.results.mass_density
    # horizontally averaged pressure against depth h = y_surface - y, away from the walls
    p_h = np.nanmean(np.where(bulk_x[:, None], P, np.nan), axis=0)
    rho_h = np.nanmean(np.where(bulk_x[:, None], rho, np.nan), axis=0)
    h = y_surf - y
    # the linear part: below the top 5 d, above the hole region (y > D)
    lin = (h > 5 * d) & (y > g.base_y + D) & np.isfinite(p_h)
    slope, icpt = np.polyfit(h[lin], p_h[lin], 1)
    resid = p_h[lin] - (icpt + slope * h[lin])
    rho_bulk = float(np.mean(rho_h[lin]))
    # the two normal stresses (virial part): does sigma_yy carry the whole weight (hydrostatic), and the
    # ratio K = sigma_xx / sigma_yy (1 in a liquid; P = sigma_yy (1 + K) / 2)
    vs = maps.results.virial_stress
    sxx_h = np.nanmean(np.where(bulk_x[:, None], vs[..., 0], np.nan), axis=0)
    syy_h = np.nanmean(np.where(bulk_x[:, None], vs[..., 1], np.nan), axis=0)
    slope_yy = float(np.polyfit(h[lin], syy_h[lin], 1)[0])
    slope_xx = float(np.polyfit(h[lin], sxx_h[lin], 1)[0])
    low = (Y > g.base_y) & (Y < g.base_y + D / 2)
    over = low & (np.abs(X - xc) < D / 2)
    beside = low & (np.abs(X - xc) > D) & bulk_x[:, None]
    return {
        "pressure_slope_dP_dh": float(slope), "pressure_intercept": float(icpt),
        "pressure_linear_rms_residual": float(np.sqrt(np.mean(resid**2))),
        "pressure_fit_range_h": [float(h[lin].min()), float(h[lin].max())],
        "mass_density_bulk": rho_bulk, "hydrostatic_slope_rho_g": rho_bulk * g.gravity,
        "slope_over_hydrostatic": float(slope / (rho_bulk * g.gravity)),
        "sigma_yy_slope_over_rho_g": slope_yy / (rho_bulk * g.gravity),
        "sigma_xx_slope_over_rho_g": slope_xx / (rho_bulk * g.gravity), "K_xx_over_yy": slope_xx / slope_yy,
        "pressure_over_hole_low": float(np.nanmean(P[over])), "pressure_beside_hole_low": float(np.nanmean(P[beside])),
    }


def numbers(maps, g, y_surf: float) -> dict:
    """The kinetic-energy numbers the report quotes (Figs. 14-15): the funnel, the energies over the hole
    and at mid height, and where the spin is largest; energies per grain, also in m g d (m = grain mass)."""
    d, D, xc, x, y, X, Y, bulk_x = _layout(maps, g)
    low = (Y > g.base_y) & (Y < g.base_y + D / 2)
    over = low & (np.abs(X - xc) < D / 2)
    ke, kr = maps.ke_trans, maps.ke_rot
    mid = (Y > g.base_y + 0.4 * (y_surf - g.base_y)) & (Y < g.base_y + 0.6 * (y_surf - g.base_y)) & bulk_x[:, None]
    # spin just above the base: where is the rotational KE largest, left and right of the hole centre?
    row = (y > g.base_y) & (y < g.base_y + 2.5 * d)
    kr_row = np.nanmean(kr[:, row], axis=1)
    left, right = x < xc, x > xc
    x_left = float(x[left][np.nanargmax(kr_row[left])])
    x_right = float(x[right][np.nanargmax(kr_row[right])])
    centre = np.abs(x - xc) < d * 1.5
    # the funnel: width of the band where the KE per grain exceeds 10 % of its row's maximum, by height
    funnel, funnel_D = {}, {}
    for yy in (2.0, 6.0, 10.0, 14.0, 20.0, 30.0):
        j = int(np.argmin(np.abs(y - (g.base_y + yy * d))))
        col = np.where(bulk_x, ke[:, j], np.nan)
        w = float(np.sum(col > 0.1 * np.nanmax(col)) * np.diff(x)[0])
        funnel[f"{yy:g}"] = w / d
        funnel_D[f"{yy:g}"] = w / D
    mgd = float(np.median(maps.results.mass_density[maps.number_density > 0]
                          / maps.number_density[maps.number_density > 0])) * g.gravity * d
    out = {
        "ke_trans_over_hole_low": float(np.nanmean(ke[over])), "ke_trans_mid_height": float(np.nanmean(ke[mid])),
        "ke_rot_over_hole_low": float(np.nanmean(kr[over])), "ke_rot_mid_height": float(np.nanmean(kr[mid])),
        "ke_rot_max_x_left": x_left, "ke_rot_max_x_right": x_right, "hole_edges": [g.hole_lo, g.hole_hi],
        "ke_rot_max_x_over_half_hole": [(x_left - xc) / (D / 2), (x_right - xc) / (D / 2)],
        "ke_rot_row_centre": float(np.nanmean(kr_row[centre])), "ke_rot_row_max": float(np.nanmax(kr_row)),
        "ke_funnel_width_over_d_by_height": funnel, "ke_funnel_width_over_D_by_height": funnel_D,
        "m_g_d": mgd,
    }
    for k in ("ke_trans_over_hole_low", "ke_trans_mid_height", "ke_rot_over_hole_low", "ke_rot_mid_height",
              "ke_rot_row_centre", "ke_rot_row_max"):
        out[k + "_mgd"] = out[k] / mgd
    out["ke_trans_hole_over_mid"] = out["ke_trans_over_hole_low"] / out["ke_trans_mid_height"]
    out["ke_rot_row_max_over_centre"] = out["ke_rot_row_max"] / out["ke_rot_row_centre"]
    out["ke_rot_over_trans_over_hole"] = out["ke_rot_over_hole_low"] / out["ke_trans_over_hole_low"]
    return out


if __name__ == "__main__":
    main()
