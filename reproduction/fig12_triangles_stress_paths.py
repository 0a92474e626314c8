"""Figs. 12-13: triangle stress snapshot (virial > 1.6 x mean drawn black) and centre-of-mass paths.

    python reproduction/fig12_triangles_stress_paths.py [--scene FILE] [--folder DIR] [--tag TAG]
                                                        [--runs DIR] [--skip 5] [--window 25]

--scene (a file under scenes/; default fig12_triangles_periodic_D16_W80_N6000.yaml, the paper's
triangle geometry W = 5 D; fig12_triangles_periodic_D16_W64_N1500.yaml and ..._W40_N600.yaml are the
smaller checks): triangles, periodic y (the paper's recycling for these two figures), run with
silo_lmp.runner.run_scene into --folder (default RUNS/<scene name>; a finished run is reused, and must be
the scene's). Fig. 12: silo_lmp.analysis.stress_snapshot of the last frame, and over every frame after
--skip time units the fraction of high-stress grains and how many of them touch another one (chains),
against the same number of grains picked at random (anywhere, or with the high grains' height
distribution: the virial grows with depth, so the high grains gather near the base). Fig. 13:
silo_lmp.analysis.GrainPaths over consecutive windows of --window frames (200 steps apart): path lengths
by region, how crooked the paths are, where the stream crosses a height above the hole and how much the
pattern keeps from window to window. Writes docs/reproduction/fig12_stress_snapshot<_TAG>.png,
fig13_paths<_TAG>.png, fig12_snapshot<_TAG>.csv, fig12_13<_TAG>.json (the last window drawn).
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from common import DEFAULT_RUNS, REPO, Timer, figure, open_flow_run, save, write_csv, write_json

SCENE = "fig12_triangles_periodic_D16_W80_N6000.yaml"
#: two grains "touch" (a chain link) when their centres are closer than this many grain diameters
TOUCH_DIAMETERS = 1.0
#: the paper's threshold: more than 60 % above the mean (Sec. IV D)
FACTOR = 1.6
#: height bands (grain diameters) for the depth-matched random picks and the band-mean threshold
BAND_DIAMETERS = 2.0
#: blocks of consecutive frames for the error of a frame mean (frames 0.2 time units apart are correlated)
N_BLOCKS = 5
#: a path counts for crookedness only if the grain moved at least this many grain diameters net
MIN_NET_DIAMETERS = 1.0
#: bins (grain diameters) of the path-length maps compared from window to window
MAP_BIN_DIAMETERS = 2.0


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


def random_pick(n: int, k: int, rng) -> np.ndarray:
    """Mask of k of n grains picked at random."""
    pick = np.zeros(n, bool)
    pick[rng.choice(n, k, replace=False)] = True
    return pick


def matched_pick(band, mask, rng) -> np.ndarray:
    """As many random grains in every height band as ``mask`` has there (the same height distribution)."""
    pick = np.zeros(mask.size, bool)
    for b in np.unique(band[mask]):
        members = np.flatnonzero(band == b)
        pick[rng.choice(members, int(np.sum(mask & (band == b))), replace=False)] = True
    return pick


def block_mean(values) -> tuple[float, float]:
    """Mean of a per-frame series and its error from N_BLOCKS blocks of consecutive frames."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    blocks = [b.mean() for b in np.array_split(v, N_BLOCKS) if b.size]
    return float(v.mean()), float(np.std(blocks, ddof=1) / np.sqrt(len(blocks)))


def mean_err(values) -> tuple[float, float]:
    """Mean over windows and its standard error (nan with fewer than two)."""
    v = np.asarray(values, float)
    v = v[np.isfinite(v)]
    if v.size < 2:
        return (float(v.mean()) if v.size else float("nan")), float("nan")
    return float(v.mean()), float(np.std(v, ddof=1) / np.sqrt(v.size))


def band_high(s, g, d: float, top: float):
    """(height band index, mask) of a StressSnapshot: a grain of the pile (below ``top``) is high if its virial
    exceeds FACTOR x the mean of its own height band of BAND_DIAMETERS d: the stress excess left once the
    hydrostatic growth with depth is taken out (the paper's threshold uses the mean of the whole frame)."""
    pile = (s.y < top) & (s.y > g.base_y)
    band = np.floor((s.y - g.base_y) / (BAND_DIAMETERS * d)).astype(int)
    band_mean = np.zeros(s.virial.size)
    for b in np.unique(band[pile]):
        m = pile & (band == b)
        band_mean[m] = np.mean(s.virial[m])
    return band, pile & (s.virial > FACTOR * band_mean)


