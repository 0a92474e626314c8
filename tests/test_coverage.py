"""The coverage benchmark's analysis (validation/coverage.py) on inputs whose answer is known.

Synthetic replicas drawn from normals with known per-run errors (fixed seeds): honest errors give
a ratio replica sd / mean error of sqrt(<sigma^2>) / <sigma> and the coverage of the replica mean
that ``expected_coverage`` states; errors reported at half their size are caught; the ratio's own
uncertainty (``ratio_err``) is the spread of the ratio over repeated sets; the difference of means
has unit-variance z; k over synthetic seed sets of a Beverloo sweep scatters by its formal error.
A validate-marked test runs the script's whole analysis on a tiny replica campaign and checks its
numbers against the package's own measurement of the same runs.
"""

import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats as sps

REPO = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("coverage_validation", REPO / "validation" / "coverage.py")
cov = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = cov          # dataclasses look their module up while it executes
_spec.loader.exec_module(cov)


def test_honest_errors_give_ratio_one_and_the_expected_coverage():
    rng = np.random.default_rng(20)
    n = 2000
    sig = rng.uniform(0.8, 1.2, n)
    x = 5.0 + rng.normal(0, sig)
    st = cov.replica_stats(x, sig)
    expect = math.sqrt(np.mean(sig**2)) / np.mean(sig)        # sd of x / mean error, 1.013 here
    # the ratio's sampling error at n = 2000 is 1.6 %: 3 of them
    assert abs(st["ratio"] - expect) < 3 * st["ratio_err"] < 0.05
    # coverage: binomial sd 1.0 % at n = 2000; exact errors cover the replica mean with ~0.683
    assert abs(st["coverage"] - st["expected_coverage"]) < 3 * st["coverage_sd"]
    assert st["ratio_goal_met"] and st["coverage_goal_met"]
    assert st["chi2"] == pytest.approx(np.sum(((x - x.mean()) / sig) ** 2))
    assert 0.001 < st["p"] < 0.999
    assert abs(st["excess_var"]) < 0.05                       # no hidden variance


def test_errors_reported_half_size_fail_both_goals():
    rng = np.random.default_rng(21)
    x = rng.normal(0, 1.0, 300)
    st = cov.replica_stats(x, np.full(x.size, 0.5))
    assert st["ratio"] == pytest.approx(2.0, abs=3 * st["ratio_err"])
    p_half = 2 * sps.norm.cdf(0.5) - 1                        # 0.383
    assert st["coverage"] == pytest.approx(p_half, abs=3 * math.sqrt(p_half * (1 - p_half) / x.size))
    assert not st["ratio_goal_met"] and not st["coverage_goal_met"]
    assert st["excess_sd"] == pytest.approx(math.sqrt(1 - 0.25), rel=0.15)
    assert st["p"] < 1e-10


def test_ratio_err_is_the_spread_of_the_ratio_over_repeated_sets():
    """30 replicas with errors that are themselves noisy (each an estimate from 20 samples): the quoted
    ratio_err is the sd of the ratio over 2000 repeated sets within 10 % (that sd is known to 1.6 %)."""
    rng = np.random.default_rng(22)
    ratios, errs, covers = [], [], []
    for _ in range(2000):
        x = rng.normal(0, 1.0, 30)
        e = np.sqrt(rng.chisquare(19, 30) / 19)                   # an sd from 20 samples, unbiased in variance
        st = cov.replica_stats(x, e)
        ratios.append(st["ratio"])
        errs.append(st["ratio_err"])
        covers.append(st["coverage"])
    assert np.mean(errs) == pytest.approx(np.std(ratios), rel=0.10)
    # and the binomial coverage_sd describes the spread of the coverage (its own noise adds a little)
    assert np.std(covers) == pytest.approx(math.sqrt(0.683 * 0.317 / 30), rel=0.15)


@pytest.mark.parametrize("n", [5, 8, 30])
def test_expected_coverage_is_the_monte_carlo_coverage_of_the_replica_mean(n):
    rng = np.random.default_rng(n)
    x = rng.normal(0, 1, (40000, n))
    hit = np.abs(x - x.mean(axis=1, keepdims=True)) <= 1.0
    assert hit.mean() == pytest.approx(cov.expected_coverage(n), abs=0.004)   # MC sd < 0.0011


def test_difference_of_means_has_unit_z():
    rng = np.random.default_rng(23)
    z = [cov.mean_difference(rng.normal(0, 1, 30), rng.normal(0, 2, 30))["z"] for _ in range(3000)]
    assert abs(np.mean(z)) < 0.06 and np.std(z) == pytest.approx(1.0, abs=0.06)   # t(~40): sd 1.03
    shift = cov.mean_difference(rng.normal(1.0, 0.1, 400), rng.normal(0, 0.1, 400))
    assert shift["difference"] == pytest.approx(1.0, abs=0.03)
    a = rng.normal(0, 1, 30)
    p = cov.paired_difference(a + 0.5 + rng.normal(0, 0.01, 30), a)
    assert p["difference"] == pytest.approx(0.5, abs=0.01) and p["error"] < 0.003


