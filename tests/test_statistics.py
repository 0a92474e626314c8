"""series_error (blocking + autocorrelation time) against series with known errors of the mean.

AR(1) x_t = phi x_{t-1} + e_t (unit innovations) has the exact variance of the mean of n samples
var = sigma_x^2 / n [1 + 2 sum_{t<n} (1 - t/n) phi^t], sigma_x^2 = 1 / (1 - phi^2), and the
integrated autocorrelation time tau = (1 + phi) / (1 - phi). Poisson exits at rate r over T give
the flux error sqrt(N) / T exactly (any bin width).
"""

import numpy as np
import pytest
from scipy.signal import lfilter

from silo_lmp.analysis import ExitEvents, measure_flux
from silo_lmp.analysis.statistics import MIN_EFFECTIVE_SAMPLES, SeriesError, series_error

#: replicas per case of the coverage checks (fixed seeds)
N_REPLICAS = 300


def ar1(phi, n, rng):
    e = rng.normal(size=n)
    e[0] /= np.sqrt(1.0 - phi**2)   # start in the stationary distribution
    return lfilter([1.0], [1.0, -phi], e)


def true_error(phi, n):
    t = np.arange(1, n)
    return np.sqrt((1.0 + 2.0 * np.sum((1.0 - t / n) * phi**t)) / (1.0 - phi**2) / n)


@pytest.mark.parametrize("phi, n", [(0.0, 50), (0.0, 500), (0.5, 500), (0.5, 5000), (0.9, 2000), (0.9, 10000)])
def test_ar1_error_and_coverage(phi, n):
    """Over N_REPLICAS AR(1) series the mean reported error is the true one and the 1-sigma interval
    covers the true mean (0) in ~68 % of them.

    Tolerances: the ratio's mean has a sampling sd below sd(ratio) / sqrt(300) <= 0.3 / 17 = 0.018,
    and the estimator is biased up by design: blocking reads the largest SE from the plateau to
    the last level with MIN_PLATEAU_BLOCKS = 16 blocks (each SE noisy by up to 18 %), and the
    larger of two estimates is taken; measured 3-10 % high on these series. The window
    [0.95, 1.15] covers that and fails an estimator biased low by 5 % or high by 15 %. Coverage: binomial sd sqrt(0.68 0.32 / 300) = 0.027; with a noisy
    error (n_eff ~ 100-200: Student-like tails) the coverage sits 1-6 points below 68 %: [0.58, 0.76].
    At n_eff ~ 30-50 (phi = 0.5, n = 100; phi = 0.9, n = 500) the error is 11-14 % low (docs/statistics.md).
    """
    rng = np.random.default_rng(20 + int(phi * 10) + n)
    te = true_error(phi, n)
    ratio, covered = [], []
    for _ in range(N_REPLICAS):
        r = series_error(ar1(phi, n, rng))
        ratio.append(r.error / te)
        covered.append(abs(r.mean) < r.error)
    assert 0.95 <= np.mean(ratio) <= 1.15
    assert 0.58 <= np.mean(covered) <= 0.80


def test_ar1_autocorrelation_time():
    """tau of a long AR(1) series: (1 + phi) / (1 - phi) = 9 for phi = 0.8 (Sokal's window: bias
    ~ exp(-M / tau) with M ~ 5 tau, < 1 %; noise sqrt(2 (2M + 1) / n) = 0.02 at n = 2e5: 10 %)."""
    phi = 0.8
    r = series_error(ar1(phi, 200_000, np.random.default_rng(3)))
    assert r.tau == pytest.approx((1 + phi) / (1 - phi), rel=0.1)
    assert r.g_blocking == pytest.approx(9.0, rel=0.15)    # blocking at its plateau: the same g
    assert r.n_eff == pytest.approx(200_000 / r.g)
    assert r.reliable and r.block_plateau is not None and r.notes == ()


def test_anticorrelated_series_has_g_below_one():
    """MA(1) x_t = e_t - 0.5 e_{t-1}: g = (1 - 0.5)^2 / (1 + 0.25) = 0.2; the error is not clipped to
    the naive one (a sub-Poissonian flux is anticorrelated)."""
    e = np.random.default_rng(4).normal(size=100_001)
    x = e[1:] - 0.5 * e[:-1]
    r = series_error(x)
    assert r.g == pytest.approx(0.2, rel=0.2)   # the larger of the two estimates, at n = 1e5
    assert r.error < x.std(ddof=1) / np.sqrt(x.size)


