"""Coverage benchmark of the printed errors against independent replicas (issue 20, items 4 and 5).

Do the errors a run prints cover the scatter of repeated runs? One command runs the replica
campaigns that are missing (through ``silo-lmp campaign``: resumable, the same runs a user makes)
and analyses them with the package's own readers and measurement (``run_folder.CampaignFolder``,
``reports.run_measure.measure_run`` -> ``analysis.measure_flux``: the numbers a user sees):

    python validation/coverage.py --runs runs/coverage             # run what is missing, then analyse
    python validation/coverage.py --runs runs/coverage --analyze-only
    python validation/coverage.py --runs runs/coverage --sets small target --workers 1
    python validation/coverage.py --runs runs/coverage --analyze-only --markdown   # + docs/statistics.md's table rows

Sets (campaign files in campaigns/, run folders ``RUNS/<campaign name>``):

* ``small``: coverage_small.yaml, 30 replicas of a small silo (disks, W = 24 d, N = 700, D = 8 d,
  own pile each), nine blocks of 2e4 steps after a 2e4-step transient;
* ``default``, ``default_file``: 8 replicas of the default scene (6e4 flow steps) and of the scene
  file scenes/disks_D10_W50_N3000.yaml (1e5 steps), default measurement (blocks fitted to the run,
  transient detected); ``default_t2e4``, ``default_file_t2e4``: the same runs measured after a fixed
  transient of 2e4 steps (ten blocks of 4000 / 8000 steps), to see how much of the replica scatter
  is the automatic choice of the steady start;
* ``beverloo_small``: the 6-hole sweep D = 5..10 d (settle once) with five seed sets: k of the 3/2
  law fitted per seed set (``analysis.fit_beverloo`` weighted by the runs' ``flux_error``);
* ``target``: coverage_target.yaml, 30 error-target replicas of the small scene (same seeds as
  ``small``), stopped at a 0.5 % flux error (item 4: does stopping at a target bias the flux?).

Per set, for the flux, exit v_y and |v_x| (``FluxResult.flux_error``, ``vy_error``,
``abs_vx_error``): the replica mean and sd, the mean reported error, their ratio (goal 0.8-1.25)
with its own sampling uncertainty, the fraction of replicas whose 1-sigma interval covers the
replica mean (goal 68 +- 10 %; what honest errors give with n replicas is stated next to it),
sum z^2 and the excess variance sd^2 - <error^2>. The flux is also measured on prefixes of the
same runs (the first 2, 4, 6, ... blocks): replica sd against the mean reported error per run
length, the points of the figure. Statistics: ``silo_lmp.analysis.replicas.replica_stats`` (pure, the
package's one implementation, also behind a campaign's analysis/replicas.csv; tested in tests/test_coverage.py
and tests/test_replicas.py; tests/test_coverage_results.py recomputes coverage.json from the committed CSVs).

Outputs: ``validation/results/coverage.json`` (every number), ``validation/results/coverage_<set>.csv``
(one row per run) and ``coverage_<set>_prefixes.csv``, ``coverage_beverloo_small_k.csv`` (one row per
seed set), ``coverage_target_emulated.csv`` (the stop rule replayed on the fixed runs), and the figure ``docs/statistics_error_vs_time.png`` (the ErrorCurve of every run and
their mean, with the replica sd at each prefix). Methods and verdicts: docs/statistics.md
("Replicas / coverage"). Units: flux in grains per unit time, velocities length / time, time in the
scene's unit.
"""

from __future__ import annotations

import argparse
import csv
import json
import math
import subprocess
import sys
from dataclasses import dataclass, replace
from datetime import date
from pathlib import Path

import numpy as np
from scipy import stats as sps

from silo_lmp.analysis import fit_beverloo
from silo_lmp.analysis.replicas import ONE_SIGMA, expected_coverage  # noqa: F401  (re-exported)
from silo_lmp.analysis.replicas import replica_stats as _replica_stats
from silo_lmp.campaign import load_campaign
from silo_lmp.reports.run_measure import measure_run
from silo_lmp.run_folder.campaign import CampaignFolder

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "validation" / "results"
FIGURE = REPO / "docs" / "statistics_error_vs_time.png"


@dataclass(frozen=True)
class SetDef:
    """One replica set: its campaign file, kind (flux, beverloo, target) and the flux prefixes (blocks)."""

    campaign: str
    kind: str
    prefixes: tuple = ()
    measure: dict | None = None     # overrides of the campaign's measure section (a variant of the same runs)
    figure: bool = True