def test_k_over_seed_sets_scatters_by_its_formal_error():
    """40 synthetic seed sets of a 6-hole sweep on the exact 3/2 law (flux errors 0.5 %): the replica sd
    of k over the sets agrees with the mean formal error (ratio within 3 x its uncertainty, ~0.12), the
    fits have chi2/dof ~ 1, and the pooled per-hole flux check has sqrt(chi2/dof) ~ 1."""
    rng = np.random.default_rng(24)
    C, k = 4.2, 2.1
    recs = []
    for s in range(40):
        for D in (5.0, 6.0, 7.0, 8.0, 9.0, 10.0):
            f = C * (D - k) ** 1.5
            e = 0.005 * f
            recs.append({"run": f"s{s}_D{D:g}", "seed": s, "hole": D, "d": 1.0, "flux": f + rng.normal(0, e),
                         "flux_error": e})
    res, rows = cov.beverloo_analysis(recs, 5.0)
    assert res["n_seed_sets"] == 40 and len(rows) == 40
    st = res["k_vs_formal"]
    assert st["mean"] == pytest.approx(k, abs=3 * st["sd_of_mean"])
    assert abs(st["ratio"] - 1.0) < 3 * st["ratio_err"]
    assert 0.7 < res["chi2_dof"]["mean"] < 1.3                      # 4 dof each, 40 sets: sd of the mean 0.11
    assert res["flux_pooled"]["sqrt_chi2_dof"] == pytest.approx(1.0, abs=0.1)   # 234 dof
    assert res["k_vs_headline"]["mean_error"] >= st["mean_error"]     # the headline is the largest


def test_target_analysis_finds_a_planted_bias():
    rng = np.random.default_rng(25)
    fixed = [{"run": f"f{i}", "seed": i, "flux": 60 + rng.normal(0, 0.3), "flux_error": 0.3, "vy": -7.0,
              "vy_error": 0.02, "n_blocks": 9} for i in range(30)]
    target = [{"run": f"t{i}", "seed": i, "flux": fixed[i]["flux"] + 0.2 + rng.normal(0, 0.05), "flux_error": 0.3,
               "vy": -7.0 + rng.normal(0, 0.02), "vy_error": 0.02, "n_blocks": 8, "stopped": "target"}
              for i in range(30)]
    out = cov.target_analysis(target, fixed)
    assert out["stopped"] == {"target": 30} and out["blocks"] == {"8": 30}
    assert out["flux_minus_fixed_paired"]["difference"] == pytest.approx(0.2, abs=0.03)
    assert out["flux_minus_fixed_paired"]["z"] > 10                    # the pairing removes the replica scatter
    assert abs(out["flux_minus_fixed"]["z"]) < 5                       # unpaired: 0.2 against ~0.08


def test_curve_mean_of_power_laws():
    t = np.geomspace(1, 100, 12)
    g, m = cov.curve_mean([(t, 2 / np.sqrt(t)), (t * 2, 4 / np.sqrt(t * 2))])
    assert g[0] == pytest.approx(2) and g[-1] == pytest.approx(100)
    np.testing.assert_allclose(m, 3 / np.sqrt(g), rtol=1e-9)


TINY_REPLICAS = """\
name: tiny_replicas
scene:
  name: tiny_replicas
  grains: {n: 150}
  container: {width: 12, hole: 4.5}
  protocol:
    flow: {steps: 6000}
sweep:
  grid:
    seed: [1, 2, 3]
  name: "seed{seed}"
measure: {block_steps: 1000, n_blocks: 5, transient_steps: 1000, sample_steps: 250}
"""


