"""Fit errors against the scatter of the fitted parameter over many synthetic realisations (fixed seeds).

Every fit the package prints goes through ``analysis.beverloo.fit_uncertainty`` (docs/statistics.md,
section 3). Here its errors are checked where the answer is known:

* a straight line with known Gaussian noise (14 points, 2000 realisations): the sd of the slope is the
  analytic one; the mean formal error matches it within 3 % (the sd of 2000 values is known to 1.6 %),
  the mean headline error is within 1.0-1.3 x of it, and unweighted fits (noise unknown) the same;
* replicas: 6 abscissae x 5 seeds, where each abscissa has its own offset shared by its seeds (a pile
  property: sd 0.02 against a per-seed noise of 0.01 that the per-run errors state): the formal error
  sees only the per-seed noise (below half the true scatter of the slope), the jackknife that leaves out
  whole points (all seeds of one x) covers the scatter (headline / sd 0.85-1.4), a leave-one-seed-out
  jackknife would not; the case bootstrap of ``fit_beverloo`` (information only) also draws whole holes;
* ``fit_constant`` (the single-pass collapse): its unweighted jackknife is the standard error of the mean,
  and a spread beyond the errors is warned about and scaled.
"""

import numpy as np
import pytest

from silo_lmp.analysis import fit_beverloo, fit_linear
from silo_lmp.analysis.beverloo import P_WARN, fit_constant

X = np.arange(5.0, 19.0, 1.0)
A, B, SIGMA = 0.3, 0.05, 0.02


def _slope_sd(x, sigma):
    return sigma / np.sqrt(np.sum((x - x.mean()) ** 2))


@pytest.mark.parametrize("weighted", [True, False])
def test_line_with_known_noise_headline_covers_the_scatter_of_the_slope(weighted):
    rng = np.random.default_rng(31 if weighted else 32)
    b, formal, headline = [], [], []
    for _ in range(2000):
        y = A + B * X + rng.normal(0, SIGMA, X.size)
        f = fit_linear(X, y, np.full(X.size, SIGMA) if weighted else None, min_ratio=0)
        b.append(f.params["b"])
        formal.append(f.uncertainty["b"].formal)
        headline.append(f.errors["b"])
    sd, exact = np.std(b, ddof=1), _slope_sd(X, SIGMA)
    assert sd == pytest.approx(exact, rel=0.05)                          # the synthetic truth
    # unweighted: the residual-scaled error is a chi-type estimate, its mean ~2 % below the sd at 12 dof
    assert np.mean(formal) == pytest.approx(exact, rel=0.03 if weighted else 0.05)
    assert 1.0 <= np.mean(headline) / sd <= 1.3
    cover = np.mean(np.abs(np.array(b) - B) <= np.array(headline))
    assert 0.68 <= cover <= 0.85                                         # the largest of 3 estimates


def _replica_sweep(rng, offset_sd=0.02, seed_sd=0.01, seeds=5):
    x = np.repeat(np.arange(6.0, 12.0), seeds)
    off = np.repeat(rng.normal(0, offset_sd, 6), seeds)                  # shared by the seeds of one x
    return x, A + B * x + off + rng.normal(0, seed_sd, x.size), np.full(x.size, seed_sd)


def test_with_replicas_the_jackknife_resamples_whole_points():
    rng = np.random.default_rng(33)
    b, formal, jk, headline, jk_seed = [], [], [], [], []
    for _ in range(1000):
        x, y, e = _replica_sweep(rng)
        f = fit_linear(x, y, e, min_ratio=0)
        u = f.uncertainty["b"]
        b.append(f.params["b"])
        formal.append(u.formal)
        jk.append(u.resampled)
        headline.append(u.headline)
        # what a jackknife over single seeds would give (for contrast)
        loo = np.array([np.polyfit(np.delete(x, i), np.delete(y, i), 1)[0] for i in range(x.size)])
        jk_seed.append(np.sqrt((x.size - 1) / x.size * np.sum((loo - loo.mean()) ** 2)))
    sd = np.std(b, ddof=1)
    exact = np.sqrt(_slope_sd(np.arange(6.0, 12.0), 0.02) ** 2 + _slope_sd(np.repeat(np.arange(6.0, 12.0), 5), 0.01) ** 2)
    assert sd == pytest.approx(exact, rel=0.06)
    assert np.mean(formal) < 0.5 * sd                                    # the per-run errors miss the offsets
    assert np.mean(jk_seed) < 0.5 * sd                                   # so does a leave-one-seed-out
    assert 0.85 <= np.mean(headline) / sd <= 1.4                         # whole points: the scatter is covered
    assert np.mean(jk) / sd > 0.8


def test_the_case_bootstrap_of_a_beverloo_fit_draws_whole_holes():
    """Seeds of one hole share an offset: a bootstrap over single seeds would see only the seed noise
    (~1/sqrt(5) of the scatter of k); drawing whole holes sees the offsets, as the jackknife does."""
    rng = np.random.default_rng(34)
    holes = np.arange(5.0, 13.0)
    D = np.repeat(holes, 5)
    ks, boot, formal = [], [], []
    for _ in range(40):
        y0 = 1.7 * (D - 2.2) ** 1.5
        y = y0 * (1 + np.repeat(rng.normal(0, 0.02, holes.size), 5) + rng.normal(0, 0.005, D.size))
        f = fit_beverloo(D, y, 0.005 * y0, n_bootstrap=100, seed=1)
        ks.append(f.params["k"])
        boot.append(f.bootstrap["k"]["std"])
        formal.append(f.uncertainty["k"].formal)
    sd = np.std(ks, ddof=1)                                              # known to +-11 % (40 sets)
    assert np.mean(formal) < 0.4 * sd
    # it sees the offsets (a bootstrap of single seeds would give ~0.45 sd); it is high, as a bootstrap of
    # 8 holes draws sets with few distinct holes: why the headline uses the jackknife
    assert 0.7 <= np.mean(boot) / sd <= 2.0


def test_fit_constant_is_the_mean_with_every_error_of_a_fit():
    rng = np.random.default_rng(35)
    y = 2.8 + rng.normal(0, 0.1, 12)
    x = np.arange(12.0)
    f = fit_constant(x, y)
    sem = np.std(y, ddof=1) / np.sqrt(y.size)
    assert f.params["c"] == pytest.approx(y.mean())
    assert f.uncertainty["c"].formal == pytest.approx(sem) and f.uncertainty["c"].resampled == pytest.approx(sem)
    # weighted, points spread 5 x beyond their errors: warning, the headline at least the scaled error
    e = np.full(12, 0.02)
    g = fit_constant(x, y, e)
    assert g.params["c"] == pytest.approx(y.mean()) and g.chi2_dof > 10 and g.p_value < P_WARN
    assert any("does not describe" in w for w in g.warnings)
    assert g.errors["c"] >= g.uncertainty["c"].scaled == pytest.approx(g.uncertainty["c"].formal * np.sqrt(g.chi2_dof))
    assert g.errors["c"] == pytest.approx(sem, rel=0.25)
    with pytest.raises(ValueError, match="fit_constant: errors must be finite"):
        fit_constant(x, y, np.zeros(12))