SETS = {
    "small": SetDef("coverage_small.yaml", "flux", (2, 4, 6, 9)),
    "default": SetDef("coverage_default.yaml", "flux", (2, 4, 6, 10)),
    "default_file": SetDef("coverage_default_file.yaml", "flux", (2, 4, 6, 10)),
    # 24 independent replicas of the scene file (1e5 flow steps, seeds 301-324: no seed, pile or
    # step shared with the two sets above)
    "default_long": SetDef("coverage_default_long.yaml", "flux", (2, 4, 6, 10)),
    # the same runs measured with the paper's fixed transient (2e4 steps after the hole opens) and ten
    # blocks instead of the detected steady start: how much of the replica scatter is the detection
    "default_t2e4": SetDef("coverage_default.yaml", "flux", (2, 4, 6, 10),
                           {"transient_steps": 20000, "block_steps": 4000, "n_blocks": 10}, False),
    "default_file_t2e4": SetDef("coverage_default_file.yaml", "flux", (2, 4, 6, 10),
                                {"transient_steps": 20000, "block_steps": 8000, "n_blocks": 10}, False),
    "beverloo_small": SetDef("coverage_beverloo_small.yaml", "beverloo"),
    "target": SetDef("coverage_target.yaml", "target"),
}
#: the figure's panels: (title, [(set, label), ...]); other flux sets get a panel each
PANELS = (("small scene: W 24 d, N 700, D 8 d", (("small", "9 blocks of 2e4 steps"),)),
          ("default scene: W 50 d, N 3000, D 10 d", (("default", "6e4 flow steps"),
                                                      ("default_long", "scene file, 1e5 steps"))))
#: the goals of issue 20 item 5
RATIO_GOAL = (0.8, 1.25)
COVERAGE_GOAL = (0.68, 0.10)


# ---------------------------------------------------------------------------------------------
# statistics (pure)

#: coverage.json's keys of one replica check (``analysis.replicas.ReplicaStats`` field -> key here)
STATS_KEYS = {"n": "n", "mean": "mean", "sd": "sd", "sd_err": "sd_err", "sd_of_mean": "sd_of_mean",
              "mean_error": "mean_error", "rms_error": "rms_error", "ratio": "ratio", "ratio_err": "ratio_err",
              "coverage": "coverage", "n_cover": "n_cover", "coverage_sd": "coverage_sd",
              "expected_coverage": "expected_coverage", "chi2": "chi2", "dof": "dof", "chi2_dof": "chi2_dof",
              "p_value": "p", "excess_var": "excess_var", "excess_sd": "excess_sd"}


def replica_stats(values, errors) -> dict:
    """The replica check of per-run errors (``silo_lmp.analysis.replicas.replica_stats``, the package's one
    implementation; its docstring defines every number) as coverage.json's dict: ``STATS_KEYS`` and the
    goals of item 5, ``ratio_goal_met`` (0.8-1.25) and ``coverage_goal_met`` (68 +- 10 %); only ``n`` for
    fewer than 2 usable replicas (pairs without a finite value and a positive error are dropped)."""
    st = _replica_stats(values, errors)
    if st.n < 2:
        return {"n": st.n}
    d = st.to_dict()
    out = {key: d[field] for field, key in STATS_KEYS.items()}
    out["ratio_goal_met"] = bool(RATIO_GOAL[0] <= st.ratio <= RATIO_GOAL[1])
    out["coverage_goal_met"] = bool(abs(st.coverage - COVERAGE_GOAL[0]) <= COVERAGE_GOAL[1])
    return out