def test_short_correlated_series_is_flagged():
    """200 samples of an AR(1) with tau = 199 (one correlation time): no estimator can see that
    (the series looks like 10-20 correlation times of a faster process), so the check is that every
    such series carries the '50 autocorrelation times' note; the flag (n_eff < 10 or no plateau, the
    issue's rule) catches only part of them (~40 %), the limitation docs/statistics.md states."""
    rel = []
    for seed in range(40):
        r = series_error(ar1(0.99, 200, np.random.default_rng(500 + seed)))
        assert any("autocorrelation times" in n for n in r.notes)
        rel.append(r.reliable)
        assert r.reliable == (r.n_eff >= MIN_EFFECTIVE_SAMPLES and r.block_plateau is not None)
    assert 0.2 < np.mean(rel) < 0.8


def test_degenerate_series():
    r = series_error(np.full(50, 2.5))
    assert (r.mean, r.error, r.method, r.reliable) == (2.5, 0.0, "constant", False)   # e.g. a clogged run's 0
    r = series_error([1.0, 2.0])
    assert np.isnan(r.error) and not r.reliable and r.method == "none"
    with pytest.raises(ValueError, match="NaN"):
        series_error([1.0, np.nan, 2.0, 3.0])
    d = series_error(np.arange(10.0)).to_dict()
    assert set(d) == set(SeriesError.__dataclass_fields__) and isinstance(d["notes"], list)


def test_poisson_flux_error_is_sqrt_n_over_t():
    """Poisson exits (rate 40 per time unit, 1e5 steps of dt 1e-3): flux_error.error = sqrt(N)/T
    within the estimator's noise (n_eff ~ 4000 bins: relative sd of the error 1/sqrt(2 x 62 blocks at
    the plateau) ~ 9 %, and blocking's reading of the plateau takes the largest SE of the levels
    down to 16 blocks (18 % noise each): 40 % is ~3 sd of that maximum), and over 40 seeds the mean
    ratio within [0.97, 1.12] (the reading is biased up by a few percent, docs/statistics.md)."""
    dt, steps, rate = 1.0e-3, 100_000, 40.0
    ratios = []
    for seed in range(40):
        rng = np.random.default_rng(seed)
        t = np.sort(rng.uniform(0.0, steps * dt, rng.poisson(rate * steps * dt)))
        ev = ExitEvents(t / dt, t, np.arange(t.size), np.zeros(t.size), rng.normal(0, 1, t.size),
                        rng.normal(-3, 1, t.size), "log", dt)
        r = measure_flux(ev, 0.0, steps * dt, block_steps=10_000, steady=None)
        T = r.t_end - r.t_steady
        exact = np.sqrt(r.n_exits) / T
        assert r.flux_error.mean == pytest.approx(r.n_exits / T, rel=1e-9)   # the bins tile the window
        assert r.flux_error.mean == pytest.approx(r.flux.mean, rel=1e-9)
        ratios.append(r.flux_error.error / exact)
        assert r.error.sem[-1] == r.flux_error.error                           # one estimator
        # v_y from the per-exit series: independent exits, sd 1 -> 1 / sqrt(N)
        assert r.vy_error.mean == pytest.approx(r.mean_vy)
        assert r.vy_error.error == pytest.approx(1.0 / np.sqrt(r.n_exits), rel=0.4)
    assert 0.97 <= np.mean(ratios) <= 1.12
    assert np.all(np.abs(np.array(ratios) - 1.0) < 0.4)


def test_error_budget_predicts_the_poisson_length():
    """analysis.error_budget.run_budget from a run's flux_error: Poisson exits at 40 per time unit
    reach 1 % after T = 1 / (40 x 0.01^2) = 250 time units = 250000 steps of dt 1e-3 (plus the
    transient); the predicted length scales as (error / target)^2, whose noise here is ~2 x 9 %:
    30 % is ~2 sd."""
    from types import SimpleNamespace

    from silo_lmp.analysis.error_budget import run_budget

    dt, steps, rate = 1.0e-3, 100_000, 40.0
    rng = np.random.default_rng(11)
    t = np.sort(rng.uniform(0.0, steps * dt, rng.poisson(rate * steps * dt)))
    ev = ExitEvents(t / dt, t, np.arange(t.size), np.zeros(t.size), np.zeros(t.size), np.zeros(t.size), "log", dt)
    fr = measure_flux(ev, 0.0, steps * dt, block_steps=10_000, steady=None)
    m = SimpleNamespace(flux=fr, geometry=SimpleNamespace(dt=dt, hole=8.0), key={"wall_per_step": 1e-4},
                        transient_steps=0, summary=SimpleNamespace(wall_time_s=10.0), name="poisson")
    b = run_budget(m)
    assert b["rel_error_fine"] == fr.flux_error.rel_error and b["n_eff"] == fr.flux_error.n_eff
    assert b["flow_steps_to_1pct"] == pytest.approx(250_000, rel=0.3)
    assert b["flow_steps_to_2pct"] == pytest.approx(b["flow_steps_to_1pct"] / 4, rel=1e-3)
