"""Re-fit every committed per-run table with the package's fits and their honest errors (issue 20).

    python reproduction/refit_tables.py [--check]

The campaigns' run folders are not committed; their per-run tables are (docs/reproduction/*.csv,
docs/validation/*/runs.csv; the friction tables are re-fitted by ``experiments/friction_experiments.py
<experiment> --from-table``, Figs. 5-6 and 8 by ``reproduction/fig05_triangles.py --from-table`` and
``reproduction/fig08_head.py --from-table``, which also redraw their figures; the Figs. 5-6 records
here add the head-check sets and the distance of k from the paper's). This script re-fits those tables with the
package's fit functions (``silo_lmp.analysis.beverloo``, ``.head``, ``.janssen``), whose
``FitResult.uncertainty`` gives per parameter the formal error, the error scaled by
sqrt(chi2/dof), the jackknife over the fitted points (holes, heads, depths), for the Beverloo
family the spread over fit ranges, and the headline (the largest) with its method; plus chi2/dof,
the p-value and the warnings. It writes ``docs/reproduction/refits.json`` (one record per fit),
the numbers the verdicts of docs/reproduction.md, docs/validation.md and the README are stated on. ``--check`` recomputes and compares with the committed file instead of
writing it (exit status 1 on a difference; tests/test_refit_tables.py does the same).

**The per-run errors in these tables are the old block standard errors** (standard error over the
blocks of each run), which the replica checks found 1.1-1.2 x too small at small size
(docs/statistics.md). The formal fit errors and chi2/dof scale with them (chi2 by 1/1.2^2 to
1/1.1^2 if they were right); the jackknife and range spreads do not depend on the per-run error
scale, and the scaled error depends on it only through the weights.
Units: lengths in d (disks: d = r_c; triangles: the table's grain_diameter), flux in grains per
time unit, velocities in length per time unit.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DOCS = REPO / "docs"
OUT = DOCS / "reproduction" / "refits.json"
#: the lower cuts of the Fig. 2 range scan (D/d)
FIG2_LOWER_CUTS = (5, 6, 7, 8, 9, 10)
#: the paper's k for triangles (Fig. 5)
PAPER_K_TRIANGLES = 0.71
#: relative tolerance of --check (the fits are deterministic; this absorbs BLAS/platform rounding)
CHECK_RTOL = 1e-6


def _rows(path: Path) -> list[dict]:
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def _col(rows, name) -> np.ndarray:
    return np.array([float(r[name]) for r in rows])


def _num(x):
    """JSON-safe float (NaN/inf -> None)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def record(fit, source: str, note: str = "") -> dict:
    """The numbers of one FitResult: params, every error of every fitted parameter, chi2/dof, p, warnings."""
    unc = {nm: {k: _num(v) if not isinstance(v, str) else v for k, v in u.to_dict().items()}
           for nm, u in fit.uncertainty.items()}
    return {"source": source, "note": note, "model": fit.model,
            "params": {k: _num(v) for k, v in fit.params.items()},
            "uncertainty": unc, "chi2": _num(fit.chi2), "dof": int(fit.dof), "chi2_dof": _num(fit.chi2_dof),
            "p_value": _num(fit.p_value), "warnings": list(fit.warnings), "n_points": int(np.sum(fit.included))}


def janssen_record(fit, source: str, note: str = "") -> dict:
    unc = {nm: {k: _num(v) if not isinstance(v, str) else v for k, v in u.to_dict().items()}
           for nm, u in fit.uncertainty.items()}
    return {"source": source, "note": note, "model": "janssen",
            "params": {"lam": _num(fit.lam), "p_inf": _num(fit.p_inf), "slope": _num(fit.slope)},
            "uncertainty": unc, "chi2_dof": _num(fit.chi2_dof), "p_value": _num(fit.p_value),
            "warnings": list(fit.warnings), "n_points": fit.n, "h_min": fit.h_min, "h_max": fit.h_max,
            "saturated": bool(fit.saturated)}