def mean_difference(a, b) -> dict:
    """Difference of the means of two independent samples a - b, its error sqrt(sd_a^2/n_a + sd_b^2/n_b)
    and z = difference / error."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    diff = float(a.mean() - b.mean())
    err = math.sqrt(a.var(ddof=1) / a.size + b.var(ddof=1) / b.size)
    return {"difference": diff, "error": err, "z": diff / err, "n_a": int(a.size), "n_b": int(b.size)}


def paired_difference(a, b) -> dict:
    """Mean of the differences a_i - b_i of paired values (same replica), its error sd / sqrt(n), z."""
    d = np.asarray(a, float) - np.asarray(b, float)
    if d.size < 2:
        return {"difference": float(d.mean()), "error": math.nan, "z": math.nan, "sd": math.nan, "n": int(d.size)}
    err = float(d.std(ddof=1) / math.sqrt(d.size))
    return {"difference": float(d.mean()), "error": err, "z": float(d.mean()) / err if err > 0 else math.nan,
            "sd": float(d.std(ddof=1)), "n": int(d.size)}


def split_halves(blocks) -> dict:
    """Between-replica test on per-block values (replicas x blocks, equal counts): the first and the second
    half of each run's blocks (an odd middle block is dropped) give means a_i and b_i. Their covariance
    over replicas estimates the variance of a per-replica offset (a pile property that does not average
    out in time, or a fluctuation slower than half the window); for independent halves it is zero within
    cov_err = sqrt((var_a var_b + cov^2) / (n - 1)). Also the trend: the replica mean of each block and the
    slope of those means against the block index (per block) with its error (replica spread)."""
    x = np.asarray(blocks, float)
    n, nb = x.shape
    h = nb // 2
    a, b = x[:, :h].mean(axis=1), x[:, nb - h:].mean(axis=1)
    c = np.cov(a, b, ddof=1)
    cov_ab = float(c[0, 1])
    cov_err = math.sqrt((c[0, 0] * c[1, 1] + cov_ab**2) / (n - 1))
    idx = np.arange(nb) - (nb - 1) / 2
    slopes = (x - x.mean(axis=1, keepdims=True)) @ idx / np.sum(idx**2)     # per replica
    return {"n": int(n), "blocks": int(nb), "half_blocks": int(h), "cov": cov_ab, "cov_err": cov_err,
            "corr": float(cov_ab / math.sqrt(c[0, 0] * c[1, 1])), "offset_sd": math.sqrt(max(cov_ab, 0.0)),
            "block_means": x.mean(axis=0).tolist(), "slope": float(slopes.mean()),
            "slope_err": float(slopes.std(ddof=1) / math.sqrt(n))}


def curve_mean(curves, n_points: int = 24):
    """Mean of error curves (run_time, error) on a common log-spaced run-time grid (log interpolation,
    within the range every curve covers); returns (grid, mean error)."""
    lo = max(c[0][0] for c in curves)
    hi = min(c[0][-1] for c in curves)
    grid = np.geomspace(lo, hi, n_points)
    ys = [np.exp(np.interp(np.log(grid), np.log(t), np.log(e))) for t, e in curves]
    return grid, np.mean(ys, axis=0)


# ---------------------------------------------------------------------------------------------
# measurement (the package's readers)

def _err(se):
    return se.error if se is not None else math.nan


def run_record(m) -> dict:
    """One run's numbers from ``reports.run_measure.measure_run`` (a ``Measured``)."""
    fr = m.flux
    seed = m.values.get("seed")
    rec = {"run": m.name, "seed": seed}
    rec.update({k: v for k, v in m.values.items() if k != "seed"})
    if fr is None:
        rec["error"] = m.key.get("flux_error") or "no steady flux"
        return rec
    g = m.geometry
    fe = fr.flux_error
    rec.update(hole=g.hole_hi - g.hole_lo, d=g.grain_diameter, flux=fr.flux.mean, flux_error=fe.error,
               flux_error_method=fe.method, flux_n_eff=fe.n_eff, flux_g=fe.g, flux_reliable=fe.reliable,
               flux_block_sem=fr.flux.sem, n_blocks=fr.flux.n_blocks, block_steps=m.block_steps,
               block_time=fr.block_time, steady_time=fr.t_steady, window_time=fr.t_end - fr.t_steady,
               n_exits=fr.n_exits, vy=fr.mean_vy, vy_error=_err(fr.vy_error), vy_block_sem=fr.vy.sem,
               abs_vx=fr.mean_abs_vx, abs_vx_error=_err(fr.abs_vx_error),
               flux_blocks=list(fr.flux.block_values), vy_blocks=list(fr.vy.block_values))
    fb = m.summary.flow_budget
    if fb:
        rec.update(target_error=fb.get("target_error"), stopped=fb.get("stopped"),
                   budget_rel_error=fb.get("rel_error"))
    return rec


def measure_set(folder, spec, prefixes=()) -> tuple[list, dict, dict]:
    """(records, curves, prefix records) of the finished runs of the campaign in ``folder``.

    curves: run -> (run_time, error) of ``FluxResult.error`` (the ErrorCurve); prefix records: blocks k ->
    one record per run with at least k blocks, measured with ``measure.n_blocks = k`` and the full
    measurement's block length and transient (the first k blocks of the same window)."""
    idx = CampaignFolder(folder).read_index()
    recs, curves, pre = [], {}, {k: [] for k in prefixes}
    for e in idx.done_runs():
        m = measure_run(e.name, e.folder, spec.measure)
        m.values = dict(e.values or {})
        rec = run_record(m)
        recs.append(rec)
        if m.flux is None:
            continue
        if m.flux.error is not None:
            curves[e.name] = (np.asarray(m.flux.error.run_time), np.asarray(m.flux.error.sem))
        for k in prefixes:
            if rec["n_blocks"] < k:
                continue
            if k == rec["n_blocks"]:
                pre[k].append(rec)
                continue
            mk = measure_run(e.name, e.folder, replace(spec.measure, n_blocks=k, block_steps=m.block_steps,
                                                       transient_steps=m.transient_steps))
            mk.values = m.values
            pre[k].append(run_record(mk))
    return recs, curves, pre


def _col(recs, key):
    return [r.get(key, math.nan) for r in recs if "flux" in r]


