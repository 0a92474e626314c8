"""The static-friction experiments of docs/friction.md (beyond the paper), one command each:

    python experiments/friction_experiments.py janssen  --out runs/friction/janssen
    python experiments/friction_experiments.py clogging --out runs/friction/clogging
    python experiments/friction_experiments.py flux     --out runs/friction/flux
    python experiments/friction_experiments.py clogging_control --out runs/friction/clogging0

Each runs its committed campaign (campaigns/friction_<name>.yaml; resumable: rerunning skips the
finished runs; ``--workers`` Dask workers, default 1), then its analysis, and writes the small
results table ``docs/friction/<name>.json`` and the figures ``docs/friction/<name>*.png``
(``--figures DIR`` elsewhere; ``--analyze-only`` re-analyzes finished runs; ``janssen --from-table``
re-fits the profiles of the committed janssen.json and redraws its figures, no runs needed; the same
for clogging's mean-size fit and flux's Beverloo fits). Run it under ``nice``
on a shared machine. Units: the disks' reduced units (r_c = d = 1, m = 1, epsilon = 1, g = 10).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "docs" / "friction"

#: Janssen: depth strips (d), and the fitted depth range: below the top layer, above the base row
#: (whose disks are not side-wall disks; the lowest 3 d feel the corner of base and wall)
JANSSEN_DY = 2.0
JANSSEN_H_MIN = 2.0
JANSSEN_BOTTOM = 3.0
#: clogging: the times (time units) of "the probability of a jam within T"
JAM_TIMES = (1.0, 5.0, 20.0)
#: Beverloo fit over D/d >= this, as in the paper (Sec. IV A)
BEVERLOO_MIN_RATIO = 6.0


def _write_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=1, default=float) + "\n")
    os.replace(tmp, path)


def campaign(name: str, out: Path, workers: int, analyze_only: bool) -> dict:
    """Run (or only read) campaign friction_<name>; returns its index."""
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import run_campaign

    if not analyze_only:
        spec = load_campaign(ROOT / "campaigns" / f"friction_{name}.yaml")
        run_campaign(spec, out, workers=workers, analysis=False, progress=True)
    from silo_lmp.run_folder.campaign import CampaignFolder

    index = CampaignFolder(out).read_index()
    failed = [r.name for r in index.runs if r.status != "done"]
    if failed:
        print(f"{name}: runs not done (left out): {', '.join(failed)}", file=sys.stderr)
    return index


def done(index):
    """(index entry, RunFolder) of every finished run of a ``CampaignIndex``."""
    from silo_lmp.run_folder import RunFolder

    for r in index.done_runs():
        yield r, RunFolder(r.folder)


def _scene(run):
    """The normalised scene of a run folder's scene.yaml."""
    from silo_lmp.scene import load_scene

    return load_scene(run.scene_file)


def _mean_sem(values):
    v = np.asarray(values, float)
    return float(v.mean()), (float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else float("nan"))