@pytest.mark.validate
def test_script_analysis_of_a_tiny_replica_campaign(tmp_path, monkeypatch):
    """The script runs a tiny replica campaign (3 seeds, ~1 s each) through silo-lmp campaign, then its
    analysis reproduces the package's own measurement of each run (measure_run) and the statistics
    of those numbers, writes the JSON, CSVs and the figure; a second call finds the campaign complete."""
    from silo_lmp.campaign import load_campaign
    from silo_lmp.reports.run_measure import measure_run
    from silo_lmp.run_folder.campaign import CampaignFolder

    camp = tmp_path / "tiny_replicas.yaml"
    camp.write_text(TINY_REPLICAS)
    monkeypatch.setattr(cov, "SETS", {"tiny": cov.SetDef(str(camp), "flux", (2, 4))})
    runs = tmp_path / "runs"
    assert cov.run_missing(["tiny"], runs, 1) == {"tiny": "missing"}
    assert cov.run_missing(["tiny"], runs, 1) == {"tiny": "complete"}
    out = cov.analyze(["tiny"], runs, tmp_path / "results", tmp_path / "fig.png")
    s = out["sets"]["tiny"]
    spec = load_campaign(camp)
    ms = [measure_run(e.name, e.folder, spec.measure) for e in CampaignFolder(runs / "tiny_replicas").read_index().runs]
    flux = [m.flux.flux.mean for m in ms]
    err = [m.flux.flux_error.error for m in ms]
    assert s["runs_done"] == 3 and s["flux"]["n"] == 3
    assert s["flux"]["mean"] == pytest.approx(np.mean(flux), rel=1e-12)
    assert s["flux"]["sd"] == pytest.approx(np.std(flux, ddof=1), rel=1e-12)
    assert s["flux"]["mean_error"] == pytest.approx(np.mean(err), rel=1e-12)
    assert s["flux"]["ratio"] == pytest.approx(np.std(flux, ddof=1) / np.mean(err), rel=1e-12)
    # prefixes: the first 2 and 4 blocks of the same windows (steady start unchanged), and the full 5
    assert set(s["prefixes"]) == {"2", "4", "5"} and s["prefixes"]["2"]["run_time"] == pytest.approx(2 * 1000 * ms[0].summary.dt)
    m2 = measure_run(ms[0].name, ms[0].folder, type(spec.measure)(block_steps=1000, n_blocks=2, transient_steps=1000,
                                                                  sample_steps=250))
    rows = (tmp_path / "results" / "coverage_tiny_prefixes.csv").read_text().splitlines()
    assert any(r.startswith(f"2,{ms[0].name},") and f"{m2.flux.flux.mean:.6g}" in r for r in rows)
    assert json.loads((tmp_path / "results" / "coverage.json").read_text())["sets"]["tiny"]["flux"]["n"] == 3
    assert (tmp_path / "results" / "coverage_tiny.csv").is_file() and (tmp_path / "fig.png").is_file()


def test_split_halves_finds_a_planted_offset_and_trend():
    rng = np.random.default_rng(26)
    n, nb = 400, 9
    off = rng.normal(0, 0.5, (n, 1))                      # per-replica offset, variance 0.25
    x = 10 + off + rng.normal(0, 1.0, (n, nb))            # half-means: noise variance 1/4 each
    st = cov.split_halves(x)
    assert st["half_blocks"] == 4
    assert st["cov"] == pytest.approx(0.25, abs=3 * st["cov_err"])   # cov_err ~ 0.025
    assert st["cov_err"] == pytest.approx(math.sqrt((0.5 * 0.5 + 0.25**2) / (n - 1)), rel=0.2)
    assert abs(st["slope"]) < 3 * st["slope_err"]
    none = cov.split_halves(10 + rng.normal(0, 1.0, (n, nb)) + 0.1 * np.arange(nb))
    assert abs(none["cov"]) < 3 * none["cov_err"]
    assert none["slope"] == pytest.approx(0.1, abs=3 * none["slope_err"])


def test_emulated_stops_on_poisson_streams_follow_the_runner_rule():
    """The runner's stop rule replayed on 200 Poisson exit streams (rate 0.05 per step, blocks of 1e4
    steps, target 2 %: reached between the 5th and 12th block): the stops are at check counts, the
    full-length flux is the count over the window, and the stop bias is small in units of the error
    (runner.blocks' own test: 0.07; here < 0.25 with a bias error of ~0.05)."""
    from silo_lmp.runner.blocks import FlowBudget

    rng = np.random.default_rng(27)
    dt, rate, opened, flow = 1e-3, 0.05, 1000, 200000
    runs = []
    for i in range(200):
        steps = np.sort(rng.integers(opened, opened + flow, rng.poisson(rate * flow)))
        runs.append({"run": f"r{i}", "steps": steps, "opened": opened, "flow": flow, "dt": dt})
    b = FlowBudget(target_error=0.02, block_steps=10000, min_blocks=5, max_steps=10**6, transient_steps=0)
    em = cov.emulated_stops(runs, b)
    assert set(em["blocks"]) <= {"5", "8", "12", "18", "20"} and em["n"] == 200
    assert sum(v for k, v in em["blocks"].items() if k in ("5", "8", "12")) > 150
    r0 = runs[0]
    n_in = np.sum(r0["steps"] < opened + flow)
    assert cov.emulated_stops(runs[:1], b)["rows"][0]["flux_full"] == pytest.approx(n_in / (flow * dt), rel=1e-12)
    assert abs(em["bias_in_units_of_error"]) < 0.25
    assert em["bias_err_in_units_of_error"] < 0.1
