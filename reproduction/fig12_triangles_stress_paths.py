"""Figs. 12-13: triangle stress snapshot (virial > 1.6 x mean drawn black) and centre-of-mass paths.

    python reproduction/fig12_triangles_stress_paths.py [--runs DIR] [--skip 5] [--window 15]

Scene scenes/fig12_triangles_periodic_D16_W64_N1500.yaml (triangles, periodic y: the paper's recycling
for these two figures), run with silo_lmp.runner.run_scene into DIR/fig12 (reused when finished).
Fig. 12: silo_lmp.analysis.stress_snapshot of the last frame, and over every frame after --skip time
units the fraction of high-stress grains and how many of them touch another one (chains). Fig. 13:
silo_lmp.analysis.GrainPaths over the last --window frames (200 steps apart). Writes
docs/reproduction/fig12_stress_snapshot.png, fig13_paths.png, fig12_snapshot.csv, fig12_13.json.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from fields_common import DEFAULT_RUNS, Timer, figure, open_flow_run, save, write_csv, write_json

SCENE = "fig12_triangles_periodic_D16_W64_N1500.yaml"
#: two grains "touch" (a chain link) when their centres are closer than this many grain diameters
TOUCH_DIAMETERS = 1.0


def pile_top(y, base_y: float, d: float) -> float:
    """Top of the dense pile: the first band of height d (from the base up) holding fewer than a third of
    the grains of the typical lowest bands (the periodic box above the pile holds grains in free fall)."""
    edges = np.arange(base_y, float(np.max(y)) + d, d)
    n = np.histogram(y, edges)[0]
    ref = np.median(n[:5])
    low = np.flatnonzero(n < ref / 3.0)
    return float(edges[low[0]]) if low.size else float(edges[-1])


def chain_fraction(x, y, high, d) -> float:
    """Fraction of the high-stress grains with another high-stress grain within TOUCH_DIAMETERS d."""
    from scipy.spatial import cKDTree

    p = np.column_stack([x[high], y[high]])
    if len(p) < 2:
        return float("nan")
    dist, _ = cKDTree(p).query(p, k=2)
    return float(np.mean(dist[:, 1] < TOUCH_DIAMETERS * d))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the run folders (outside the repo)")
    ap.add_argument("--skip", type=float, default=5.0, help="time units after the opening left out (transient)")
    ap.add_argument("--window", type=int, default=25, help="frames of the trajectory window (Fig. 13)")
    a = ap.parse_args(argv)

    from silo_lmp.analysis import GrainPaths, stress_snapshot

    folder = Path(a.runs) / "fig12"
    with Timer() as tm:
        summ, run, g, traj, start = open_flow_run(SCENE, folder, a.skip)
        d = g.grain_diameter
        fractions, pile_fractions, chains, rnd = [], [], [], []
        rng = np.random.default_rng(0)
        for k in range(start, traj.n_frames):
            fr = traj.frame(k)
            s = stress_snapshot(fr)
            fractions.append(s.fraction_high)
            # the periodic box is about twice the pile's height: grains in free fall (zero virial) lower the
            # mean over all grains; the same threshold taken over the grains in the pile only
            top = pile_top(fr.y, g.base_y, d)
            pile = (fr.y < top) & (fr.y > g.base_y)
            pile_fractions.append(float(np.mean(s.virial[pile] > 1.6 * np.mean(s.virial[pile]))))
            chains.append(chain_fraction(s.x, s.y, s.high, d))
            # the same number of grains picked at random: how often they touch by chance
            pick = np.zeros(s.high.size, bool)
            pick[rng.choice(s.high.size, int(s.high.sum()), replace=False)] = True
            rnd.append(chain_fraction(s.x, s.y, pick, d))
        last = traj.frame(-1)
        snap = stress_snapshot(last)
        y_top = pile_top(last.y, g.base_y, d)
        fig, ax = figure(1, 6.0, 5.0)
        snap.plot(g.disk_diameter, ax=ax)
        ax.set_ylim(g.base_y - d, y_top + 2 * d)       # the pile (grains falling through the periodic box above)
        ax.set_title(f"Fig. 12: triangles, virial > 1.6 x mean in black (step {snap.step}, "
                     f"{snap.high.sum()} of {snap.high.size})", fontsize="small")
        save(fig, "fig12_stress_snapshot.png")
        write_csv("fig12_snapshot.csv", {"x": np.round(snap.x, 4), "y": np.round(snap.y, 4),
                                         "virial": np.round(snap.virial, 4), "high": snap.high.astype(int)})
        w0 = max(start, traj.n_frames - a.window)
        paths = GrainPaths(traj).run(start=w0)
        fig, ax = figure(1, 6.0, 5.0)
        # the grains in the pile at the start of the window; a periodic wrap moves a grain by the box
        # height: cut there (and at nothing smaller than 3 d)
        in_pile = np.flatnonzero(paths.results.y[0] < y_top)
        paths.plot(jump=3.0 * d, ax=ax, grains=in_pile)
        lc = ax.collections[0]
        lc.set_clim(0.0, float(np.percentile(lc.get_array(), 99)))   # a few grains falling out set no scale
        ax.set_ylim(g.base_y - 2 * d, y_top + d)
        ax.axhline(g.base_y, color="k", lw=0.5)
        ax.plot([g.hole_lo, g.hole_hi], [g.base_y, g.base_y], "r-", lw=2)
        span = (paths.times[-1] - paths.times[0])
        ax.set_title(f"Fig. 13: triangle centre-of-mass paths over {span:g} time units", fontsize="small")
        save(fig, "fig13_paths.png")
        # where the motion is: path length of grains starting near the hole against the rest of the pile
        L = paths.path_length()
        x0, y0 = paths.results.x[0], paths.results.y[0]
        D = g.hole_hi - g.hole_lo
        xc = 0.5 * (g.hole_lo + g.hole_hi)
        near = (np.hypot(x0 - xc, y0 - g.base_y) < D) & (y0 > g.base_y)
        far = (y0 > g.base_y + D) & (y0 < y_top - 2 * d)   # the pile above the hole region
        moved = L < 0.5 * (traj.index.box_hi[-1, 1] - traj.index.box_lo[-1, 1])   # no wrap inside the window
    res = {"frames": [int(traj.steps[start]), int(traj.steps[-1])], "n_frames": len(fractions),
           "fraction_high_mean": float(np.mean(fractions)), "fraction_high_sd": float(np.std(fractions, ddof=1)),
           "fraction_high_pile_threshold_mean": float(np.mean(pile_fractions)),
           "fraction_high_pile_threshold_sd": float(np.std(pile_fractions, ddof=1)), "pile_top": float(y_top),
           "chain_fraction_mean": float(np.nanmean(chains)), "chain_fraction_random_mean": float(np.nanmean(rnd)),
           "snapshot_step": int(snap.step), "snapshot_high": int(snap.high.sum()), "grains": int(snap.high.size),
           "paths_window_time": float(span), "paths_window_frames": int(paths.n_frames),
           "path_length_near_hole_mean_over_d": float(np.mean(L[near & moved]) / d),
           "path_length_bulk_mean_over_d": float(np.mean(L[far & moved]) / d),
           "n_near_hole": int(np.sum(near & moved)), "n_bulk": int(np.sum(far & moved)),
           "wall_time_run_s": summ.get("wall_time_s"), "wall_time_analysis_s": round(tm.seconds, 1)}
    write_json("fig12_13.json", res)
    print(res)


if __name__ == "__main__":
    main()