# ---------------------------------------------------------------------------------------- Janssen
def janssen(index: dict, figures: Path) -> dict:
    from silo_lmp.analysis.janssen import fit_janssen, hydrostatic_slope, janssen as jprofile, read_last_frame
    from silo_lmp.analysis.janssen import side_wall_profile
    from silo_lmp.analysis.wall_forces import wall_force_balance

    groups = defaultdict(list)
    for _, run in done(index):
        s, geo = _scene(run), run.geometry
        step_g, grains = read_last_frame(run.dump_file)
        step_w, walls = read_last_frame(run.wall_forces_file)
        if step_g != step_w:
            raise ValueError(f"{run.path}: last grain frame at step {step_g}, walls at {step_w}")
        prof = side_wall_profile(grains, walls, geo, dy=JANSSEN_DY)
        bal = wall_force_balance(walls, geo, s.grains.n)
        height = prof.y_surface - geo.base_y
        groups[(s.container.width, s.grains.friction_kt)].append(
            {"seed": s.seed, "depth": prof.depth, "p": prof.p, "height": height, "side_fraction": bal["side_fraction"],
             "load_over_weight": bal["load_over_weight"], "rho": s.grains.n * geo.mass / (s.container.width * height), "g": geo.gravity,
             "settle_steps": run.summary.steps.settle})
    rows = []
    for (w, kt), runs in sorted(groups.items(), key=lambda kv: (kv[0][1] is not None, kv[0][0])):
        n = min(r["p"].size for r in runs)
        depth = runs[0]["depth"][:n]
        ps = np.array([r["p"][:n] for r in runs])
        p, sem = ps.mean(axis=0), (ps.std(axis=0, ddof=1) / math.sqrt(len(runs)) if len(runs) > 1 else None)
        h_max = min(r["height"] for r in runs) - JANSSEN_BOTTOM
        if sem is not None:
            sem = np.maximum(sem, 0.05 * np.nanmean(np.abs(p)))   # floor: strips where the seeds happen to agree
        fit = fit_janssen(depth, p, sigma=sem, h_min=JANSSEN_H_MIN, h_max=h_max)
        a, da = hydrostatic_slope(depth, p, JANSSEN_H_MIN, h_max)
        rho, _ = _mean_sem([r["rho"] for r in runs])
        grav = runs[0]["g"]
        per_seed = [fit_janssen(r["depth"], r["p"], h_min=JANSSEN_H_MIN, h_max=h_max) for r in runs]
        side, side_err = _mean_sem([r["side_fraction"] for r in runs])
        load, _ = _mean_sem([r["load_over_weight"] for r in runs])
        rows.append({"W": w, "friction_kt": kt, "seeds": len(runs), "fit": fit.to_dict(),
                     "lambda_over_W": fit.lam / w, "hydrostatic_slope": a, "hydrostatic_slope_err": da,
                     "rho_g": rho * grav, "K_top": fit.slope / (rho * grav),
                     "side_wall_load_fraction": side, "side_wall_load_fraction_err": side_err, "wall_load_over_weight": load,
                     "lambda_per_seed": [f.lam for f in per_seed], "p_inf_per_seed": [f.p_inf for f in per_seed],
                     "settle_steps": [r["settle_steps"] for r in runs],
                     "profile": {"depth": depth.tolist(), "p": p.tolist(),
                                 "sem": None if sem is None else sem.tolist()}})
    result = {"experiment": "janssen", "dy": JANSSEN_DY, "h_min": JANSSEN_H_MIN, "rows": rows}
    _janssen_figures(rows, figures, jprofile)
    return result


def janssen_from_table(figures: Path) -> dict:
    """Re-fit every profile of the committed ``figures/janssen.json`` (its averaged p(h) and errors, the same
    depth range) with ``fit_janssen`` (headline errors: docs/statistics.md) and redraw the figures; the
    per-seed and wall-force numbers are kept (they need the run folders)."""
    from silo_lmp.analysis.janssen import fit_janssen, janssen as jprofile

    res = json.loads((figures / "janssen.json").read_text())
    for row in res["rows"]:
        pr = row["profile"]
        fit = fit_janssen(pr["depth"], pr["p"], sigma=pr["sem"], h_min=res["h_min"], h_max=row["fit"]["h_max"])
        row.update(fit=fit.to_dict(), lambda_over_W=fit.lam / row["W"], K_top=fit.slope / row["rho_g"])
    res.pop("campaign", None)
    _janssen_figures(res["rows"], figures, jprofile)
    return res


def _janssen_figures(rows, figures: Path, jprofile) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4.2), sharey=True)
    for ax, kt in zip(axes, (None, "on")):
        sel = [r for r in rows if (r["friction_kt"] is None) == (kt is None)]
        for r in sel:
            pr = r["profile"]
            h = np.array(pr["depth"])
            line = ax.errorbar(h, pr["p"], yerr=pr["sem"], fmt="o", ms=3, label=f"W = {r['W']:g}")
            f = r["fit"]
            hh = np.linspace(0, h.max(), 200)
            ax.plot(hh, jprofile(hh, f["p_inf"], f["lam"]), "-", color=line[0].get_color(), lw=1)
        ax.set_xlabel("depth h (d)")
        ax.set_title("paper's model (no static friction)" if kt is None
                     else f"static friction k_t = {sel[0]['friction_kt']:g}" if sel else "static friction")
        ax.legend(fontsize=8)
    axes[0].set_ylabel("side-wall pressure (force / length)")
    fig.tight_layout()
    fig.savefig(figures / "janssen_profiles.png", dpi=120)
    plt.close(fig)

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for kt, mk in ((None, "s"), ("on", "o")):
        sel = [r for r in rows if (r["friction_kt"] is None) == (kt is None)]
        if not sel:
            continue
        lab = "no static friction" if kt is None else "static friction"
        sat = [r for r in sel if r["fit"]["saturated"]]
        bound = [r for r in sel if not r["fit"]["saturated"]]
        line = axes[0].errorbar([r["W"] for r in sat], [r["fit"]["lam"] for r in sat],
                                yerr=[r["fit"]["lam_err"] for r in sat], fmt=mk, label=lab)
        color = line[0].get_color()
        # not saturated: lambda beyond SATURATION_DEPTHS h_max, drawn as a lower bound
        axes[0].plot([r["W"] for r in bound], [3.0 * r["fit"]["h_max"] for r in bound], "^", color=color,
                     mfc="none", label=f"{lab}: lambda > 3 h_max (linear)")
        axes[1].errorbar([r["W"] for r in sat], [r["fit"]["p_inf"] for r in sat],
                         yerr=[r["fit"]["p_inf_err"] for r in sat], fmt=mk, color=color, label=lab)
        axes[1].plot([r["W"] for r in sel], [r["hydrostatic_slope"] * r["fit"]["h_max"] for r in sel], ":",
                     color=color, label=f"{lab}: linear fit at h_max (hydrostatic reference)")
    axes[0].set_yscale("log")
    axes[1].legend(fontsize=7)
    _finish(fig, axes[:2], ("W (d)", "W (d)"), ("lambda (d)", "p_inf (force / length)"), figures / "janssen_fits.png")