def beverloo_set(D, y, e, d, min_ratio, source, vy=None, vy_e=None, free=True, note=""):
    """3/2 law (+ free exponent, + same-k exit v_y) records of one hole set."""
    from silo_lmp.analysis.beverloo import fit_beverloo, fit_exit_velocity

    out = {}
    f = fit_beverloo(D, y, e, d=d, min_ratio=min_ratio, n_bootstrap=0)
    out["flux_3_2"] = record(f, source, note)
    if free:
        out["flux_free_exponent"] = record(fit_beverloo(D, y, e, d=d, min_ratio=min_ratio, exponent=None,
                                                        n_bootstrap=0), source, note)
    if vy is not None:
        out["vy_same_k"] = record(fit_exit_velocity(D, vy, vy_e, k=f.params["k"], d=d, min_ratio=min_ratio),
                                  source, note + f" (k = {f.params['k']:.4f} from flux_3_2)")
    return out


def _fig02_fits(D, d, y, e, vy, vye, vx, vxe, src: str, note: str) -> dict:
    """Figs. 2-4 fits of one table: 3/2 law, free exponent, same-k v_y, |v_x| line, the lower-cut scan."""
    from silo_lmp.analysis.beverloo import fit_beverloo, fit_linear

    out = beverloo_set(D, y, e, d, 6, src, vy, vye, note=f"D/d >= 6, {note}")
    out["abs_vx_line"] = record(fit_linear(D, vx, vxe, d=d, min_ratio=6), src, "D/d >= 6")
    scan = []
    for cut in FIG2_LOWER_CUTS:
        f = fit_beverloo(D, y, e, d=d, min_ratio=cut, n_bootstrap=0)
        g = fit_beverloo(D, y, e, d=d, min_ratio=cut, exponent=None, n_bootstrap=0)
        scan.append({"min_ratio": cut, "k": f.params["k"], "k_formal": f.uncertainty["k"].formal,
                     "k_headline": f.errors["k"], "chi2_dof": f.chi2_dof, "p_value": f.p_value,
                     "beta_free": g.params["beta"], "beta_formal": g.uncertainty["beta"].formal,
                     "beta_headline": g.errors["beta"], "beta_chi2_dof": g.chi2_dof})
    out["lower_cut_scan"] = scan
    ks = [s["k"] for s in scan]
    out["lower_cut_scan_k_half_spread"] = 0.5 * (max(ks) - min(ks))
    fb = out["flux_free_exponent"]
    b, bu = fb["params"]["beta"], fb["uncertainty"]["beta"]
    out["free_exponent_sigma_above_3_2"] = {"headline": (b - 1.5) / bu["headline"], "formal": (b - 1.5) / bu["formal"]}
    return out


def fig02_04() -> dict:
    src = "docs/reproduction/fig02_04_runs.csv"
    r = _rows(DOCS / "reproduction" / "fig02_04_runs.csv")
    return _fig02_fits(_col(r, "hole"), float(r[0]["d"]), _col(r, "flux"), _col(r, "flux_sem"), _col(r, "vy"),
                       _col(r, "vy_sem"), _col(r, "abs_vx"), _col(r, "abs_vx_sem"), src, "weighted by block SEMs")


def fig02_04_series_errors() -> dict | None:
    """The same fits weighted by the package's series errors of the rerun campaign
    (fig02_04_run_errors.csv, written by reproduction/fig02_04_beverloo.py), if that table is there;
    plus the ratio series error / block SEM and the rerun's flux against the committed table's."""
    path = DOCS / "reproduction" / "fig02_04_run_errors.csv"
    if not path.is_file():
        return None
    src = "docs/reproduction/fig02_04_run_errors.csv"
    r = sorted(_rows(path), key=lambda x: float(x["hole"]))
    D = _col(r, "hole")
    out = _fig02_fits(D, float(r[0]["d"]), _col(r, "flux"), _col(r, "flux_error"), _col(r, "vy"), _col(r, "vy_error"),
                      _col(r, "abs_vx"), _col(r, "abs_vx_error"), src, "weighted by the series errors")
    ratio = {q: (_col(r, f"{q}_error") / _col(r, f"{q}_block_sem")).tolist() for q in ("flux", "vy", "abs_vx")}
    out["error_over_block_sem"] = {q: {"median": float(np.median(v)), "min": float(min(v)), "max": float(max(v))}
                                   for q, v in ratio.items()}
    out["unreliable"] = [x["run"] for x in r if "False" in (x["flux_reliable"], x["vy_reliable"], x["abs_vx_reliable"])]
    old = {float(x["hole"]): float(x["flux"]) for x in _rows(DOCS / "reproduction" / "fig02_04_runs.csv")}
    out["flux_minus_committed_max_abs"] = float(max(abs(float(x["flux"]) - old[float(x["hole"])]) for x in r
                                                    if float(x["hole"]) in old))
    return out