def flux_analysis(recs, pre) -> dict:
    """Replica statistics of flux, v_y, |v_x| (new errors; the flux also with the block SEM) and per prefix."""
    out = {"flux": replica_stats(_col(recs, "flux"), _col(recs, "flux_error")),
           "flux_block_sem": replica_stats(_col(recs, "flux"), _col(recs, "flux_block_sem")),
           "vy": replica_stats(_col(recs, "vy"), _col(recs, "vy_error")),
           "abs_vx": replica_stats(_col(recs, "abs_vx"), _col(recs, "abs_vx_error")),
           "n_runs": len(recs), "n_measured": len(_col(recs, "flux")),
           "n_unreliable": int(sum(1 for r in recs if "flux" in r and not r["flux_reliable"])),
           "error_methods": sorted({r["flux_error_method"] for r in recs if "flux" in r})}
    rel = np.array(_col(recs, "flux_error")) / np.array(_col(recs, "flux"))
    out["flux_rel_error"] = {"mean": float(rel.mean()), "min": float(rel.min()), "max": float(rel.max())}
    pre = dict(pre)
    ok = [r for r in recs if "flux" in r]
    if ok and pre:   # the full measurement is a point too (the runs with the most common block count)
        nb = max(set(r["n_blocks"] for r in ok), key=[r["n_blocks"] for r in ok].count)
        pre.setdefault(nb, [r for r in ok if r["n_blocks"] == nb])
    prefixes = {}
    for k, rs in sorted(pre.items()):
        st = replica_stats(_col(rs, "flux"), _col(rs, "flux_error"))
        if st.get("n", 0) >= 2:
            st["blocks"] = k
            st["run_time"] = float(np.median(_col(rs, "window_time")))
            prefixes[str(k)] = st
    out["prefixes"] = prefixes
    vy_pre = {}
    for k, rs in sorted(pre.items()):
        st = replica_stats(_col(rs, "vy"), _col(rs, "vy_error"))
        if st.get("n", 0) >= 2:
            vy_pre[str(k)] = {"blocks": k, **st}
    out["vy_prefixes"] = vy_pre
    # between-replica offsets: halves of the runs with the most common block count
    ok = [r for r in recs if "flux" in r]
    if ok:
        nb = max(set(r["n_blocks"] for r in ok), key=[r["n_blocks"] for r in ok].count)
        full = [r for r in ok if r["n_blocks"] == nb]
        if len(full) >= 3 and nb >= 2:
            out["halves_flux"] = split_halves([r["flux_blocks"] for r in full])
            out["halves_vy"] = split_halves([r["vy_blocks"] for r in full])
    return out


def beverloo_analysis(recs, min_ratio: float) -> tuple[dict, list]:
    """k of the 3/2 law per seed set (``fit_beverloo`` weighted by ``flux_error``) and its replica check
    against each of its errors; per-hole flux pooled over seed sets."""
    ok = [r for r in recs if "flux" in r]
    rows = []
    for s in sorted({r["seed"] for r in ok}):
        mem = sorted((r for r in ok if r["seed"] == s), key=lambda r: r["hole"])
        D = np.array([r["hole"] for r in mem])
        f = fit_beverloo(D, [r["flux"] for r in mem], [r["flux_error"] for r in mem], mem[0]["d"], min_ratio,
                         n_bootstrap=0)
        u = f.uncertainty["k"]
        rows.append({"seed": s, "holes": int(f.included.sum()), "k": f.params["k"], "C": f.params["C"],
                     "k_formal": u.formal, "k_scaled": u.scaled, "k_jackknife": u.resampled, "k_range": u.range,
                     "k_headline": u.headline, "k_headline_method": u.method_of_headline, "chi2_dof": f.chi2_dof,
                     "p_value": f.p_value, "warnings": list(f.warnings)})
    k = [r["k"] for r in rows]
    out = {"n_seed_sets": len(rows), "min_ratio": min_ratio,
           "chi2_dof": {"mean": float(np.mean([r["chi2_dof"] for r in rows])),
                        "min": float(np.min([r["chi2_dof"] for r in rows])),
                        "max": float(np.max([r["chi2_dof"] for r in rows]))}}
    for name in ("formal", "scaled", "jackknife", "range", "headline"):
        out[f"k_vs_{name}"] = replica_stats(k, [r[f"k_{name}"] for r in rows])
    z2 = dof = ncov = ntot = 0
    per_hole = {}
    for D in sorted({r["hole"] for r in ok}):
        mem = [r for r in ok if r["hole"] == D]
        st = replica_stats([r["flux"] for r in mem], [r["flux_error"] for r in mem])
        per_hole[f"{D:g}"] = st
        z2 += st["chi2"]
        dof += st["dof"]
        ncov += st["n_cover"]
        ntot += st["n"]
    out["flux_per_hole"] = per_hole
    out["flux_pooled"] = {"chi2": z2, "dof": dof, "chi2_dof": z2 / dof, "p": float(sps.chi2.sf(z2, dof)),
                          "sqrt_chi2_dof": math.sqrt(z2 / dof), "coverage": ncov / ntot, "n": ntot}
    return out, rows


