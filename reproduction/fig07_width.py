"""Fig. 7 of Hirshfeld, Radzyner & Rapaport (1997): flux against container width W at D = 10 d.

    python reproduction/fig07_width.py [--runs DIR] [--no-run] [--curves r[,e...]]

Runs campaigns/fig07_width.yaml through silo_lmp.campaign (resumable, one run at a time by
default), then draws flux dN/dt against W, one curve per side wall (g granular, r rough,
e elastic, p periodic) and the "t" variant (no rotation, no transverse damping; granular walls),
as in the paper's figure, and writes docs/reproduction/fig07_width.png/.csv/.json with the
paper's claims checked in numbers.

--curves r (a comma-separated list of g, t, r, e, p) runs only those curves' rows of the campaign
(the same scene, sweep values and measurement; campaign name fig07_width_r, default folder
runs/fig07_width_r) and replaces those curves' rows of the committed table docs/reproduction/
fig07_width.csv; the other rows are read from the table, then the figure and the checks are redone
from the merged table. Errors: a row's ``flux_err`` (``series_error``, the package's headline error)
where the table has it, else its ``flux_sem`` (the standard error over the ten blocks: rows measured
before the runs recorded flux_err); ``error_method`` says which.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import ROOT, campaign_wall, not_done, parse_args, run, runs_table, table_rows  # noqa: E402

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
CURVES = ("g", "t", "r", "e", "p")
#: the committed table's columns (flux_err, flux_err_method: series_error; flux_sem: the block SEM)
COLUMNS = ("run", "curve", "rel_error", "container.walls.type", "grains.rotation", "width", "n", "flux", "flux_err",
           "flux_err_method", "flux_sem", "error_method", "n_blocks", "vy", "vy_sem", "abs_vx", "wall_time_s")


def _num(v) -> float | None:
    return v if isinstance(v, float) and not math.isnan(v) else None


def err(row) -> float:
    """The row's standard error of the flux: ``flux_err`` (series_error) if it has one, else ``flux_sem``."""
    return _num(row.get("flux_err")) or row["flux_sem"]


def error_method(row) -> str:
    if _num(row.get("flux_err")):
        return f"series_error ({row.get('flux_err_method') or 'blocking/autocorrelation'})"
    return row.get("error_method") or f"block SEM ({row.get('n_blocks', 10):g} blocks)"


def _z(a, b):
    """(a - b) / combined standard error, for rows a and b."""
    return (a["flux"] - b["flux"]) / math.hypot(err(a), err(b))


def parse_curves(text: str | None) -> tuple[str, ...] | None:
    """'r' or 'r,e' -> ('r',) / ('r', 'e'); SystemExit naming the option for an unknown curve."""
    if text is None:
        return None
    got = tuple(c.strip() for c in text.split(",") if c.strip())
    bad = [c for c in got if c not in CURVES]
    if bad or not got:
        raise SystemExit(f"--curves {text!r}: a comma-separated list of {', '.join(CURVES)}")
    return got


def subset_campaign(path, curves):
    """The campaign of ``path`` with only the zip rows whose ``curve`` is in ``curves`` (name <name>_<curves>)."""
    from silo_lmp.campaign.spec import campaign_from_dict
    from silo_lmp.scene.io import parse_scene_yaml, read_scene_text

    path = Path(path)
    data = parse_scene_yaml(read_scene_text(path, "campaign"), str(path), "campaign")
    z = data["sweep"]["zip"]
    keep = [i for i, c in enumerate(z["curve"]) if c in curves]
    if not keep:
        raise SystemExit(f"--curves {','.join(curves)}: {path} has no run of these curves")
    data["sweep"]["zip"] = {k: [v[i] for i in keep] for k, v in z.items()}
    data["name"] = f"{data.get('name', path.stem)}_{''.join(curves)}"
    return campaign_from_dict(data, source=f"{path} (curves {','.join(curves)})", base_dir=path.parent)


def merge_rows(old: list, new: list, curves) -> list:
    """The committed rows with those of ``curves`` replaced by ``new`` (in the old rows' curve order)."""
    order = list(dict.fromkeys([r["curve"] for r in old] + [r["curve"] for r in new]))
    by = {c: [r for r in (new if c in curves else old) if r["curve"] == c] for c in order}
    return [r for c in order for r in by[c]]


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


