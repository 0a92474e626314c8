"""Fig. 3 open point: which average of the outflow velocity follows (D - k d)^(1/2) with the flux's k?

    python reproduction/fig03_outflow_velocity.py [--runs DIR]

Campaign campaigns/fig03_outflow_velocity.yaml (disks, N = 3000, W = 50, D/d = 6..18, one pile settled
once, 2e4 flow steps per hole dumped every 100 steps) on one worker into DIR/fig03 (reused when done).
Per hole, over four blocks of 4000 steps after a 4000-step transient (mean and standard error over the
blocks), the averages of v_y:

* crossing: mean over the exits of the exit log (flux-weighted; what docs/validation.md fits);
* residence, slab: time average over the grains inside |x| < D/2, |y - base| < d/2
  (silo_lmp.analysis.HoleVelocity; number = mass weighted: one grain mass);
* residence, region: the same over the region above the aperture, 0 <= y - base < D/2;
* continuity, D: flux / (n D), n = number density in the slab;
* continuity, D - k d: flux / (n (D - k d)), the paper's "flux divided by the effective aperture".

Each is fitted with A (D - k d)^(1/2) at the flux's k (fitted on these runs, and k = 2.16 of
docs/validation.md) and with a free exponent. Writes docs/reproduction/fig03_outflow_velocity.png,
.csv and .json.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from common import (DEFAULT_RUNS, Timer, campaign_wall_time, figure, run_campaign_once, save, summary_of, write_csv,
                    write_json)

CAMPAIGN = "fig03_outflow_velocity.yaml"
#: k of the paper-protocol flux fit (docs/validation.md, set-up C, weighted, D/d = 6..18)
K_VALIDATION = 2.16
AVERAGES = ("crossing", "residence_slab", "residence_region", "continuity_D", "continuity_D_kd")
LABELS = {"crossing": "crossing (exit log)", "residence_slab": "residence, slab |y| < d/2",
          "residence_region": "residence, 0 < y < D/2", "continuity_D": "flux / (n D)",
          "continuity_D_kd": "flux / (n (D - k d))"}


def block_values(run_dir: Path, k_eff: float, transient: int, block: int, n_blocks: int) -> dict:
    """Per block: flux, the five v_y averages, slab density. Steps from summary.json, exits from the log."""
    from silo_lmp.analysis import HoleVelocity, open_trajectory, read_exit_log
    from silo_lmp.run_folder import RunFolder

    run = RunFolder(run_dir)
    g = run.geometry
    dt, D, d = g.dt, g.hole_hi - g.hole_lo, g.grain_diameter
    opened = run.summary.steps.hole_opened
    ev = read_exit_log(run.exit_log, dt)
    traj = open_trajectory(run.dump_file, g)
    out = {k: [] for k in (*AVERAGES, "flux", "density", "n_samples")}
    for b in range(n_blocks):
        s0, s1 = opened + transient + b * block, opened + transient + (b + 1) * block
        sel = (ev.step >= s0) & (ev.step < s1)
        flux = sel.sum() / (block * dt)
        f0, f1 = int(np.searchsorted(traj.steps, s0)), int(np.searchsorted(traj.steps, s1))
        slab = HoleVelocity(traj).run(start=f0, stop=f1)
        region = HoleVelocity(traj, below=0.0, above=D / 2).run(start=f0, stop=f1)
        out["flux"].append(flux)
        out["crossing"].append(float(np.mean(ev.vy[sel])))
        out["residence_slab"].append(slab.results.residence_vy)
        out["residence_region"].append(region.results.residence_vy)
        out["continuity_D"].append(slab.continuity_velocity(flux))
        out["continuity_D_kd"].append(slab.continuity_velocity(flux, aperture=D - k_eff * d))
        out["density"].append(slab.results.number_density)
        out["n_samples"].append(slab.results.n_samples)
    return {"D": D, "d": d, **{k: np.asarray(v, float) for k, v in out.items()}}


def mean_sem(v) -> tuple[float, float]:
    v = np.asarray(v, float)
    return float(np.mean(v)), float(np.std(v, ddof=1) / np.sqrt(v.size))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", default=str(DEFAULT_RUNS), help="folder for the campaign (outside the repo)")
    a = ap.parse_args(argv)

    from silo_lmp.analysis import fit_beverloo, fit_exit_velocity
    from silo_lmp.campaign import load_campaign

    from common import REPO

    folder = Path(a.runs) / "fig03"
    index = run_campaign_once(CAMPAIGN, folder)
    m = load_campaign(REPO / "campaigns" / CAMPAIGN).measure
    with Timer() as tm:
        # pass 1: the flux of every hole and its 3/2-law k on these runs
        runs = sorted((Path(e.folder) for e in index.done_runs()), key=lambda p: summary_of(p).geometry.hole)
        per = [block_values(p, K_VALIDATION, m.transient_steps, m.block_steps, m.n_blocks) for p in runs]
        D = np.array([r["D"] for r in per])
        d = per[0]["d"]
        flux = np.array([mean_sem(r["flux"]) for r in per])
        fit = fit_beverloo(D, flux[:, 0], flux[:, 1], d, 6.0, n_bootstrap=0)
        k_ours = float(fit.params["k"])
        # continuity with the effective aperture at our own k (the block values scale exactly)
        for r in per:
            r["continuity_D_kd"] = r["continuity_D"] * r["D"] / (r["D"] - k_ours * d)
        table = {"D_over_d": D / d, "flux": flux[:, 0], "flux_sem": flux[:, 1]}
        for key in (*AVERAGES, "density"):
            v = np.array([mean_sem(r[key]) for r in per])
            table[key], table[key + "_sem"] = v[:, 0], v[:, 1]
        table["n_samples_slab"] = np.array([r["n_samples"].sum() for r in per], float)
        fits = {"flux_3/2": {"C": fit.params["C"], "k": k_ours, "k_err": fit.errors["k"],
                             "chi2_dof": fit.chi2 / fit.dof if fit.dof else None}}
        for key in AVERAGES:
            v, e = table[key], table[key + "_sem"]
            f = {}
            for label, k in (("k_ours", k_ours), ("k_validation", K_VALIDATION)):
                vf = fit_exit_velocity(D, v, e, k, d, 6.0)
                f[label] = {"k": k, "A": vf.params["A"], "A_err": vf.errors["A"], "chi2_dof": vf.chi2 / vf.dof,
                            "rel_resid": ((v - vf.params["A"] * np.sqrt(D - k * d)) / v).round(4).tolist()}
            try:
                free = fit_beverloo(D, np.abs(v), e, d, 6.0, exponent=None, n_bootstrap=0)
                f["free"] = {"k": free.params["k"], "k_err": free.errors["k"], "beta": free.params["beta"],
                             "beta_err": free.errors["beta"], "chi2_dof": free.chi2 / free.dof}
            except (ValueError, RuntimeError) as exc:
                f["free"] = {"error": str(exc)}
            fits[key] = f
        fig, (ax, ar) = figure(2, 5.0, 4.2)
        x = np.linspace(D.min() - 0.5, D.max() + 0.5, 100)
        for i, key in enumerate(AVERAGES):
            v, e = np.abs(table[key]), table[key + "_sem"]
            A = abs(fits[key]["k_ours"]["A"])
            ax.errorbar(D / d, v, e, fmt="os^vD"[i], ms=4, color=f"C{i}",
                        label=f"{LABELS[key]}: chi2/dof {fits[key]['k_ours']['chi2_dof']:.1f}")
            ax.plot(x / d, A * np.sqrt(x - k_ours * d), "-", lw=0.8, color=f"C{i}")
            ar.errorbar(D / d, v / (A * np.sqrt(D - k_ours * d)) - 1, e / (A * np.sqrt(D - k_ours * d)),
                        fmt="os^vD"[i] + "-", ms=4, lw=0.8, color=f"C{i}")
        ax.set_xlabel("D / d")
        ax.set_ylabel("|v_y| (d per time unit)")
        ax.set_title(f"Fig. 3: outflow velocity averages; lines A (D - k d)^1/2, k = {k_ours:.2f}", fontsize="small")
        ax.legend(fontsize="x-small")
        ar.axhline(0, color="k", lw=0.5)
        ar.set_xlabel("D / d")
        ar.set_ylabel("v / (same-k square root) - 1")
        save(fig, "fig03_outflow_velocity.png")
        write_csv("fig03_outflow_velocity.csv", {k: np.round(np.asarray(v, float), 6) for k, v in table.items()})
    write_json("fig03_outflow_velocity.json", {
        "fits": fits, "k_ours": k_ours, "k_validation": K_VALIDATION,
        "protocol": {"transient_steps": m.transient_steps, "block_steps": m.block_steps, "n_blocks": m.n_blocks},
        "wall_time_runs_s": round(campaign_wall_time(index), 1), "wall_time_analysis_s": round(tm.seconds, 1)})
    print(json.dumps({k: {kk: (vv.get("chi2_dof") if isinstance(vv, dict) else vv) for kk, vv in f.items()}
                      for k, f in fits.items()}, indent=1))


if __name__ == "__main__":
    main()