def same_length_prefixes(target, fixed_folder, measure) -> None:
    """Add to each target-stopped record ``fixed_flux_same_blocks``: the flux of the fixed-length run with
    the same seed over as many blocks as the target run ran (NaN if it has fewer): equal to the target
    run's flux when the two runs followed the same trajectory up to the stop."""
    by_seed = {(e.values or {}).get("seed"): e for e in CampaignFolder(fixed_folder).read_index().done_runs()}
    for r in target:
        e = by_seed.get(r.get("seed"))
        r["fixed_flux_same_blocks"] = math.nan
        if e is None or "flux" not in r:
            continue
        m = measure_run(e.name, e.folder, replace(measure, n_blocks=r["n_blocks"]))
        if m.flux is not None and m.flux.flux.n_blocks == r["n_blocks"] and m.block_steps == r["block_steps"]:
            r["fixed_flux_same_blocks"] = m.flux.flux.mean


def target_analysis(recs, fixed) -> dict:
    """Error-target runs against fixed-length runs of the same scene (item 4): the difference of the
    mean fluxes (independent and paired by seed), where the runs stopped, and the coverage of the stopped
    runs' own errors (of their replica mean and of the fixed runs' mean)."""
    t = [r for r in recs if "flux" in r]
    f = [r for r in fixed if "flux" in r]
    out = {"n": len(t), "stopped": {}, "blocks": {}}
    for r in t:
        out["stopped"][r.get("stopped")] = out["stopped"].get(r.get("stopped"), 0) + 1
        out["blocks"][str(r["n_blocks"])] = out["blocks"].get(str(r["n_blocks"]), 0) + 1
    out["mean_blocks"] = float(np.mean([r["n_blocks"] for r in t]))
    out["flux"] = replica_stats(_col(t, "flux"), _col(t, "flux_error"))
    out["vy"] = replica_stats(_col(t, "vy"), _col(t, "vy_error"))
    out["flux_minus_fixed"] = mean_difference(_col(t, "flux"), _col(f, "flux"))
    out["flux_minus_fixed"]["in_units_of_mean_target_error"] = (out["flux_minus_fixed"]["difference"]
                                                                / out["flux"]["mean_error"])
    by_seed = {r["seed"]: r for r in f}
    pairs = [(r["flux"], by_seed[r["seed"]]["flux"]) for r in t if r["seed"] in by_seed]
    if len(pairs) >= 2:
        out["flux_minus_fixed_paired"] = paired_difference(*zip(*pairs))
    same = [(r["flux"], r["fixed_flux_same_blocks"]) for r in t if math.isfinite(r.get("fixed_flux_same_blocks", math.nan))]
    if same:
        dd = np.array([a - b for a, b in same])
        out["same_trajectory"] = {"n_compared": len(same), "n_identical": int(np.sum(np.abs(dd) < 1e-9)),
                                  "max_abs_difference": float(np.max(np.abs(dd)))}
    fm = float(np.mean(_col(f, "flux")))
    x, e = np.array(_col(t, "flux")), np.array(_col(t, "flux_error"))
    out["coverage_of_fixed_mean"] = float(np.mean(np.abs(x - fm) <= e))
    out["chi2_about_fixed_mean"] = float(np.sum(((x - fm) / e) ** 2))
    return out


def emulated_stops(runs, budget) -> dict:
    """The error-target stop rule (``runner.blocks``: ``flux_error``, ``target_met`` at ``check_blocks``)
    replayed on fixed-length runs: runs = dicts with exit ``steps``, the step the hole ``opened``, ``flow``
    steps, ``dt``. The cap is the run's own length. Per run: blocks at the stop, flux there and at the
    cap (grains / time) and the error at the stop; their paired difference (stop - full) estimates the
    early-stopping bias, since the full-length mean is unbiased; in units of the mean error at the stop."""
    from dataclasses import replace as _replace

    from silo_lmp.runner.blocks import flux_error, target_met

    rows = []
    for r in runs:
        b = _replace(budget, max_steps=min(budget.max_steps, r["flow"]))
        stop = None
        for c in b.check_blocks():
            err, nb = flux_error(r["steps"], r["opened"], b.transient + c * b.block_steps, b)
            if stop is None and (target_met(err, nb, b) or c == b.check_blocks()[-1]):
                stop = (c, err, "target" if target_met(err, nb, b) else "max_steps")
        full, _ = flux_error(r["steps"], r["opened"], b.transient + b.check_blocks()[-1] * b.block_steps, b)
        c, err, why = stop
        rows.append({"run": r["run"], "blocks": c, "stopped": why, "flux_stop": err.mean / r["dt"],
                     "error_stop": err.error / r["dt"], "flux_full": full.mean / r["dt"],
                     "error_full": full.error / r["dt"]})
    d = paired_difference([x["flux_stop"] for x in rows], [x["flux_full"] for x in rows])
    me = float(np.mean([x["error_stop"] for x in rows]))
    blocks = {}
    for x in rows:
        blocks[str(x["blocks"])] = blocks.get(str(x["blocks"]), 0) + 1
    return {"target_error": budget.target_error, "n": len(rows), "blocks": blocks, "stop_minus_full": d,
            "mean_error_at_stop": me, "bias_in_units_of_error": d["difference"] / me,
            "bias_err_in_units_of_error": d["error"] / me,
            "stopped_runs": replica_stats([x["flux_stop"] for x in rows], [x["error_stop"] for x in rows]),
            "rows": rows}


