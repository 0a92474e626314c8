"""Figs. 9, 14, 15: pressure, translational and rotational kinetic-energy maps of a flowing silo.

    python reproduction/fig09_fields.py [--runs DIR] [--bin 2] [--skip 10]

Scene scenes/fig09_disks_flow_D10_W50_N4000.yaml (disks, W = 50, N = 4000, D = 10, continuous feed),
run with silo_lmp.runner.run_scene into DIR/fig09 (reused when finished); maps with
silo_lmp.analysis.FieldMaps over the frames from --skip time units after the opening (the steady
flow), bins of --bin d. Writes docs/reproduction/fig09_pressure_map.png, fig14_ke_trans_map.png,
fig15_ke_rot_map.png, fig09_fields.csv (the maps) and fig09_fields.json (the numbers quoted in
docs/reproduction.md, with the wall times). The pressure map includes the container disks' half of
every grain-wall pair virial (the run's walls.lammpstrj, scene outputs.wall_forces; FieldMaps(walls=));
the json also gives the map without it, near the walls, to show what that half changes.
"""

from __future__ import annotations

import argparse

import numpy as np

from fields_common import DEFAULT_RUNS, Timer, figure, open_flow_run, save, write_csv, write_json

SCENE = "fig09_disks_flow_D10_W50_N4000.yaml"
#: bins this close (grain diameters) to a side wall are left out of horizontal averages (the paper:
#: "the behavior very close to the walls is an artifact of the spatial coarse graining")
WALL_MARGIN = 3.0


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the run folders (outside the repo)")
    ap.add_argument("--bin", type=float, default=2.0, help="bin size of the maps, in grain diameters")
    ap.add_argument("--skip", type=float, default=10.0, help="time units after the opening left out (transient)")
    a = ap.parse_args(argv)

    from pathlib import Path

    from silo_lmp.analysis import FieldMaps, Grid, open_wall_forces
    from silo_lmp.analysis.pressure_profile import free_surface_height
    from silo_lmp.plotting import plot_map

    folder = Path(a.runs) / "fig09"
    with Timer() as tm:
        summ, run, g, traj, start = open_flow_run(SCENE, folder, a.skip)
        d = g.grain_diameter
        last = traj.frame(-1)
        inside = (last.x > g.x_lo) & (last.x < g.x_hi)
        y_surf = free_surface_height(last.x[inside], last.y[inside], g.x_lo, g.x_hi, 2.0 * d)
        grid = Grid.regular(g.x_lo, g.x_hi, g.base_y - 2 * a.bin * d, y_surf + a.bin * d, a.bin * d)
        walls = open_wall_forces(run.wall_forces_file, g)
        maps = FieldMaps(traj, grid, walls=walls).run(start=start)
        res = numbers(maps, g, y_surf)
        res.update(wall_half_effect(maps, FieldMaps(traj, grid).run(start=start), g))
        res.update(frames=[int(traj.steps[start]), int(traj.steps[-1])], n_frames=int(maps.results.n_frames),
                   bin=a.bin * d, y_surface=y_surf)
        empty = maps.number_density == 0
        for field, name, label in (("pressure", "fig09_pressure_map.png", "pressure (force / length)"),
                                   ("ke_trans", "fig14_ke_trans_map.png", "translational KE per grain"),
                                   ("ke_rot", "fig15_ke_rot_map.png", "rotational KE per grain")):
            fig, ax = figure(1, 6.0, 5.5)
            plot_map(getattr(maps, field), maps.x_centres, maps.y_centres, ax=ax, label=label, empty_mask=empty)
            ax.axhline(g.base_y, color="w", lw=0.5)
            ax.plot([g.hole_lo, g.hole_hi], [g.base_y, g.base_y], "r-", lw=2)
            ax.set_title(f"Fig. {int(name.split('_')[0][3:])}: disks, W = 50, N = 4000, D = 10 (flowing)",
                         fontsize="small")
            save(fig, name)
        write_csv("fig09_fields.csv", {k: np.round(v, 6) for k, v in maps.tables().items()})
    res["wall_time_run_s"] = summ.get("wall_time_s")
    res["wall_time_analysis_s"] = round(tm.seconds, 1)
    write_json("fig09_fields.json", res)
    print({k: v for k, v in res.items() if not isinstance(v, (list, dict))})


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


def numbers(maps, g, y_surf: float) -> dict:
    """The quantities the report quotes: hydrostatic slope of the pressure, its drop over the hole, the
    kinetic-energy funnel and where the spin is largest."""
    d = g.grain_diameter
    D = g.hole_hi - g.hole_lo
    xc = 0.5 * (g.hole_lo + g.hole_hi)
    x, y = maps.x_centres, maps.y_centres
    X, Y = np.meshgrid(x, y, indexing="ij")
    bulk_x = (x > g.x_lo + WALL_MARGIN * d) & (x < g.x_hi - WALL_MARGIN * d)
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
    funnel = {}
    for yy in (2.0, 6.0, 10.0, 14.0, 20.0, 30.0):
        j = int(np.argmin(np.abs(y - (g.base_y + yy * d))))
        col = np.where(bulk_x, ke[:, j], np.nan)
        funnel[f"{yy:g}"] = float(np.sum(col > 0.1 * np.nanmax(col)) * np.diff(x)[0] / d)
    return {
        "pressure_slope_dP_dh": float(slope), "pressure_intercept": float(icpt),
        "pressure_linear_rms_residual": float(np.sqrt(np.mean(resid**2))),
        "pressure_fit_range_h": [float(h[lin].min()), float(h[lin].max())],
        "mass_density_bulk": rho_bulk, "hydrostatic_slope_rho_g": rho_bulk * g.gravity,
        "slope_over_hydrostatic": float(slope / (rho_bulk * g.gravity)),
        "sigma_yy_slope_over_rho_g": slope_yy / (rho_bulk * g.gravity),
        "sigma_xx_slope_over_rho_g": slope_xx / (rho_bulk * g.gravity), "K_xx_over_yy": slope_xx / slope_yy,
        "pressure_over_hole_low": float(np.nanmean(P[over])), "pressure_beside_hole_low": float(np.nanmean(P[beside])),
        "ke_trans_over_hole_low": float(np.nanmean(ke[over])), "ke_trans_mid_height": float(np.nanmean(ke[mid])),
        "ke_rot_over_hole_low": float(np.nanmean(kr[over])), "ke_rot_mid_height": float(np.nanmean(kr[mid])),
        "ke_rot_max_x_left": x_left, "ke_rot_max_x_right": x_right, "hole_edges": [g.hole_lo, g.hole_hi],
        "ke_rot_row_centre": float(np.nanmean(kr_row[centre])), "ke_rot_row_max": float(np.nanmax(kr_row)),
        "ke_funnel_width_over_d_by_height": funnel,
    }


if __name__ == "__main__":
    main()
