"""Figs. 5-6 of Hirshfeld, Radzyner & Rapaport (1997): triangular grains, flux and exit v_y against D/d.

    python reproduction/fig05_triangles.py [--runs DIR] [--paper-runs DIR2] [--no-run | --from-table]

Runs campaigns/fig05_triangles_paper.yaml (the paper's N = 7800 and protocol: ten blocks; folder DIR2)
and campaigns/fig05_triangles.yaml (the reduced-head checks N = 1000-3000 and the N = 7800 four-block
runs; folder DIR) through silo_lmp.campaign (resumable, one run at a time by default; every hole opens
from one settled pile per N; copying DIR's N = 7800 pile into DIR2/piles/ reuses it), then fits dN/dt = C (D - k d)^(3/2) over
D/d >= 5 (weighted by the block standard errors, and unweighted as the paper's "simple
least-squares fit"), the same law with the paper's k = 0.71, and exit v_y = A (D - k d)^(1/2) with
the flux's k (Fig. 6); d = 2.85 r_c (the circumscribed circle), D the clear gap between the base
disks, on the ten-block N = 7800 runs when they are there (else on the largest N of DIR). The other
N check the head; the four-block N = 7800 runs check the protocol (same pile, shorter flow). Writes docs/reproduction/fig05_06_triangles.png,
fig05_triangles.csv and .json. ``--from-table`` re-fits and redraws from the committed
fig05_triangles.csv instead (no runs; the csv is not rewritten, the wall times are kept from the
committed json). Fit errors: the headline (``FitResult.errors``) with every error in "uncertainty".
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import DOCS, campaign_wall, parse_args, run, runs_table, table_rows  # noqa: E402

from silo_lmp.analysis import fit_beverloo, fit_exit_velocity, fit_fixed_k  # noqa: E402
from silo_lmp.analysis.outputs import save_figure, write_csv, write_json  # noqa: E402
from silo_lmp.plotting._axes import get_axes  # noqa: E402

PAPER_K = 0.71
MIN_RATIO = 5.0
BOOT = 200


PAPER_CAMPAIGN = Path(__file__).resolve().parents[1] / "campaigns" / "fig05_triangles_paper.yaml"


def _paper_option(ap):
    ap.add_argument("--paper-runs", default="runs/fig05_triangles_paper",
                    help="campaign folder of the paper-size, ten-block runs (default runs/fig05_triangles_paper)")


def _finished(rows):
    return [r for r in rows if isinstance(r.get("flux"), float) and not math.isnan(r["flux"])]


def _label(r) -> str:
    """A run set's label: its N and number of blocks (the same N ran with four and ten blocks)."""
    return f"N = {r['n']:g}, {r['n_blocks']:g} blocks"


def _fit_dict(f):
    """A fit's numbers: params, headline errors, every error with its method, chi2/dof, p, warnings."""
    return {"params": f.params, "errors": f.errors, "chi2": f.chi2, "dof": f.dof,
            "chi2_per_dof": f.chi2 / f.dof if f.dof > 0 else None,
            "uncertainty": {k: u.to_dict() for k, u in f.uncertainty.items()},
            "p_value": f.p_value if math.isfinite(f.p_value) else None, "warnings": list(f.warnings)}


TABLE = "fig05_triangles.csv"