def fig03_open_point() -> dict:
    from silo_lmp.analysis.beverloo import fit_beverloo, fit_exit_velocity

    src = "docs/reproduction/fig03_outflow_velocity.csv"
    r = _rows(DOCS / "reproduction" / "fig03_outflow_velocity.csv")
    D = _col(r, "D_over_d")
    f = fit_beverloo(D, _col(r, "flux"), _col(r, "flux_sem"), d=1.0, min_ratio=6, n_bootstrap=0)
    out = {"flux_3_2": record(f, src, "D/d = 6..18, the Fig. 2 realisation's pile and seed")}
    for avg in ("crossing", "residence_slab", "residence_region", "continuity_D", "continuity_D_kd"):
        out[f"{avg}_same_k"] = record(fit_exit_velocity(D, _col(r, avg), _col(r, avg + "_sem"), k=f.params["k"],
                                                        d=1.0, min_ratio=6), src, f"k = {f.params['k']:.4f}")
    return out


def fig05_06() -> dict:
    from silo_lmp.analysis.beverloo import fit_fixed_k

    src = "docs/reproduction/fig05_triangles.csv"
    rows = _rows(DOCS / "reproduction" / "fig05_triangles.csv")
    out = {}
    for n, blocks, key in ((7800, 10, "N7800_ten_blocks"), (7800, 4, "N7800_four_blocks"), (3000, 4, "N3000_four_blocks")):
        r = [x for x in rows if float(x["n"]) == n and float(x["n_blocks"]) == blocks]
        r.sort(key=lambda x: float(x["hole"]))
        D, d = _col(r, "hole"), float(r[0]["grain_diameter"])
        y, e = _col(r, "flux"), _col(r, "flux_sem")
        s = beverloo_set(D, y, e, d, 5, src, _col(r, "vy"), _col(r, "vy_sem"), free=False,
                         note=f"N = {n}, {blocks} blocks, D/d >= 5")
        s["flux_paper_k"] = record(fit_fixed_k(D, y, e, k=PAPER_K_TRIANGLES, d=d, min_ratio=5), src,
                                   f"k fixed at the paper's {PAPER_K_TRIANGLES}")
        k, ku = s["flux_3_2"]["params"]["k"], s["flux_3_2"]["uncertainty"]["k"]
        s["paper_k_sigma"] = {"headline": (k - PAPER_K_TRIANGLES) / ku["headline"],
                              "formal": (k - PAPER_K_TRIANGLES) / ku["formal"]}
        out[key] = s
    return out


def fig16_17() -> dict:
    """The single-pass collapse (Fig. 16): the early mean scaled flux of each hole (from the committed
    fig16_single_pass.json) with its counting error, and chi2/dof of one common value across holes, for
    the paper's D^(3/2) scaling and for (D - k d)^(3/2). The counting error is Poisson, 1/sqrt(exits) of the
    early exits (the bins of docs/reproduction/fig16_single_pass.csv up to each measure's early scaled
    time; one pass per hole, no replicas), so it is an estimate of the noise, not a replica spread. The
    common value is ``analysis.beverloo.fit_constant`` (``fit``: its formal, scaled and jackknife-over-holes
    errors, the headline, chi2/dof, p and the warning, as every fit)."""
    from scipy.stats import chi2 as chi2_dist

    from silo_lmp.analysis.beverloo import fit_constant

    js = json.loads((DOCS / "reproduction" / "fig16_single_pass.json").read_text())
    rows = _rows(DOCS / "reproduction" / "fig16_single_pass.csv")
    out = {}
    for key, shift in (("collapse", 0.0), ("collapse_with_annulus_k2.16", 2.16)):
        c = js[key]
        t_stop = c["early_scaled_time"]
        holes, vals, errs = [], [], []
        for h_key, val in c["early_scaled_flux_by_hole"].items():
            D = float(h_key) + shift            # the annulus record is keyed by D - k d
            eff = D - shift
            t_lim = t_stop / eff ** 1.5
            n_early = sum(float(r["count"]) for r in rows if float(r["D"]) == D and float(r["time"]) <= t_lim)
            holes.append(D)
            vals.append(val)
            errs.append(val / math.sqrt(n_early))
        rec = {"holes": holes, "early_scaled_flux": vals, "counting_error": errs}
        for label, sel in (("all_holes", lambda D: True), ("D_6_to_20", lambda D: D <= 20)):
            m = np.array([sel(D) for D in holes])
            v, e = np.array(vals)[m], np.array(errs)[m]
            w = 1 / e**2
            mean = float(np.sum(w * v) / np.sum(w))
            chi2 = float(np.sum(w * (v - mean) ** 2))
            dof = int(m.sum() - 1)
            fit = fit_constant(np.array(holes)[m], v, e)
            assert math.isclose(fit.params["c"], mean, rel_tol=1e-12)     # the same weighted mean
            rec[label] = {"mean": mean, "relative_sd": float(np.std(v, ddof=1) / np.mean(v)),
                          "median_relative_counting_error": float(np.median(e / v)), "chi2_dof": chi2 / dof,
                          "p_value": float(chi2_dist.sf(chi2, dof)),
                          "fit": record(fit, "docs/reproduction/fig16_single_pass.json",
                                        f"one common early scaled flux over the holes ({label}), weighted by the "
                                        "counting errors")}
        out[key] = rec
    return out


