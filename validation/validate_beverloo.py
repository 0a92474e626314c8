"""Physics validation of the flux law against the paper (Figs. 2-4), run as the paper did.

The runs are the campaign ``campaigns/fig2_beverloo.yaml`` (run with ``silo_lmp.campaign``: the
same code as ``silo-lmp campaign``, resumable, on every core), its measurement is the campaign's
(``reports.run_measure.measure_run``) and its Beverloo fit the campaign's set analysis
(``DIR/analysis/beverloo``); this script adds the validation's fit variants and figures:

    python validation/validate_beverloo.py                    # runs into runs/fig2_beverloo (resumes)
    python validation/validate_beverloo.py --analyze-only     # re-fit the finished runs
    python validation/validate_beverloo.py --holes 6 8 10 12 14 --workers 1

Protocol (Hirshfeld, Radzyner & Rapaport, PRE 56, 4404 (1997), Secs. III D and IV A), set in the
campaign file: N = 3000 disks, W = 50 d, granular walls, continuous feed, no dump; each run settles
with the hole plugged, then flows for TRANSIENT_STEPS + N_BLOCKS x BLOCK_STEPS steps; the flux, mean
exit v_y and mean |v_x| are the mean and standard error over the N_BLOCKS blocks of 1e4 steps after
the transient, measured from the recycler's exit log (every base crossing, exact step).

Holes are given in grain diameters d (the paper's D = 2..18 for disks, Sec. IV A);
``container.hole`` = (D/d) d in the scene's length unit (d = r_c = 1 for the default disks).
``container.hole`` is the clear gap between the surfaces of the two base disks bounding the hole;
their centres are one r_c further apart, hence k_centre = k_gap + 1 for the same data.

Outputs (``--out``, default docs/validation/rc): runs.csv (one row per hole, flux/vy/|vx| with block
standard errors, both block lengths), fits.json (every fit variant), flux.png, exit_vy.png,
exit_vx.png, flux_series.png. Units: those of the scene (length, time = length sqrt(m/epsilon));
flux in grains per unit time. Run folders made by the earlier serial version of this script (no
campaign hash) are not reused: the campaign reruns them.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from silo_lmp.analysis import fit_beverloo, fit_exit_velocity, fit_linear
from silo_lmp.campaign import load_campaign
from silo_lmp.campaign.driver import run_campaign
from silo_lmp.reports.run_measure import measure_run
from silo_lmp.run_folder.campaign import CampaignFolder
from silo_lmp.campaign.spec import Measure, Sweep

REPO = Path(__file__).resolve().parents[1]
CAMPAIGN = REPO / "campaigns" / "fig2_beverloo.yaml"
#: the paper's hole sizes, in grain diameters (Sec. IV A: D = 2 to 18)
PAPER_HOLES_D = tuple(range(2, 19))
#: the paper fits only D >= 6 (D <= 5 excluded, Sec. IV A); in grain diameters
PAPER_MIN_RATIO = 6.0
#: the paper's block length and number of blocks (Sec. III D), as in the campaign file's measure section
BLOCK_STEPS = 10000
N_BLOCKS = 10
#: steps discarded after the hole opens (start-up of the flow); checked on the flux series (docs/validation.md)
TRANSIENT_STEPS = 20000
#: short-block re-analysis of the same runs (the earlier validation: 10 blocks of 2500 steps)
SHORT_BLOCK_STEPS = 2500
#: paper's result (Fig. 2)
PAPER_K = 2.2
#: the paper's experimental rule (Sec. II): the width no longer matters for W > 2.5 D and W > D + 30 d
WALL_RATIO = 2.5
WALL_MARGIN_D = 30.0
#: bootstrap resamples of the fits (fixed seed)
N_BOOTSTRAP = 1000
#: tolerance on D/d for the fit cut (holes are rounded to 1e-6 of the length unit)
RATIO_TOL = 1e-4


def campaign_spec(holes=None, flow_steps=None, width=None, n=None, transient=None):
    """The Fig. 2 campaign, with the holes (in d), flow length, width and N of the command line."""
    spec = load_campaign(CAMPAIGN)
    d = spec.scene.grains.diameter
    changes = {k: v for k, v in (("protocol.flow.steps", flow_steps), ("container.width", width),
                                 ("grains.n", n)) if v is not None}
    if changes:
        spec = dataclasses.replace(spec, scene=spec.scene.replace(changes))
    if holes is not None:
        order = sorted(holes, key=lambda D: (D < PAPER_MIN_RATIO, D))  # fit holes first
        spec = dataclasses.replace(spec, sweep=Sweep(grid={"container.hole": [round(D * d, 6) for D in order]},
                                                     name="D{container.hole:g}d"))
    if transient is not None:
        spec = dataclasses.replace(spec, measure=dataclasses.replace(spec.measure, transient_steps=transient))
    return spec


def measure(spec, runs_dir: Path) -> list[dict]:
    """One row per finished run of the campaign in ``runs_dir``: the campaign's measurement (blocks of
    the measure section) and the short-block re-analysis of the same exits."""
    idx = CampaignFolder(runs_dir).read_index()
    short = dataclasses.replace(spec.measure, block_steps=SHORT_BLOCK_STEPS)
    rows = []
    for e in idx.runs:
        if e.status != "done":
            print(f"measure: {e.name} is {e.status} ({e.error or ''}); left out", file=sys.stderr)
            continue
        m = measure_run(e.name, e.folder, spec.measure)
        ms = measure_run(e.name, e.folder, short)
        if m.flux is None or ms.flux is None:
            print(f"measure: {e.name}: {m.key.flux_error or ms.key.flux_error}; left out",
                  file=sys.stderr)
            continue
        fr, fs, g = m.flux, ms.flux, m.geometry
        rows.append({
            "D_over_d": g.hole / g.grain_diameter, "hole_gap": g.hole,
            "hole_centre": g.hole + g.disk_diameter, "d": g.grain_diameter, "width": g.width,
            "n_blocks": fr.flux.n_blocks, "n_exits": fr.n_exits,
            "blocks_without_flow": sum(1 for v in fr.flux.block_values if v == 0),
            "flux": fr.flux.mean, "flux_sem": fr.flux.sem, "flux_std": fr.flux.std,
            "vy": fr.mean_vy, "vy_block_mean": fr.vy.mean, "vy_sem": fr.vy.sem,
            "abs_vx": fr.mean_abs_vx, "abs_vx_sem": fr.abs_vx.sem,
            "flux_short": fs.flux.mean, "flux_short_sem": fs.flux.sem,
            "statistical_inefficiency": m.key.statistical_inefficiency,
            "settle_steps": m.key.settle_steps, "wall_time_s": m.summary.wall_time_s,
            "_series": fr.series,
        })
    return sorted(rows, key=lambda r: r["D_over_d"])


def _fit_dict(f):
    d = f.to_dict()
    d["chi2_per_dof"] = f.chi2 / f.dof if f.dof > 0 else None
    return d


def fits(rows, min_ratio: float) -> dict:
    """Every fit variant; holes in sigma (clear gap or centre distance), d = r_c."""
    A = {k: np.array([r[k] for r in rows], float) for k in rows[0] if not k.startswith("_")}
    d = float(A["d"][0])
    out = {"d": d, "min_ratio": min_ratio, "paper_k": PAPER_K, "width": float(A["width"][0])}
    # holes are (D/d) r_c rounded to 1e-6 sigma: cut just below the nominal ratio so D/d = min_ratio is included
    min_ratio = min_ratio - RATIO_TOL
    kw = dict(d=d, min_ratio=min_ratio, n_bootstrap=N_BOOTSTRAP, seed=0)
    gap, cen = A["hole_gap"], A["hole_centre"]
    main = fit_beverloo(gap, A["flux"], A["flux_sem"], **kw)
    out["gap_3/2_weighted"] = _fit_dict(main)
    out["gap_free_weighted"] = _fit_dict(fit_beverloo(gap, A["flux"], A["flux_sem"], exponent=None, **kw))
    out["gap_3/2_unweighted"] = _fit_dict(fit_beverloo(gap, A["flux"], None, **kw))
    # same holes as the gap fit: the centre distance is one d larger, so the cut moves by one
    out["centre_3/2_weighted"] = _fit_dict(fit_beverloo(cen, A["flux"], A["flux_sem"],
                                                        **{**kw, "min_ratio": min_ratio + cen[0] / d - gap[0] / d}))
    out["gap_3/2_short_blocks_weighted"] = _fit_dict(fit_beverloo(gap, A["flux_short"], A["flux_short_sem"], **kw))
    out["gap_free_short_blocks_weighted"] = _fit_dict(
        fit_beverloo(gap, A["flux_short"], A["flux_short_sem"], exponent=None, **kw))
    # holes where the paper's width rule holds (W > 2.5 D and W > D + 30 d): side walls negligible
    W = float(A["width"][0])
    ok = (gap <= W / WALL_RATIO + 1e-9) & (gap <= W - WALL_MARGIN_D * d + 1e-9)
    out["wall_rule_max_D_over_d"] = float(min(W / WALL_RATIO, W - WALL_MARGIN_D * d) / d)
    if (ok & (A["D_over_d"] >= min_ratio - 1e-9)).sum() >= 4:
        out["gap_3/2_weighted_wall_rule"] = _fit_dict(fit_beverloo(gap[ok], A["flux"][ok], A["flux_sem"][ok], **kw))
        out["gap_free_weighted_wall_rule"] = _fit_dict(
            fit_beverloo(gap[ok], A["flux"][ok], A["flux_sem"][ok], exponent=None, **kw))
        out["gap_3/2_short_blocks_wall_rule"] = _fit_dict(
            fit_beverloo(gap[ok], A["flux_short"][ok], A["flux_short_sem"][ok], **kw))
    # the earlier validation's range D = 6..14 sigma, from these long runs
    sel = (gap >= 6 - 1e-9) & (gap <= 14 + 1e-9)
    if sel.sum() >= 3:
        out["gap_3/2_weighted_D6-14sigma"] = _fit_dict(
            fit_beverloo(gap[sel], A["flux"][sel], A["flux_sem"][sel], d=d, min_ratio=0, n_bootstrap=0))
    out["vy_sqrt_same_k"] = _fit_dict(fit_exit_velocity(gap, A["vy"], A["vy_sem"], main.params["k"], d, min_ratio))
    try:
        vfree = fit_beverloo(gap, -A["vy"], A["vy_sem"], exponent=None, **kw)
        out["vy_free_exponent"] = _fit_dict(vfree)
    except (ValueError, RuntimeError) as exc:
        out["vy_free_exponent"] = {"error": str(exc)}
    out["abs_vx_linear"] = _fit_dict(fit_linear(gap, A["abs_vx"], A["abs_vx_sem"], d, min_ratio))
    return out


def write_table(rows, path: Path) -> None:
    keys = [k for k in rows[0] if not k.startswith("_")]
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(keys)
        for r in rows:
            w.writerow([f"{r[k]:.6g}" if isinstance(r[k], float) else r[k] for k in keys])


def _velocity_figure(rows, key, Dd, x_curve, y_curve, curve_label, ylabel, title, path) -> None:
    """One exit-velocity figure: the runs' ``key`` with its standard errors against D/d and a fitted curve."""
    import matplotlib.pyplot as plt
    import numpy as np

    fig, ax = plt.subplots(figsize=(5.5, 4))
    ax.errorbar(Dd, np.array([r[key] for r in rows]), np.array([r[key + "_sem"] for r in rows]), fmt="o", color="k")
    ax.plot(x_curve, y_curve, "C0-", label=curve_label)
    ax.set_xlabel("D / d")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def figures(rows, res, out: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    d = res["d"]
    Dd = np.array([r["D_over_d"] for r in rows])
    gap = np.array([r["hole_gap"] for r in rows])
    xs = np.linspace(gap.min(), gap.max(), 300)
    inc = Dd >= res["min_ratio"] - 1e-9

    def law(p, D, beta):
        return p["C"] * np.clip(D - p["k"] * d, 0, None) ** beta

    fig, (ax, rx) = plt.subplots(2, 1, figsize=(5.5, 6), sharex=True, gridspec_kw={"height_ratios": [2, 1]})
    y, e = np.array([r["flux"] for r in rows]), np.array([r["flux_sem"] for r in rows])
    ax.errorbar(Dd[inc], y[inc], e[inc], fmt="o", color="k", label="runs (fitted)")
    ax.errorbar(Dd[~inc], y[~inc], e[~inc], fmt="o", mfc="w", color="k", label="runs (not fitted)")
    p = res["gap_3/2_weighted"]["params"]
    ax.plot(xs / d, law(p, xs, 1.5), "C0-", label=f"C(D-kd)^1.5, k={p['k']:.2f}")
    q = res["gap_free_weighted"]["params"]
    ax.plot(xs / d, law(q, xs, q["beta"]), "C1--", label=f"free: beta={q['beta']:.2f}, k={q['k']:.2f}")
    rx.axhline(0, color="k", lw=0.5)
    rx.plot(Dd[inc], (y[inc] - law(p, gap[inc], 1.5)) / e[inc], "C0o", label="3/2 law (all fitted D)")
    if "gap_3/2_weighted_wall_rule" in res:
        pw = res["gap_3/2_weighted_wall_rule"]["params"]
        rx.plot(Dd[inc], (y[inc] - law(pw, gap[inc], 1.5)) / e[inc], "C2s", mfc="none",
                label=f"3/2 law fitted to D/d <= {res['wall_rule_max_D_over_d']:.1f}")
        ax.plot(xs / d, law(pw, xs, 1.5), "C2:", label=f"3/2 law, D/d <= {res['wall_rule_max_D_over_d']:.1f}: "
                f"k={pw['k']:.2f}")
    rx.set_ylabel("(data - fit) / sem")
    rx.set_xlabel("D / d  (clear gap, d = r_c)")
    rx.legend(fontsize=7)
    ax.set_ylabel("flux dN/dt (grains / time)")
    ax.set_title(f"Fig. 2: flux against hole size (W = {res['width'] / d:.3g} d)")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "flux.png", dpi=110)
    plt.close(fig)

    A = res["vy_sqrt_same_k"]["params"]["A"]
    _velocity_figure(rows, "vy", Dd, xs / d, A * np.sqrt(np.clip(xs - p["k"] * d, 0, None)),
                     "A (D-kd)^0.5, same k", "mean exit v_y", "Fig. 3: exit v_y", out / "exit_vy.png")
    lp = res["abs_vx_linear"]["params"]
    _velocity_figure(rows, "abs_vx", Dd, xs / d, lp["a"] + lp["b"] * xs, "linear fit (D/d >= min)",
                     "mean exit |v_x|", "Fig. 4: exit |v_x|", out / "exit_vx.png")

    fig, ax = plt.subplots(figsize=(6.5, 4))
    for r in rows:
        s = r["_series"]
        t = s.centres - s.edges[0]
        ax.plot(t, s.flux, lw=0.7, label=f"D={r['D_over_d']:g}d")
    ax.axvline(res["protocol"]["transient_steps"] * res["protocol"]["dt"], color="k", ls=":", label="end of transient")
    ax.set_xlabel("time since the hole opened")
    ax.set_ylabel("flux (bins of 1000 steps)")
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    fig.savefig(out / "flux_series.png", dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=Path("runs/fig2_beverloo"), help="campaign folder (not committed)")
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "validation" / "rc",
                    help="small results: runs.csv, fits.json, figures")
    ap.add_argument("--holes", type=float, nargs="+", default=None,
                    help="D in grain diameters d (default: the campaign file's, D/d = 2..18)")
    ap.add_argument("--transient", type=int, default=None, help=f"steps discarded after opening (default "
                    f"{TRANSIENT_STEPS}, the campaign file's)")
    ap.add_argument("--flow-steps", type=int, default=None,
                    help=f"flow steps per run (default transient + {N_BLOCKS} x {BLOCK_STEPS}, the campaign file's)")
    ap.add_argument("--min-ratio", type=float, default=PAPER_MIN_RATIO, help="fit holes with D/d >= this")
    ap.add_argument("--width", type=float, default=None,
                    help="container width W in the scene's length unit (default scene: 50)")
    ap.add_argument("--n", type=int, default=None, help="number of grains (default scene: 3000)")
    ap.add_argument("--workers", type=int, default=None, help="campaign workers (default: one per core)")
    ap.add_argument("--analyze-only", action="store_true", help="no runs; analyze the finished ones")
    a = ap.parse_args(argv)
    spec = campaign_spec(a.holes, a.flow_steps, a.width, a.n, a.transient)
    if not a.analyze_only:
        run_campaign(spec, a.runs, workers=a.workers)
    rows = measure(spec, a.runs)
    flow_steps = spec.scene.protocol.flow.steps
    transient = spec.measure.transient_steps
    for r in rows:
        print(f"D = {r['D_over_d']:4g} d  flux {r['flux']:8.2f} +- {r['flux_sem']:5.2f}  vy {r['vy']:7.3f} +- "
              f"{r['vy_sem']:.3f}  |vx| {r['abs_vx']:.3f}  (short blocks {r['flux_short']:.2f} +- "
              f"{r['flux_short_sem']:.2f})")
    if len([r for r in rows if r["D_over_d"] >= a.min_ratio]) < 3:
        print("fewer than 3 complete fit holes: nothing to fit yet", file=sys.stderr)
        return 1
    a.out.mkdir(parents=True, exist_ok=True)
    write_table(rows, a.out / "runs.csv")
    res = fits(rows, a.min_ratio)
    res["protocol"] = {"flow_steps": flow_steps, "transient_steps": transient, "block_steps": spec.measure.block_steps,
                       "n_blocks": spec.measure.n_blocks, "short_block_steps": SHORT_BLOCK_STEPS, "runs": str(a.runs),
                       "campaign": str(CAMPAIGN), "dt": spec.scene.dt}
    (a.out / "fits.json").write_text(json.dumps(res, indent=1, default=float) + "\n")
    figures(rows, res, a.out)
    for name in ("gap_3/2_weighted_wall_rule", "gap_free_weighted_wall_rule", "gap_3/2_short_blocks_wall_rule",
                 "gap_3/2_weighted_D6-14sigma", "gap_3/2_weighted", "gap_3/2_unweighted", "centre_3/2_weighted", "gap_free_weighted",
                 "gap_3/2_short_blocks_weighted", "gap_free_short_blocks_weighted", "vy_sqrt_same_k",
                 "vy_free_exponent", "abs_vx_linear"):
        f = res.get(name, {})
        if "params" in f:
            ps = ", ".join(f"{k} = {v:.3f} +- {f['errors'].get(k, float('nan')):.3f}" for k, v in f["params"].items()
                           if k in f["errors"])
            c = f"{f['chi2_per_dof']:.2f}" if f.get("chi2_per_dof") is not None else "-"
            print(f"{name:32s} {ps}  chi2/dof = {c} (dof {f['dof']})")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
