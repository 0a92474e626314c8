"""Fig. 7 of Hirshfeld, Radzyner & Rapaport (1997): flux against container width W at D = 10 d.

    python reproduction/fig07_width.py [--runs DIR] [--no-run]

Runs campaigns/fig07_width.yaml through silo_lmp.campaign (resumable, one run at a time by
default), then draws flux dN/dt against W, one curve per side wall (g granular, r rough,
e elastic, p periodic) and the "t" variant (no rotation, no transverse damping; granular walls),
as in the paper's figure, and writes docs/reproduction/fig07_width.png/.csv/.json with the
paper's claims checked in numbers.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import campaign_wall, not_done, parse_args, run, runs_table  # noqa: E402

from silo_lmp.analysis.outputs import save_figure, write_csv, write_json  # noqa: E402
from silo_lmp.plotting._axes import get_axes  # noqa: E402

LABELS = {"g": "g: granular walls", "r": "r: rough walls", "e": "e: elastic walls", "p": "p: periodic (no walls)",
          "t": "t: granular walls, no rotation or transverse damping"}
#: horizontal offset between the curves' points (d), so overlapping error bars stay readable
OFFSET = 0.3
#: a run whose block fluxes scatter by more than this relative standard error is not steady (the W = 12 d
#: runs: the flux keeps rising through the run); drawn open, left out of the curves and the checks
MAX_REL_ERROR = 0.03
#: the paper's "walls negligible for W > 4 D" checked at W >= this many D
WIDE = 4.0


def _z(a, b):
    """(a - b) / combined standard error, for rows a and b."""
    return (a["flux"] - b["flux"]) / math.hypot(a["flux_sem"], b["flux_sem"])


def checks(curves: dict, hole: float) -> dict:
    """The paper's Sec. IV B claims, in numbers (z: difference / combined standard error)."""
    out = {}
    g = curves.get("g", {})
    if g:
        ws = sorted(g)
        out["g_narrowest_over_widest"] = {"W": [ws[0], ws[-1]], "ratio": g[ws[0]]["flux"] / g[ws[-1]]["flux"],
                                          "z": _z(g[ws[0]], g[ws[-1]])}
    for c in ("r", "e", "p", "t"):
        common = sorted(set(curves.get(c, {})) & set(g))
        out[f"{c}_minus_g"] = [{"W": w, "rel": curves[c][w]["flux"] / g[w]["flux"] - 1, "z": _z(curves[c][w], g[w])}
                               for w in common]
    wide = [(c, w, r) for c, rows in curves.items() if c != "t" for w, r in rows.items() if w >= WIDE * hole]
    if wide:
        f = [r["flux"] for _, _, r in wide]
        out["walls_at_W_ge_4D"] = {"runs": [f"{c}_W{w:g}" for c, w, _ in wide], "min": min(f), "max": max(f),
                                   "spread_rel": (max(f) - min(f)) / (sum(f) / len(f))}
    return out


def main():
    args = parse_args(__doc__, "fig07_width.yaml", "runs/fig07_width")
    wall = run(args)
    rows = [r for r in runs_table(args.runs) if isinstance(r.get("flux"), float) and not math.isnan(r["flux"])]
    curves: dict = {}
    unsteady = [r for r in rows if r["rel_error"] > MAX_REL_ERROR]
    for r in rows:
        if r["rel_error"] <= MAX_REL_ERROR:
            curves.setdefault(r["curve"], {})[r["width"]] = r
    hole = rows[0]["hole"]
    ax = get_axes(figsize=(6.0, 4.5))
    for i, c in enumerate(("g", "r", "e", "p", "t")):
        if c not in curves:
            continue
        ws = sorted(curves[c])
        dx = (i - 2) * OFFSET   # curves side by side where they overlap
        ax.errorbar([w + dx for w in ws], [curves[c][w]["flux"] for w in ws], yerr=[curves[c][w]["flux_sem"] for w in ws],
                    fmt="o-" if c != "t" else "s--", ms=4, capsize=2, color=f"C{i}", label=LABELS[c])
        ax.annotate(c, (ws[-1], curves[c][ws[-1]]["flux"]), xytext=(4, 0), textcoords="offset points")
    failed = not_done(args.runs)
    note = []
    if unsteady:
        note.append("not steady (flux rising): " + ", ".join(f"{r['run']} ({r['flux']:.0f} +- {r['flux_sem']:.0f})"
                                                           for r in unsteady))
    if failed:
        note.append("stopped before the end (a grain lost, or a guard): " + ", ".join(failed))
    if note:
        ax.text(0.98, 0.98, "\n".join(note), transform=ax.transAxes, fontsize="x-small", color="0.3", ha="right",
                va="top")
    ax.axvline(WIDE * hole, color="0.6", lw=0.8, ls=":")
    ax.text(WIDE * hole, ax.get_ylim()[0], " W = 4D", color="0.4", fontsize="small", va="bottom")
    ax.set_xlabel("container width W (d)")
    ax.set_ylabel("flux dN/dt (grains per unit time)")
    ax.set_title(f"Fig. 7: D = {hole:g} d, N = 50 W (constant head)", fontsize="medium")
    ax.legend(fontsize="x-small", loc="center right", bbox_to_anchor=(1.0, 0.42))   # between the t curve and the rest
    out = Path(args.out)
    save_figure(ax.figure, out / "fig07_width")
    cols = ("run", "curve", "rel_error", "container.walls.type", "grains.rotation", "width", "n", "flux", "flux_sem", "n_blocks",
            "vy", "vy_sem", "abs_vx", "wall_time_s")
    write_csv(out / "fig07_width.csv", {k: [r.get(k) for r in rows] for k in cols})
    res = {"checks": checks(curves, hole), "not_steady": [r["run"] for r in unsteady],
           "failed": failed, "wall": campaign_wall(args.runs), "driver_wall_s": wall}
    write_json(out / "fig07_width.json", res)
    for c in sorted(curves):
        print(c, " ".join(f"W{w:g}: {curves[c][w]['flux']:.1f}+-{curves[c][w]['flux_sem']:.1f}" for w in sorted(curves[c])))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
