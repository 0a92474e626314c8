"""Fig. 8 of Hirshfeld, Radzyner & Rapaport (1997): exit v_y against the head, grains and a liquid.

    python reproduction/fig08_head.py [--runs DIR] [--no-run | --from-table]

Runs campaigns/fig08_head.yaml through silo_lmp.campaign (resumable, one run at a time by default):
W = 50 d, D = 10 d, N varied, the paper's circular grains and a simple liquid (same WCA disks,
no rotation, no transverse force, gamma_n = 2). The head H is the measured height of the flowing
surface above the base (mean over the flow dump's frames; the settled-height estimate N a / (0.8 W)
is listed too). Draws -v_y against H with the fit v = (c1 H + c2)^(1/2) to the liquid (and, for
comparison, to the grains) over the runs at the campaign's base time step (runs at another dt, the
liquid's time-step check, are drawn apart and not fitted) and writes
docs/reproduction/fig08_head.png/.csv/.json. ``--from-table`` re-fits and redraws from the committed
fig08_head.csv (heads included; no runs; the csv is not rewritten, gravity, failures and wall times
are kept from the committed json). Fit errors: the headline with every error and its method.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import DOCS, campaign_wall, not_done, parse_args, run, runs_table, summary_of, table_rows  # noqa: E402

from silo_lmp.analysis import fit_liquid_velocity  # noqa: E402
from silo_lmp.analysis.head import run_head  # noqa: E402
from silo_lmp.run_folder.campaign import CampaignFolder  # noqa: E402
from silo_lmp.analysis.outputs import save_figure, write_csv, write_json  # noqa: E402
from silo_lmp.plotting._axes import get_axes  # noqa: E402
from silo_lmp.run_folder import RunFolder  # noqa: E402
from silo_lmp.scene import scene_from_dict  # noqa: E402
from silo_lmp.scene.geometry import settled_height  # noqa: E402

STYLE = {"granular": ("o", "C0", "grains (the paper's disks)"),
         "liquid": ("s", "C3", "liquid: gamma_n = 2, no rotation, no transverse force")}


#: heads a liquid series at another time step needs before its own law is fitted (3: one degree of
#: freedom beyond c1 and c2)
MIN_FIT_HEADS = 3


def heads(folder, transient: int) -> tuple[float, float, float, float]:
    """Measured surface height above the base (mean, std over the frames after the transient), the
    settled-height estimate, and the run's time step."""
    rf = RunFolder(folder)
    summary = rf.summary
    mean, std = run_head(folder, transient)
    s = scene_from_dict(summary.scene)
    return mean, std, settled_height(s), s.dt


def _fit_dict(f, grav: float, dt: float) -> dict:
    """The head law's numbers: c1, c2 with the headline errors, every error with its method, chi2, p."""
    return {"c1": f.params["c1"], "c1_err": f.errors["c1"], "c2": f.params["c2"], "c2_err": f.errors["c2"],
            "chi2": f.chi2, "dof": f.dof, "c1_over_2g": f.params["c1"] / (2 * grav), "dt": dt,
            "chi2_dof": f.chi2_dof, "p_value": f.p_value if math.isfinite(f.p_value) else None,
            "warnings": list(f.warnings), "uncertainty": {k: u.to_dict() for k, u in f.uncertainty.items()}}


TABLE = "fig08_head.csv"