def _campaign_hole(path) -> float:
    from silo_lmp.campaign import load_campaign

    return load_campaign(path).scene.container.hole


def _blank(v):
    """None for a missing number (an empty CSV cell), the value otherwise."""
    return None if isinstance(v, float) and math.isnan(v) else v


def _extra(ap):
    ap.add_argument("--curves", help="comma-separated curves (g, t, r, e, p): run only these rows of the campaign "
                    "and replace their rows of the committed table (default: the whole campaign)")


def main(argv=None):
    args = parse_args(__doc__, "fig07_width.yaml", "runs/fig07_width", extra=_extra, argv=argv)
    curves_run = parse_curves(args.curves)
    out = Path(args.out)
    spec = None
    old_rows, old_res = [], {}
    if curves_run:
        spec = subset_campaign(args.campaign, curves_run)
        if args.runs == "runs/fig07_width":
            args.runs = f"runs/{spec.name}"
        old_rows = table_rows(out / "fig07_width.csv")
        old_res = json.loads((out / "fig07_width.json").read_text())
    wall = run(args, spec)
    rows = [r for r in runs_table(args.runs) if isinstance(r.get("flux"), float) and not math.isnan(r["flux"])]
    failed = not_done(args.runs)
    if curves_run:
        rows = merge_rows(old_rows, rows, curves_run)
        failed = [n for n in old_res.get("failed", []) if n.split("_")[0] not in curves_run] + failed
    for r in rows:
        r["error_method"] = error_method(r)
    curves: dict = {}
    unsteady = [r for r in rows if r["rel_error"] > MAX_REL_ERROR]
    for r in rows:
        if r["rel_error"] <= MAX_REL_ERROR:
            curves.setdefault(r["curve"], {})[r["width"]] = r
    hole = _num(rows[0].get("hole")) or _campaign_hole(args.campaign)   # the committed table has no hole column
    ax = get_axes(figsize=(6.0, 4.5))
    methods = {c: {error_method(r).split(" (")[0] for r in rows.values()} for c, rows in curves.items()}
    mixed = len(set().union(*methods.values())) > 1 if methods else False   # say which error each curve has
    for i, c in enumerate(("g", "r", "e", "p", "t")):
        if c not in curves:
            continue
        ws = sorted(curves[c])
        label = LABELS[c] + (f" (+- {'/'.join(sorted(methods[c]))})" if mixed else "")
        dx = (i - 2) * OFFSET   # curves side by side where they overlap
        ax.errorbar([w + dx for w in ws], [curves[c][w]["flux"] for w in ws], yerr=[err(curves[c][w]) for w in ws],
                    fmt="o-" if c != "t" else "s--", ms=4, capsize=2, color=f"C{i}", label=label)
        ax.annotate(c, (ws[-1], curves[c][ws[-1]]["flux"]), xytext=(4, 0), textcoords="offset points")
    note = []
    if unsteady:
        note.append("not steady (flux rising): " + ", ".join(f"{r['run']} ({r['flux']:.0f} +- {err(r):.0f})"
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
    save_figure(ax.figure, out / "fig07_width")
    write_csv(out / "fig07_width.csv", {k: [_blank(r.get(k)) for r in rows] for k in COLUMNS})
    res = {"checks": checks(curves, hole), "not_steady": [r["run"] for r in unsteady], "failed": failed}
    if curves_run:   # the whole campaign's wall time as committed, and that of the rerun curves
        key = ",".join(curves_run)
        before = old_res.get("rerun", {}).get(key, {})
        res.update(wall=old_res.get("wall"), driver_wall_s=old_res.get("driver_wall_s"),
                   rerun={**old_res.get("rerun", {}), key: {
                       "runs": [r["run"] for r in rows if r["curve"] in curves_run], "wall": campaign_wall(args.runs),
                       # a redraw (--no-run) keeps the driver time the run measured
                       "driver_wall_s": wall if wall is not None else before.get("driver_wall_s")}})
    else:
        res.update(wall=campaign_wall(args.runs), driver_wall_s=wall)
    write_json(out / "fig07_width.json", res)
    for c in sorted(curves):
        print(c, " ".join(f"W{w:g}: {curves[c][w]['flux']:.1f}+-{err(curves[c][w]):.1f}" for w in sorted(curves[c])))
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