def frame_stress(fr, g, d, rng) -> dict:
    """Fig. 12 measures of one frame (see the module docstring)."""
    from silo_lmp.analysis import stress_snapshot

    s = stress_snapshot(fr, factor=FACTOR)
    top = pile_top(fr.y, g.base_y, d)
    pile = (fr.y < top) & (fr.y > g.base_y)
    band, local = band_high(s, g, d, top)
    high_y = s.y[s.high] - g.base_y
    return {
        "fraction": s.fraction_high,
        "pile_fraction": float(np.mean(s.virial[pile] > FACTOR * np.mean(s.virial[pile]))),
        "chain": chain_fraction(s.x, s.y, s.high, d),
        "chain_random": chain_fraction(s.x, s.y, random_pick(s.high.size, int(s.high.sum()), rng), d),
        "chain_random_depth": chain_fraction(s.x, s.y, matched_pick(band, s.high, rng), d),
        "high_height_over_top": float(np.mean(high_y) / (top - g.base_y)) if high_y.size else float("nan"),
        "local_fraction": float(np.sum(local) / np.sum(pile)),
        "local_chain": chain_fraction(s.x, s.y, local, d),
        "local_chain_random_depth": chain_fraction(s.x, s.y, matched_pick(band, local, rng), d),
    }


def window_paths(traj, w0: int, w1: int, g, d: float, y_top: float) -> tuple[dict, object]:
    """Fig. 13 measures of the frames w0..w1-1 (GrainPaths); returns (measures, the GrainPaths)."""
    from silo_lmp.analysis import GrainPaths

    paths = GrainPaths(traj).run(start=w0, stop=w1)
    L = paths.path_length()
    x, y = paths.results.x, paths.results.y
    x0, y0 = x[0], y[0]
    D = g.hole_hi - g.hole_lo
    W = g.x_hi - g.x_lo
    xc = 0.5 * (g.hole_lo + g.hole_hi)
    h = y0 - g.base_y
    box_h = traj.index.box_hi[-1, 1] - traj.index.box_lo[-1, 1]
    moved = L < 0.5 * box_h                                     # no periodic wrap inside the window
    regions = {
        "near_hole": (np.hypot(x0 - xc, h) < D) & (h > 0),      # within D of the hole centre
        "above_hole": (np.abs(x0 - xc) < D) & (h > D) & (h < 3 * D),   # the column just above that
        "corners": (np.abs(x0 - xc) > 0.5 * W - D) & (h > 0) & (h < D),  # beside the hole, at the walls
        "bulk": (h > D) & (y0 < y_top - 2 * d),                 # the pile above the hole region
    }
    out = {}
    for k, m in regions.items():
        sel = m & moved
        out[f"path_{k}"] = float(np.mean(L[sel]) / d) if sel.any() else float("nan")
        out[f"n_{k}"] = int(np.sum(sel))
    # crookedness: path length over net displacement of the grains that moved at least MIN_NET_DIAMETERS d
    # net, starting near or above the hole (1 = straight)
    net = np.hypot(x[-1] - x0, y[-1] - y0)
    flow = (regions["near_hole"] | regions["above_hole"]) & moved & (net > MIN_NET_DIAMETERS * d)
    out["crooked_median"] = float(np.median(L[flow] / net[flow])) if flow.any() else float("nan")
    out["n_crooked"] = int(np.sum(flow))
    # where the stream crosses the heights D..3D: the downward-displacement-weighted mean x (hole centre 0)
    band = (h > D) & (h < 3 * D) & moved
    down = np.clip(y0 - y[-1], 0.0, None)
    out["stream_x_over_d"] = (float(np.sum(down[band] * (x0[band] - xc)) / np.sum(down[band]) / d)
                              if np.sum(down[band]) > 0 else float("nan"))
    # a path-length map of the lower pile (bins of MAP_BIN_DIAMETERS d up to 3 D; grains of the pile only)
    ex = np.arange(g.x_lo, g.x_hi + 1e-9, MAP_BIN_DIAMETERS * d)
    ey = np.arange(g.base_y, g.base_y + 3 * D + 1e-9, MAP_BIN_DIAMETERS * d)
    sel = moved & (h > 0) & (y0 < y_top - 2 * d)
    tot = np.histogram2d(x0[sel], y0[sel], [ex, ey], weights=L[sel])[0]
    cnt = np.histogram2d(x0[sel], y0[sel], [ex, ey])[0]
    out["map"] = np.where(cnt > 0, tot / np.maximum(cnt, 1), np.nan)
    return out, paths