def main(argv=None):
    args = parse_args(__doc__, "fig08_head.yaml", "runs/fig08_head", argv=argv, from_table=True)
    from silo_lmp.campaign import load_campaign

    spec = load_campaign(args.campaign)
    if args.from_table:
        committed = json.loads((DOCS / "fig08_head.json").read_text())
        wall = committed.get("driver_wall_s")
        rows = [r for r in table_rows(DOCS / TABLE) if isinstance(r.get("vy"), float) and not math.isnan(r["vy"])]
        g = {**rows[0], "width": spec.scene.container.width, "hole": spec.scene.container.hole}
        grav = committed["gravity"]
    else:
        wall = run(args)
        rows = [r for r in runs_table(args.runs) if isinstance(r.get("vy"), float) and not math.isnan(r["vy"])]
        transient = spec.measure.transient_steps
        for r in rows:
            r["H"], r["H_std"], r["H_settled"], r["dt"] = heads(Path(args.runs) / "runs" / r["run"], transient)
        g = rows[0]
        grav = summary_of(CampaignFolder(args.runs).run_dir(g["run"])).geometry.gravity
    ax = get_axes(figsize=(6.0, 4.5))
    fits = {}
    Hc = np.linspace(0, 1.05 * max(r["H"] for r in rows), 200)
    base_dt = spec.scene.dt
    for mat, (m, c, label) in STYLE.items():
        # fitted: the runs at the campaign's base time step; runs at another dt are drawn apart
        sel = sorted((r for r in rows if r["material"] == mat and r["dt"] == base_dt), key=lambda r: r["H"])
        if not sel:
            continue
        H = np.array([r["H"] for r in sel])
        v = -np.array([r["vy"] for r in sel])
        e = np.array([r["vy_sem"] for r in sel])
        ax.errorbar(H, v, yerr=e, xerr=[r["H_std"] for r in sel], fmt=m, color=c, ms=5, capsize=2,
                    label=f"{label}, dt = {base_dt:g}")
        if len(sel) >= 2:
            f = fit_liquid_velocity(H, v, e)
            fits[mat] = _fit_dict(f, grav, base_dt)
            ax.plot(Hc, f.predict(Hc), ":" if mat == "granular" else "-", color=c, lw=1,
                    label=f"fit ({mat}): v = (c1 H + c2)^1/2, c1 = {f.params['c1']:.3g} +- {f.errors['c1']:.2g} "
                          f"({f.uncertainty['c1'].method_of_headline}), chi2/dof {f.chi2_dof:.0f}")
    for j, dt in enumerate(sorted({r["dt"] for r in rows} - {base_dt}, reverse=True)):
        # the same liquid at a smaller step: fitted on its own when it has a series of heads
        sel = sorted((r for r in rows if r["dt"] == dt), key=lambda r: r["H"])
        ns = ", ".join(f"{r['n']:.0f}" for r in sel)
        c = f"C{1 + 3 * j}"
        H = np.array([r["H"] for r in sel])
        v = -np.array([r["vy"] for r in sel])
        e = np.array([r["vy_sem"] for r in sel])
        fitted = len(sel) >= MIN_FIT_HEADS
        ax.errorbar(H, v, yerr=e, xerr=[r["H_std"] for r in sel], fmt="D", mfc="none", color=c, ms=5, capsize=2,
                    label=f"the same liquid at dt = {dt:g} (N = {ns}" + ("" if fitted else "; not fitted") + ")")
        if fitted:
            f = fit_liquid_velocity(H, v, e)
            fits[f"liquid_dt{dt:g}"] = _fit_dict(f, grav, dt)
            ax.plot(Hc, f.predict(Hc), "-.", color=c, lw=1,
                    label=f"fit (liquid, dt = {dt:g}): c1 = {f.params['c1']:.3g} +- {f.errors['c1']:.2g} "
                          f"({f.uncertainty['c1'].method_of_headline}), chi2/dof {f.chi2_dof:.0f}")
    ax.plot(Hc, np.sqrt(2 * grav * Hc), "--", color="0.6", lw=0.8, label="Torricelli (2 g H)^1/2")
    ax.set_xlabel("head H: height of the flowing surface above the base (d)")
    ax.set_ylabel("exit velocity -v_y (d per unit time)")
    ax.set_title(f"Fig. 8: W = {g['width']:g} d, D = {g['hole']:g} d, N varied", fontsize="medium")
    ax.set_ylim(0, None)
    ax.legend(fontsize="x-small")
    out = Path(args.out)
    save_figure(ax.figure, out / "fig08_head")
    cols = ("run", "material", "n", "dt", "H", "H_std", "H_settled", "vy", "vy_sem", "flux", "flux_sem", "abs_vx",
            "n_blocks", "wall_time_s")
    if args.from_table:
        res = {"fits": fits, "gravity": grav, "failed": committed["failed"], "wall": committed["wall"],
               "driver_wall_s": wall}
    else:
        write_csv(out / TABLE, {k: [r.get(k) for r in rows] for k in cols})
        res = {"fits": fits, "gravity": grav, "failed": not_done(args.runs), "wall": campaign_wall(args.runs),
               "driver_wall_s": wall}
    write_json(out / "fig08_head.json", res)
    for r in sorted(rows, key=lambda r: (r["material"], r["n"])):
        print(f"{r['run']}: H = {r['H']:.1f} +- {r['H_std']:.1f} (settled {r['H_settled']:.1f}), "
              f"v_y = {r['vy']:.3f} +- {r['vy_sem']:.3f}, flux = {r['flux']:.1f} +- {r['flux_sem']:.1f}")
    print(json.dumps(res, indent=1))


if __name__ == "__main__":
    main()
