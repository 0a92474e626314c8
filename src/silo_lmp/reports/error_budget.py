"""The error budget of a set of measured runs, written: error_budget.csv/json, error_curves.csv,
fit_vs_wall.csv and their figures (the numbers: ``analysis.error_budget``)."""

from __future__ import annotations

import numpy as np

from ..analysis.error_budget import TARGETS, error_curve, prefix_fits, run_budget, set_totals
from ..analysis.outputs import save_figure, write_csv, write_json


def _write_curves(measured, out_dir, figures: bool) -> None:
    """error_curves.csv (+ error_vs_wall figure): every run's relative error against wall time."""
    curves = {m.name: c for m in measured if m.flux is not None for c in [error_curve(m)] if c is not None}
    if not curves:
        return
    names, w, r, t = [], [], [], []
    for n, (ws, rs, ts) in curves.items():
        names += [n] * ws.size
        w += ws.tolist()
        r += rs.tolist()
        t += ts.tolist()
    write_csv(out_dir / "error_curves.csv", {"run": np.array(names, dtype=object), "run_time": np.array(t),
                                             "wall_s": np.array(w), "rel_error": np.array(r)})
    if figures:
        from ..plotting.campaign import plot_error_vs_wall

        ax = plot_error_vs_wall({n: (c[0], c[1]) for n, c in curves.items()}, TARGETS)
        save_figure(ax.figure, out_dir / "error_vs_wall")


def _write_fit_vs_wall(fits: list[dict], out_dir, figures: bool) -> None:
    """fit_vs_wall.csv (+ fit_error_vs_wall figure): the Beverloo k and C errors against the set's wall time."""
    good = [f for f in fits if "k_err" in f]
    if not good:
        return
    write_csv(out_dir / "fit_vs_wall.csv", {k: np.array([f[k] for f in good])
                                            for k in ("fraction", "wall_s", "k", "k_err", "C", "C_err", "k_formal", "C_formal",
                                                      "k_method", "chi2_dof", "p_value", "blocks_min", "blocks_max",
                                                      "n_unreliable")})
    if figures:
        from ..plotting.campaign import plot_fit_error_vs_wall

        ax = plot_fit_error_vs_wall([f["wall_s"] for f in good], {"k": [f["k_err"] for f in good],
                                                                  "C / C": [f["C_rel_err"] for f in good]})
        save_figure(ax.figure, out_dir / "fit_error_vs_wall")


def error_budget(measured, out_dir, beverloo=None, d: float | None = None, pile_wall_s: float = 0.0,
                 figures: bool = True) -> dict:
    """Write error_budget.csv/json, error_curves.csv (+ figure) and, with a Beverloo section,
    fit_vs_wall.csv (+ figure) into ``out_dir``; return the summary."""
    rows = [b for b in (run_budget(m) for m in measured) if b is not None]
    res: dict = {"targets": list(TARGETS), "runs": rows}
    if not rows:
        res["note"] = "no run with a steady flux and an error curve"
        write_json(out_dir / "error_budget.json", res)
        return res
    cols = {k: [r.get(k) for r in rows] for k in rows[0]}
    write_csv(out_dir / "error_budget.csv", {k: np.array([np.nan if v is None else v for v in vals], dtype=object)
                                              for k, vals in cols.items()})
    res["set_total_wall_s"] = set_totals(rows)
    res["set_total_wall_s_measured"] = float(sum(m.summary.wall_time_s or 0.0 for m in measured)) + pile_wall_s
    _write_curves(measured, out_dir, figures)
    if beverloo is not None and d is not None:
        res["fit_vs_wall"] = prefix_fits(measured, d, beverloo.min_ratio, beverloo.prefixes, pile_wall_s)
        _write_fit_vs_wall(res["fit_vs_wall"], out_dir, figures)
    write_json(out_dir / "error_budget.json", res)
    return res