def validation() -> dict:
    out = {}
    for key, path in (("A_W50sigma", "docs/validation/runs.csv"), ("B_W50d", "docs/validation/W50d/runs.csv"),
                      ("C_default", "docs/validation/rc/runs.csv")):
        r = _rows(REPO / path)
        D, d = _col(r, "hole_gap"), float(r[0]["d"])
        s = beverloo_set(D, _col(r, "flux"), _col(r, "flux_sem"), d, 6, path, _col(r, "vy"), _col(r, "vy_sem"),
                         note="D/d >= 6, weighted by block SEMs")
        from silo_lmp.analysis.beverloo import fit_beverloo
        s["flux_3_2_min_ratio_8"] = record(fit_beverloo(D, _col(r, "flux"), _col(r, "flux_sem"), d=d, min_ratio=8,
                                                        n_bootstrap=0), path, "D/d >= 8")
        out[key] = s
    return out


def compute() -> dict:
    return {"what": "re-fits of the committed per-run tables (reproduction/refit_tables.py); per-run errors are "
                    "the tables' block standard errors (1.1-1.2 x small at small size: docs/statistics.md)",
            "fig02_04": fig02_04(), "fig02_04_series_errors": fig02_04_series_errors(),
            "fig03_open_point": fig03_open_point(), "fig05_06": fig05_06(),
            "fig16_17": fig16_17(), "validation": validation()}


def _diff(a, b, path="") -> list[str]:
    if isinstance(a, dict) and isinstance(b, dict):
        if a.keys() != b.keys():
            return [f"{path}: keys {sorted(set(a) ^ set(b))}"]
        return [m for k in a for m in _diff(a[k], b[k], f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list):
        if len(a) != len(b):
            return [f"{path}: length {len(a)} != {len(b)}"]
        return [m for i, (x, y) in enumerate(zip(a, b)) for m in _diff(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool):
        return [] if math.isclose(a, b, rel_tol=CHECK_RTOL, abs_tol=1e-12) else [f"{path}: {a} != {b}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def differences(committed: dict, fresh: dict) -> list[str]:
    """Where the fresh re-fit differs from the committed JSON (empty: the same within CHECK_RTOL)."""
    return _diff(json.loads(json.dumps(fresh)), committed)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare with the committed refits.json, write nothing")
    a = ap.parse_args(argv)
    res = compute()
    if a.check:
        diff = differences(json.loads(OUT.read_text()), res)
        for m in diff[:20]:
            print("refit_tables:", m, file=sys.stderr)
        return 1 if diff else 0
    OUT.write_text(json.dumps(res, indent=1) + "\n")
    f = res["fig02_04"]["flux_3_2"]
    u = f["uncertainty"]["k"]
    print(f"Fig. 2: k = {f['params']['k']:.3f} +- {u['headline']:.3f} ({u['method_of_headline']}; formal "
          f"{u['formal']:.3f}), chi2/dof {f['chi2_dof']:.2f}, p = {f['p_value']:.2g}; wrote {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