def main(argv=None):
    args = parse_args(__doc__, "fig05_triangles.yaml", "runs/fig05_triangles", extra=_paper_option, argv=argv,
                      from_table=True)
    if args.from_table:   # the committed table holds both campaigns' finished runs
        committed = json.loads((DOCS / "fig05_triangles.json").read_text())
        rows, paper_rows = _finished(table_rows(DOCS / TABLE)), []
        wall, wall_paper = committed.get("driver_wall_s"), committed.get("driver_wall_paper_s")
    else:
        wall = run(args)
        paper = argparse.Namespace(**{**vars(args), "runs": args.paper_runs, "campaign": PAPER_CAMPAIGN})
        wall_paper = run(paper)
        rows = _finished(runs_table(args.runs))
        paper_rows = _finished(runs_table(args.paper_runs)) if (Path(args.paper_runs) / "analysis" / "runs.csv").is_file() \
            else []
    rows = rows + paper_rows
    by_n: dict = {}
    for r in rows:
        by_n.setdefault(_label(r), []).append(r)
    # the main set: the largest N, most blocks, with at least 3 holes (the paper's size and protocol
    # when its campaign has finished); every other run checks the head or the protocol
    full = [k for k, rs in by_n.items() if len(rs) >= 3] or list(by_n)
    n_base = max(full, key=lambda k: (by_n[k][0]["n"], by_n[k][0]["n_blocks"], len(by_n[k])))
    main_rows = sorted(by_n[n_base], key=lambda r: r["hole"])
    d = main_rows[0]["grain_diameter"]
    D = np.array([r["hole"] for r in main_rows])
    fl, fe = np.array([r["flux"] for r in main_rows]), np.array([r["flux_sem"] for r in main_rows])
    vy, ve = np.array([r["vy"] for r in main_rows]), np.array([r["vy_sem"] for r in main_rows])
    w = fit_beverloo(D, fl, fe, d, MIN_RATIO, n_bootstrap=BOOT)
    uw = fit_beverloo(D, fl, None, d, MIN_RATIO, n_bootstrap=0) if (D / d >= MIN_RATIO - 1e-6).sum() >= 3 else None
    pk = fit_fixed_k(D, fl, fe, PAPER_K, d, MIN_RATIO)
    fits = {"flux_weighted": _fit_dict(w), "flux_paper_k": _fit_dict(pk),
            "vy_same_k": _fit_dict(fit_exit_velocity(D, vy, ve, w.params["k"], d, MIN_RATIO)),
            "vy_paper_k": _fit_dict(fit_exit_velocity(D, vy, ve, PAPER_K, d, MIN_RATIO)),
            "k_bootstrap": w.bootstrap.get("k")}
    if uw is not None:
        fits["flux_unweighted"] = _fit_dict(uw)
    try:
        fits["flux_free_exponent"] = _fit_dict(fit_beverloo(D, fl, fe, d, MIN_RATIO, exponent=None, n_bootstrap=0))
    except (ValueError, RuntimeError) as exc:
        fits["flux_free_exponent"] = {"error": str(exc)}
    vfit = fit_exit_velocity(D, vy, ve, w.params["k"], d, MIN_RATIO)
    # the reduction check: the same hole with a doubled N (head)
    check = []
    for r in sorted(rows, key=lambda r: (r["n"], r["n_blocks"], r["hole"])):
        if _label(r) != n_base:
            same = [m for m in main_rows if math.isclose(m["hole"], r["hole"])]
            if same:
                m = same[0]
                check.append({"D_over_d": r["hole"] / d, "n": [m["n"], r["n"]], "blocks": [m["n_blocks"], r["n_blocks"]],
                              "flux": [m["flux"], r["flux"]],
                              "flux_sem": [m["flux_sem"], r["flux_sem"]],
                              "z": (r["flux"] - m["flux"]) / math.hypot(m["flux_sem"], r["flux_sem"]),
                              "vy": [m["vy"], r["vy"]], "vy_sem": [m["vy_sem"], r["vy_sem"]]})
    fig_ax = get_axes(figsize=(10.0, 4.0))
    fig = fig_ax.figure
    fig.delaxes(fig_ax)
    a5, a6 = fig.subplots(1, 2)
    inc = w.included
    Dc = np.linspace(max(D.min(), w.params["k"] * d), D.max(), 200)
    for ax, y, e, fit, ylab, title in ((a5, fl, fe, w, "flux dN/dt (grains per unit time)", "Fig. 5: flux"),
                                       (a6, -vy, ve, vfit, "exit velocity -v_y (sigma per unit time)",
                                        "Fig. 6: exit v_y")):
        ax.errorbar(D[inc] / d, y[inc], yerr=e[inc], fmt="o", color="C0", capsize=2, label=f"{n_base} (fitted)")
        if (~inc).any():
            ax.errorbar(D[~inc] / d, y[~inc], yerr=e[~inc], fmt="o", mfc="none", color="C0", capsize=2,
                        label="D/d < 5 (not fitted)")
        sign = 1.0 if fit is w else -1.0
        ax.plot(Dc / d, sign * fit.predict(Dc), "C1-",
                label=(f"C (D - k d)^3/2, k = {w.params['k']:.2f} +- {w.errors['k']:.2f} "
                       f"({w.uncertainty['k'].method_of_headline}; chi2/dof {w.chi2_dof:.1f})" if fit is w
                       else f"A (D - k d)^1/2, same k"))
        pfit = pk if fit is w else fit_exit_velocity(D, vy, ve, PAPER_K, d, MIN_RATIO)
        Dp = np.linspace(max(D.min(), PAPER_K * d), D.max(), 200)
        ax.plot(Dp / d, sign * pfit.predict(Dp), "C2--", label=f"paper's k = {PAPER_K} (C or A fitted)")
        for j, n in enumerate(sorted((k for k in by_n if k != n_base), key=lambda k: (by_n[k][0]["n"], k))):
            rs = sorted(by_n[n], key=lambda r: r["hole"])
            xs = [r["hole"] / d + 0.08 * (j + 1) for r in rs]
            ys = [r["flux"] if fit is w else -r["vy"] for r in rs]
            es = [r["flux_sem"] if fit is w else r["vy_sem"] for r in rs]
            ax.errorbar(xs, ys, yerr=es, fmt="^" if len(rs) == 1 else "s", mfc="none", color=f"C{3 + j}", capsize=2,
                        label=f"{n} (head x {rs[0]['n'] / main_rows[0]['n']:.2g})")
        ax.set_xlabel("hole size D / d (d = 2.85 r_c)")
        ax.set_ylabel(ylab)
        ax.set_title(title, fontsize="medium")
        ax.legend(fontsize="x-small")
    out = Path(args.out)
    save_figure(fig, out / "fig05_06_triangles")
    cols = ("run", "n", "hole", "grain_diameter", "width", "flux", "flux_sem", "n_blocks", "vy", "vy_sem", "abs_vx",
            "abs_vx_sem", "settle_steps", "flow_steps", "wall_time_s")
    tab = {k: [r.get(k) for r in rows] for k in cols}
    tab["D_over_d"] = [r["hole"] / d for r in rows]
    if not args.from_table:
        write_csv(out / TABLE, tab)
    res = {"d": d, "min_ratio": MIN_RATIO, "fits": fits, "head_check": check, "k_centre_definition":
           w.params["k"] + 2 ** (1 / 6) / d,
           "main_set": n_base, "wall": committed["wall"] if args.from_table else campaign_wall(args.runs),
           "driver_wall_s": wall}
    if args.from_table:
        res.update({k: committed[k] for k in ("wall_paper", "driver_wall_paper_s") if k in committed})
    elif paper_rows:
        res.update(wall_paper=campaign_wall(args.paper_runs), driver_wall_paper_s=wall_paper)
    write_json(out / "fig05_triangles.json", res)
    for r in rows:
        print(f"{r['run']}: D/d = {r['hole'] / d:.2f}, flux = {r['flux']:.2f} +- {r['flux_sem']:.2f}, "
              f"v_y = {r['vy']:.3f} +- {r['vy_sem']:.3f}, blocks {r['n_blocks']:g}")
    print(json.dumps(res, indent=1, default=str))


if __name__ == "__main__":
    main()