def _finish(fig, axes, xlabels, ylabels, path: Path) -> None:
    """Label the axes (a legend on the first), lay out, save at the figures' 120 dpi, close."""
    import matplotlib.pyplot as plt

    for ax, xl, yl in zip(axes, xlabels, ylabels):
        ax.set_xlabel(xl)
        ax.set_ylabel(yl)
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------- clogging
def clogging(index: dict, figures: Path, figure: str | None = "clogging.png") -> dict:
    from silo_lmp.analysis.clogging import ccdf, exponential_tail, intervals_from_run, jam_probability, mean_size

    rows, dists = [], {}
    for _, run in done(index):
        s = _scene(run)
        iv = intervals_from_run(run.path)
        sizes = iv.avalanche_sizes
        started = iv.size > 0
        started[0] = True          # the hole opening always starts a flow
        t, j = iv.time_to_jam[started], iv.jammed[started]
        tail1 = exponential_tail(sizes, 1)
        med = int(np.median(sizes)) if sizes.size else 1
        tail_m = exponential_tail(sizes, max(1, med))
        flowing = float(np.sum(t))
        ms = mean_size(iv)
        rows.append({"D": s.container.hole, "W": s.container.width, "N": s.grains.n,
                     "friction_kt": s.grains.friction_kt, "flow_time": (run.summary.steps.final
                                                                       - run.summary.steps.hole_opened) * s.dt,
                     "kicks": len(iv) - 1, "failed_kicks": iv.failed_kicks, "jams": int(np.sum(iv.jammed)),
                     "avalanches": int(sizes.size), "exits": int(iv.size.sum()),
                     "mean_size": ms.mean, "mean_size_err": ms.err, "mean_size_lower_95": ms.lower_95,
                     "mean_size_completed": tail1.mean, "mean_size_completed_err": tail1.mean_err,
                     "tail_s0": tail1.s0, "tail_s0_err": tail1.s0_err,
                     "tail_from_median": {"s_min": tail_m.s_min, "s0": tail_m.s0, "s0_err": tail_m.s0_err,
                                          "n": tail_m.n},
                     "mean_time_to_jam": float(np.mean(iv.time_to_jam[iv.jammed & (iv.size > 0)]))
                     if np.any(iv.jammed & (iv.size > 0)) else None,
                     "flux_while_flowing": float(iv.size.sum() / flowing) if flowing > 0 else None,
                     "p_jam_within": {f"{T:g}": jam_probability(t, j, T) for T in JAM_TIMES},
                     "ended": run.summary.flow.state})
        dists[s.container.hole] = ccdf(sizes) if sizes.size else (np.array([]), np.array([]))
    rows.sort(key=lambda r: r["D"])
    fit = mean_size_fit(rows)
    if figure:
        _clogging_figures(rows, dists, fit, figures / figure)
    return {"experiment": "clogging", "jam_times": list(JAM_TIMES), "rows": rows, "mean_size_fit": fit}


def _fit_record(f, **extra) -> dict:
    """A FitResult's numbers: params, headline errors, every error with its method, chi2/dof, p, warnings."""
    return {"params": f.params, "errors": f.errors, "chi2": f.chi2, "dof": f.dof, "chi2_dof": f.chi2_dof,
            "p_value": f.p_value if math.isfinite(f.p_value) else None, "warnings": list(f.warnings),
            "uncertainty": {k: u.to_dict() for k, u in f.uncertainty.items()}, **extra}