def stop_inputs(folder) -> list:
    """Exit steps, opening step, flow steps and dt of every finished run of a campaign (for ``emulated_stops``)."""
    from silo_lmp.run_folder import RunFolder
    from silo_lmp.runner.blocks import exit_steps

    out = []
    for e in CampaignFolder(folder).read_index().done_runs():
        rf = RunFolder(e.folder)
        st = rf.summary.steps
        out.append({"run": e.name, "seed": (e.values or {}).get("seed"), "steps": exit_steps(rf.exit_log),
                    "opened": st.hole_opened, "flow": st.final - st.hole_opened, "dt": rf.summary.dt})
    return out


# ---------------------------------------------------------------------------------------------
# files

CSV_KEYS = ("run", "seed", "hole", "flux", "flux_error", "flux_error_method", "flux_n_eff", "flux_g",
            "flux_reliable", "flux_block_sem", "n_blocks", "block_steps", "steady_time", "window_time", "n_exits",
            "vy", "vy_error", "vy_block_sem", "abs_vx", "abs_vx_error", "target_error", "stopped", "error")


def write_csv(rows, path: Path, keys=None) -> None:
    keys = keys or list(dict.fromkeys(k for r in rows for k in r))
    keys = [k for k in keys if any(k in r for r in rows)]
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("w", newline="") as fh:
        w = csv.DictWriter(fh, keys, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in r.items()})


def _span(ns) -> str:
    return f"{min(ns)}" if min(ns) == max(ns) else f"{min(ns)}-{max(ns)}"