def map_correlation(maps, lag: int) -> float:
    """Mean Pearson correlation of the path-length maps of windows ``lag`` apart (bins filled in both)."""
    r = []
    for a, b in zip(maps[:-lag], maps[lag:]):
        ok = np.isfinite(a) & np.isfinite(b)
        if ok.sum() > 2:
            r.append(np.corrcoef(a[ok], b[ok])[0, 1])
    return float(np.mean(r)) if r else float("nan")


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=SCENE, help="scene file under scenes/ (periodic-y triangles, stress dumped)")
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the run folders (outside the repo)")
    ap.add_argument("--folder", default=None, help="the run folder (default RUNS/<scene name>)")
    ap.add_argument("--tag", default="", help="suffix of the output files (default none: the figures)")
    ap.add_argument("--skip", type=float, default=5.0, help="time units after the opening left out (transient)")
    ap.add_argument("--window", type=int, default=25, help="frames of one trajectory window (Fig. 13)")
    a = ap.parse_args(argv)
    from silo_lmp.scene import load_scene

    name = load_scene(REPO / "scenes" / a.scene).name
    folder = Path(a.folder) if a.folder else Path(a.runs) / name
    sfx = f"_{a.tag}" if a.tag else ""

    from silo_lmp.analysis import stress_snapshot

    with Timer() as tm:
        summ, run, g, traj, start = open_flow_run(a.scene, folder, a.skip)
        if summ.scene["name"] != name:
            raise SystemExit(f"{folder}: holds a run of scene {summ.scene['name']!r}, not {name!r} ({a.scene})")
        d = g.grain_diameter
        rng = np.random.default_rng(0)
        per_frame = [frame_stress(traj.frame(k), g, d, rng) for k in range(start, traj.n_frames)]
        last = traj.frame(-1)
        snap = stress_snapshot(last, factor=FACTOR)
        y_top = pile_top(last.y, g.base_y, d)
        tall = min(2.0, max(1.0, (y_top - g.base_y) / (g.x_hi - g.x_lo)))
        fig, axes = figure(2, 6.0, 5.0 * tall)
        local = band_high(snap, g, d, y_top)[1]
        for ax, sn, what in ((axes[0], snap, "1.6 x mean (the paper's)"),
                             (axes[1], dataclasses.replace(snap, high=local), f"1.6 x its {BAND_DIAMETERS:g} d height band's mean")):
            sn.plot(g.disk_diameter, ax=ax)
            ax.set_ylim(g.base_y - d, y_top + 2 * d)   # the pile (grains falling through the periodic box above)
            ax.set_title(f"virial > {what}: {sn.high.sum()} of {sn.high.size} black", fontsize="small")
        fig.suptitle(f"Fig. 12: triangles, N = {snap.high.size}, W = {g.x_hi - g.x_lo:g}, step {snap.step}",
                     fontsize="small")
        save(fig, f"fig12_stress_snapshot{sfx}.png")
        write_csv(f"fig12_snapshot{sfx}.csv", {"x": np.round(snap.x, 4), "y": np.round(snap.y, 4),
                                               "virial": np.round(snap.virial, 4), "high": snap.high.astype(int)})
        # Fig. 13: consecutive windows of a.window frames, the last one ending at the last frame
        n_win = (traj.n_frames - start) // a.window
        if n_win < 1:
            raise SystemExit(f"{folder}: fewer than --window {a.window} frames after --skip {a.skip}")
        bounds = [(traj.n_frames - (n_win - i) * a.window, traj.n_frames - (n_win - i - 1) * a.window)
                  for i in range(n_win)]
        wins = []
        for w0, w1 in bounds:
            top0 = pile_top(traj.frame(w0).y, g.base_y, d)
            m, paths = window_paths(traj, w0, w1, g, d, top0)
            wins.append(m)
        w0 = bounds[-1][0]
        fig, ax = figure(1, 6.0, 5.0 * tall)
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
        save(fig, f"fig13_paths{sfx}.png")
    res = {"scene": a.scene, "grains": int(snap.high.size), "width": float(g.x_hi - g.x_lo),
           "hole": float(g.hole_hi - g.hole_lo), "grain_diameter": float(d),
           "frames": [int(traj.steps[start]), int(traj.steps[-1])], "n_frames": len(per_frame),
           "pile_top": float(y_top), "error": f"standard error of the mean over {N_BLOCKS} blocks of frames "
                                              "(Fig. 12) or over the windows (Fig. 13)"}
    for key in per_frame[0]:
        v = [p[key] for p in per_frame]
        res[key], res[key + "_err"] = block_mean(v)
        res[key + "_frame_sd"] = float(np.nanstd(v, ddof=1))
    res.update({"snapshot_step": int(snap.step), "snapshot_high": int(snap.high.sum()),
                "paths_window_time": float(span), "paths_window_frames": int(a.window), "n_windows": n_win})
    for key in wins[0]:
        if key == "map":
            continue
        if key.startswith("n_"):
            res[key] = int(np.mean([w[key] for w in wins]))
        else:
            res[key], res[key + "_err"] = mean_err([w[key] for w in wins])
    sx = [w["stream_x_over_d"] for w in wins]
    res["stream_x_sd_over_d"] = float(np.nanstd(sx, ddof=1)) if n_win > 1 else float("nan")
    maps = [w["map"] for w in wins]
    res["map_correlation_by_lag"] = [map_correlation(maps, k) for k in range(1, n_win)]
    res.update({"wall_time_run_s": summ.wall_time_s, "settle_steps": summ.steps.settle,
                "flow_steps": summ.steps.final - summ.steps.hole_opened,
                "wall_time_analysis_s": round(tm.seconds, 1)})
    write_json(f"fig12_13{sfx}.json", res)
    print(res)


if __name__ == "__main__":
    main()