def mean_size_fit(rows) -> dict | None:
    """ln <s> = a + b D^2 (the form of Janda et al. 2008) over the holes with >= 2 avalanches, weighted by
    the error of ln <s> (err(<s>) / <s>), with ``analysis.beverloo.fit_linear`` on x = D^2 (headline
    errors); and, to see whether the data decide the form, the plain exponential ln <s> = a + b D."""
    from silo_lmp.analysis.beverloo import fit_linear

    pts = [r for r in rows if r["avalanches"] >= 2 and r["mean_size_err"] and r["mean_size_err"] > 0]
    if len(pts) < 3:
        return None
    D = np.array([r["D"] for r in pts])
    y = np.log([r["mean_size"] for r in pts])
    ey = np.array([r["mean_size_err"] / r["mean_size"] for r in pts])
    f2 = fit_linear(D**2, y, ey, d=1.0, min_ratio=0)
    f1 = fit_linear(D, y, ey, d=1.0, min_ratio=0)
    return {"form": "ln<s> = a + b D^2", "a": f2.params["a"], "b": f2.params["b"], "a_err": f2.errors["a"],
            "b_err": f2.errors["b"], "chi2_dof": f2.chi2_dof, "holes": D.tolist(), "fit": _fit_record(f2),
            "plain_exponential": _fit_record(f1, form="ln<s> = a + b D")}


def _clogging_figures(rows, dists, fit, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(14, 4))
    means = {r["D"]: r["mean_size"] for r in rows}
    for D, (s, frac) in sorted(dists.items()):
        if s.size and np.isfinite(means[D]):
            axes[0].semilogy(s / means[D], frac, ".-", ms=3, label=f"D = {D:g} d")
    xx = np.linspace(0, 4, 50)
    axes[0].semilogy(xx, np.exp(-xx), "k:", lw=1, label="exp(-s / <s>)")
    axes[0].set_xlabel("avalanche size s / mean size <s>")
    axes[0].set_ylabel("fraction of avalanches >= s")
    axes[0].legend(fontsize=8)
    ok = [r for r in rows if r["avalanches"] > 0]
    D = np.array([r["D"] for r in ok])
    axes[1].errorbar(D, [r["mean_size"] for r in ok], yerr=[r["mean_size_err"] for r in ok], fmt="o",
                     label="mean size (censored flow counted)")
    lb = [r for r in rows if r["avalanches"] == 0]
    axes[1].plot([r["D"] for r in lb], [r["mean_size_lower_95"] for r in lb], "^", mfc="none",
                 label="no jam: 95 % lower bound")
    if fit:
        dd = np.linspace(min(fit["holes"]), max(fit["holes"]), 100)
        axes[1].plot(dd, np.exp(fit["a"] + fit["b"] * dd ** 2), "-", label="exp(a + b D^2)")
    axes[1].set_yscale("log")
    axes[1].set_xlabel("D (d)")
    axes[1].set_ylabel("mean avalanche size")
    axes[1].legend(fontsize=8)
    for T in JAM_TIMES:
        axes[2].plot([r["D"] for r in rows], [r["p_jam_within"][f"{T:g}"] for r in rows], "o-",
                     label=f"T = {T:g}")
    axes[2].set_xlabel("D (d)")
    axes[2].set_ylabel("P(jam within T)")
    axes[2].set_ylim(-0.02, 1.02)
    axes[2].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------- flux
def flux(index: dict, figures: Path) -> dict:
    groups = defaultdict(list)
    for r, run in done(index):
        res = r.result or {}
        s = _scene(run)
        groups[s.grains.friction_kt].append({"D": s.container.hole, "flux": res.get("flux"),
                                             "flux_sem": res.get("flux_sem"), "state": run.summary.flow.state,
                                             "n_blocks": res.get("n_blocks")})
    out = []
    for kt, pts in sorted(groups.items(), key=lambda kv: kv[0] is not None):
        pts.sort(key=lambda p: p["D"])
        good = [p for p in pts if p["state"] == "flowing" and p["flux"] and p["flux_sem"]]
        D = np.array([p["D"] for p in good])
        y = np.array([p["flux"] for p in good])
        e = np.array([p["flux_sem"] for p in good])
        out.append({"friction_kt": kt, "points": pts, **_flux_fits(D, y, e)})
    _flux_figure(out, figures)
    return {"experiment": "flux", "min_ratio": BEVERLOO_MIN_RATIO, "rows": out}


def _flux_fits(D, y, e) -> dict:
    """The 3/2 law and the free exponent over D/d >= BEVERLOO_MIN_RATIO, weighted, headline errors."""
    from silo_lmp.analysis.beverloo import fit_beverloo

    out = {}
    for key, expo in (("fixed_3_2", 1.5), ("free_exponent", None)):
        try:
            out[key] = _fit_record(fit_beverloo(D, y, e, d=1.0, min_ratio=BEVERLOO_MIN_RATIO, exponent=expo,
                                                n_bootstrap=0))
        except ValueError as exc:
            out[key] = {"error": str(exc)}
    return out