def figure(panels, path: Path) -> None:
    """Error of the flux against run time: every run's ErrorCurve (thin), their mean (thick) and the
    replica sd of the flux at each prefix (points with the sd's sampling error); one panel per scene."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from silo_lmp.analysis.outputs import save_figure

    fig, axes = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False)
    colors = ("C0", "C1", "C2")
    for ax, (title, series) in zip(axes[0], panels):
        for (label, curves, res), c in zip(series, colors):
            for t, e in curves.values():
                ax.loglog(t, e, color=c, lw=0.5, alpha=0.25)
            if curves:
                g, m = curve_mean(list(curves.values()))
                ax.loglog(g, m, color=c, lw=2, label=f"{label}: mean reported error ({len(curves)} runs)")
            pts = [p for p in res["prefixes"].values()]
            if pts:
                tt = [p["run_time"] for p in pts]
                ax.errorbar(tt, [p["sd"] for p in pts], yerr=[p["sd_err"] for p in pts], fmt="o", color=c,
                            mfc="white", capsize=3, label=f"{label}: replica sd ({_span([p['n'] for p in pts])} replicas)")
        ax.set_xlabel("measured run time (time units after the steady start)")
        ax.set_ylabel("error of the mean flux (grains / time)")
        ax.set_title(title, fontsize="medium")
        ax.legend(fontsize="x-small")
    fig.tight_layout()
    save_figure(fig, path.with_suffix(""), ("png",), dpi=120)
    plt.close(fig)


# ---------------------------------------------------------------------------------------------
# the command

def campaign_state(folder: Path) -> str:
    """'missing' (no index), 'complete' (every run done), 'running' (a live driver), 'incomplete'."""
    cf = CampaignFolder(folder)
    if not cf.has_index:
        return "missing"
    idx = cf.read_index()
    c = idx.count()
    if c.get("done", 0) == len(idx.runs):
        return "complete"
    if idx.driver is not None and idx.driver.state == "running" and idx.driver.alive():
        return "running"
    return "incomplete"


def run_missing(names, runs: Path, workers: int) -> dict:
    """Run (or resume) every set whose campaign is not complete through ``silo-lmp campaign``; a campaign
    whose driver is alive is left to it. Returns set -> state before."""
    states = {}
    for name in names:
        sd = SETS[name]
        spec = load_campaign(REPO / "campaigns" / sd.campaign)
        folder = runs / spec.name
        if folder in {runs / load_campaign(REPO / "campaigns" / SETS[n].campaign).name for n in states}:
            continue   # a variant of a campaign already handled
        st = states[name] = campaign_state(folder)
        if st in ("complete", "running"):
            print(f"{name}: {folder} {st}", flush=True)
            continue
        cmd = [sys.executable, "-c", "import sys; from silo_lmp.cli import main; sys.exit(main())", "campaign",
               str(REPO / "campaigns" / sd.campaign), "--out", str(folder), "--workers", str(workers), "--quiet"]
        print(f"{name}: {st}: silo-lmp campaign {sd.campaign} --out {folder} --workers {workers}", flush=True)
        subprocess.run(cmd, check=False)
    return states


def analyze(names, runs: Path, results: Path = RESULTS, figure_path: Path | None = FIGURE,
            merge: bool = False) -> dict:
    """Measure and analyse the sets ``names`` found under ``runs``; write the JSON, CSVs and figure.

    merge: keep the other sets of an existing coverage.json (measured earlier from run folders that
    are not here; each keeps the ``measured`` date it had) and replace only the sets measured now; the
    figure is then redrawn only if every set of its panels was measured now."""
    out = {"goals": {"ratio": list(RATIO_GOAL), "coverage": list(COVERAGE_GOAL)}, "sets": {}}
    kept = {}
    if merge and (results / "coverage.json").is_file():
        kept = json.loads((results / "coverage.json").read_text()).get("sets", {})
    recs_by, curves_by, res_by = {}, {}, {}
    for name in names:
        sd = SETS[name]
        spec = load_campaign(REPO / "campaigns" / sd.campaign)
        if sd.measure:
            spec = replace(spec, measure=replace(spec.measure, **sd.measure))
        folder = runs / spec.name
        if not CampaignFolder(folder).has_index:
            out["sets"][name] = {"missing": f"no campaign folder {spec.name}"}
            continue
        idx = CampaignFolder(folder).read_index()
        recs, curves, pre = measure_set(folder, spec, sd.prefixes)
        recs_by[name], curves_by[name] = recs, curves
        write_csv(recs, results / f"coverage_{name}.csv", CSV_KEYS)
        entry = {"campaign": f"campaigns/{sd.campaign}", "runs_planned": len(idx.runs), "runs_done": len(recs),
                 "measure": {k: getattr(spec.measure, k) for k in ("block_steps", "n_blocks", "transient_steps",
                                                                  "sample_steps")}}
        if sd.kind == "flux":
            entry.update(flux_analysis(recs, pre))
            rows = [{"blocks": k, **r} for k, rs in sorted(pre.items()) for r in rs]
            write_csv(rows, results / f"coverage_{name}_prefixes.csv", ("blocks",) + CSV_KEYS)
        elif sd.kind == "beverloo":
            bev = spec.analysis.beverloo
            res, rows = beverloo_analysis(recs, bev.min_ratio if bev else 5.0)
            entry.update(res)
            write_csv(rows, results / f"coverage_{name}_k.csv")
        entry["measured"] = date.today().isoformat()
        res_by[name] = entry
        out["sets"][name] = entry
    if "target" in res_by and "small" in recs_by:
        same_length_prefixes(recs_by["target"], runs / load_campaign(REPO / "campaigns" / SETS["small"].campaign).name,
                             load_campaign(REPO / "campaigns" / SETS["small"].campaign).measure)
        write_csv(recs_by["target"], results / "coverage_target.csv", CSV_KEYS + ("fixed_flux_same_blocks",))
        out["sets"]["target"].update(target_analysis(recs_by["target"], recs_by["small"]))
    if "small" in res_by and "target" in names:
        # the target campaign's stop rule replayed on the fixed-length runs (their first 9 blocks)
        from silo_lmp.campaign import load_campaign as _load

        tspec = _load(REPO / "campaigns" / SETS["target"].campaign)
        em = emulated_stops(stop_inputs(runs / load_campaign(REPO / "campaigns" / SETS["small"].campaign).name),
                            tspec.run.flow)
        write_csv(em.pop("rows"), results / "coverage_target_emulated.csv")
        out["sets"].setdefault("target", {})["emulated_on_fixed_runs"] = em
    for name, entry in kept.items():
        if name not in res_by:
            out["sets"].setdefault(name, entry)
    out["sets"] = {n: out["sets"][n] for n in [*SETS, *out["sets"]] if n in out["sets"]}   # the SETS order
    results.mkdir(parents=True, exist_ok=True)
    (results / "coverage.json").write_text(json.dumps(out, indent=1, default=_json) + "\n")
    if merge and any(n not in res_by for _, members in PANELS for n, _ in members):
        figure_path = None
    if figure_path is not None:
        panels, shown = [], set()
        for title, members in PANELS:
            series = [(label, curves_by[n], res_by[n]) for n, label in members if n in res_by]
            shown.update(n for n, _ in members)
            if series:
                panels.append((title, series))
        panels += [(n, [(n, curves_by[n], res_by[n])]) for n in res_by
                   if n not in shown and SETS[n].kind == "flux" and SETS[n].figure]
        if panels:
            figure(panels, figure_path)
    return out


def _json(v):
    if isinstance(v, (np.floating, np.integer)):
        return v.item()
    if isinstance(v, np.bool_):
        return bool(v)
    raise TypeError(type(v))


def summary_lines(out) -> list[str]:
    """The headline table (what docs/statistics.md quotes)."""
    lines = [f"{'set':16s} {'quantity':10s} {'n':>3s} {'mean':>9s} {'sd':>8s} {'mean err':>8s} {'ratio':>12s} "
             f"{'coverage':>9s} {'chi2/dof':>8s}"]
    for name, s in out["sets"].items():
        for q in ("flux", "flux_block_sem", "vy", "k_vs_formal", "k_vs_scaled", "k_vs_headline"):
            st = s.get(q)
            if not st or st.get("n", 0) < 2:
                continue
            lines.append(f"{name:16s} {q:10s} {st['n']:3d} {st['mean']:9.4f} {st['sd']:8.4f} {st['mean_error']:8.4f} "
                         f"{st['ratio']:5.2f} +- {st['ratio_err']:4.2f} {100 * st['coverage']:7.0f} % {st['chi2_dof']:8.2f}")
        em = s.get("emulated_on_fixed_runs")
        if em:
            lines.append(f"  stop rule replayed on the fixed runs: stop - full {em['stop_minus_full']['difference']:+.4f} +- "
                         f"{em['stop_minus_full']['error']:.4f} ({em['bias_in_units_of_error']:+.2f} +- "
                         f"{em['bias_err_in_units_of_error']:.2f} errors); blocks {em['blocks']}")
        if name == "target" and "flux_minus_fixed" in s:
            d, p = s["flux_minus_fixed"], s.get("flux_minus_fixed_paired", {})
            lines.append(f"  target - fixed: {d['difference']:+.4f} +- {d['error']:.4f} (z {d['z']:+.2f}); paired "
                         f"{p.get('difference', math.nan):+.4f} +- {p.get('error', math.nan):.4f}; blocks {s['blocks']}")
    return lines


ROWS = (("small", "flux", "flux"), ("small", "vy", "exit v_y"), ("small", "abs_vx", "exit \\|v_x\\|"),
        ("default", "flux", "flux"), ("default", "vy", "exit v_y"),
        ("default_file", "flux", "flux"), ("default_file", "vy", "exit v_y"),
        ("default_long", "flux", "flux"), ("default_long", "vy", "exit v_y"),
        ("default_long", "abs_vx", "exit \\|v_x\\|"),
        ("default_t2e4", "flux", "flux"), ("default_t2e4", "vy", "exit v_y"),
        ("default_file_t2e4", "flux", "flux"), ("default_file_t2e4", "vy", "exit v_y"),
        ("beverloo_small", "k_vs_formal", "k vs formal"), ("beverloo_small", "k_vs_scaled", "k vs scaled"),
        ("beverloo_small", "k_vs_headline", "k vs headline (range)"),
        ("target", "flux", "flux (own errors)"), ("target", "vy", "exit v_y (own errors)"))


def _num(x: float) -> str:
    return f"{x:.3f}" if abs(x) >= 0.1 else f"{x:.3g}"


def markdown_rows(out) -> list[str]:
    """The table rows of docs/statistics.md section 6 (set, quantity, n, sd, mean error, ratio, coverage, goals)."""
    lines = []
    for name, q, label in ROWS:
        st = out["sets"].get(name, {}).get(q)
        if not st or st.get("n", 0) < 2:
            continue
        goal = ("met" if st["ratio_goal_met"] else "**not met**") + " / " + \
               ("met" if st["coverage_goal_met"] else "**not met**")
        lines.append(f"| {name} | {label} | {st['n']} | {_num(st['sd'])} | {_num(st['mean_error'])} | "
                     f"{st['ratio']:.2f} ± {st['ratio_err']:.2f} | {100 * st['coverage']:.0f} % | {goal} |")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=Path, default=REPO / "runs" / "coverage",
                    help="folder holding the campaign folders (one per set, named as the campaign)")
    ap.add_argument("--sets", nargs="+", choices=list(SETS), default=list(SETS))
    ap.add_argument("--analyze-only", action="store_true", help="analyse the runs there are; start none")
    ap.add_argument("--workers", type=int, default=1, help="local workers of each campaign")
    ap.add_argument("--results", type=Path, default=RESULTS)
    ap.add_argument("--figure", type=Path, default=FIGURE)
    ap.add_argument("--markdown", action="store_true", help="also print the rows of docs/statistics.md's table")
    ap.add_argument("--merge", action="store_true",
                    help="keep the sets of the existing coverage.json that are not measured now (their run "
                         "folders need not be here); the figure is redrawn only if all its sets are measured")
    a = ap.parse_args(argv)
    runs = a.runs.resolve()
    if not a.analyze_only:
        run_missing(a.sets, runs, a.workers)
    out = analyze(a.sets, runs, a.results, a.figure, merge=a.merge)
    print("\n".join(summary_lines(out)))
    if a.markdown:
        print("\n".join(markdown_rows(out)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