def from_table(experiment: str, figures: Path) -> dict:
    """Re-fit the committed ``figures/<experiment>.json`` (no run folders): janssen re-fits every averaged
    profile (``fit_janssen``) and redraws its figures; clogging re-fits the mean size against D (its
    figure needs the runs' size distributions and is kept: the fitted curve does not change); flux re-fits
    the 3/2 law and the free exponent and redraws flux.png. Headline errors (docs/statistics.md)."""
    if experiment == "janssen":
        return janssen_from_table(figures)
    res = json.loads((figures / f"{experiment}.json").read_text())
    res.pop("campaign", None)
    if experiment == "clogging":
        res["mean_size_fit"] = mean_size_fit(res["rows"])
    elif experiment == "flux":
        for row in res["rows"]:
            good = [p for p in row["points"] if p["state"] == "flowing" and p["flux"] and p["flux_sem"]]
            row.update(_flux_fits(*(np.array([p[k] for p in good]) for k in ("D", "flux", "flux_sem"))))
        _flux_figure(res["rows"], figures)
    else:
        raise ValueError(f"--from-table: not for {experiment} (janssen, clogging, flux)")
    return res


def _flux_figure(rows, figures: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(10, 4))
    for r, mk in zip(rows, ("s", "o")):
        lab = "no static friction" if r["friction_kt"] is None else f"static friction k_t = {r['friction_kt']:g}"
        pts = [p for p in r["points"] if p["flux"]]
        D = np.array([p["D"] for p in pts])
        y = np.array([p["flux"] for p in pts])
        e = np.array([p["flux_sem"] or 0 for p in pts])
        line = axes[0].errorbar(D, y, yerr=e, fmt=mk, label=lab)
        axes[1].errorbar(D, y ** (2 / 3), yerr=(2 / 3) * y ** (-1 / 3) * e, fmt=mk, label=lab)
        f = r.get("fixed_3_2", {})
        if "params" in f:
            C, k = f["params"]["C"], f["params"]["k"]
            dd = np.linspace(k, D.max(), 100)
            axes[0].plot(dd, C * (dd - k) ** 1.5, "-", color=line[0].get_color(), lw=1)
            axes[1].plot(dd, C ** (2 / 3) * (dd - k), "-", color=line[0].get_color(), lw=1)
    _finish(fig, axes[:2], ("D (d)", "D (d)"), ("flux (grains / time)", "flux^(2/3): linear in D, zero at k d"),
            figures / "flux.png")


def clogging_control(index: dict, figures: Path) -> dict:
    """The clogging analysis of the frictionless control (no figure: a few numbers)."""
    return {**clogging(index, figures, figure=None), "experiment": "clogging_control"}


EXPERIMENTS = {"janssen": janssen, "clogging": clogging, "clogging_control": clogging_control, "flux": flux}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("experiment", choices=sorted(EXPERIMENTS))
    ap.add_argument("--out", type=Path, help="campaign folder (outside the repository; required unless --from-table)")
    ap.add_argument("--figures", type=Path, default=FIGURES, help="where the table and figures go")
    ap.add_argument("--workers", type=int, default=1, help="Dask workers (default 1: one run at a time)")
    ap.add_argument("--analyze-only", action="store_true", help="analyze the finished runs only")
    ap.add_argument("--from-table", action="store_true",
                    help="janssen, clogging, flux: re-fit the committed <experiment>.json in --figures (no runs)")
    a = ap.parse_args(argv)
    if a.from_table and a.experiment not in ("janssen", "clogging", "flux"):
        ap.error(f"--from-table: only for janssen, clogging, flux, not {a.experiment}")
    if a.out is None and not a.from_table:
        ap.error("--out is required (the campaign folder), unless --from-table")
    if a.from_table:
        result = from_table(a.experiment, a.figures)
    else:
        index = campaign(a.experiment, a.out.resolve(), a.workers, a.analyze_only)
        a.figures.mkdir(parents=True, exist_ok=True)
        result = EXPERIMENTS[a.experiment](index, a.figures)
    result["campaign"] = f"campaigns/friction_{a.experiment}.yaml"
    _write_json(a.figures / f"{a.experiment}.json", result)
    print(json.dumps(result, indent=1, default=float)[:4000])
    return 0


if __name__ == "__main__":
    sys.exit(main())
