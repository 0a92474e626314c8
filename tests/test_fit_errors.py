"""Fit uncertainties (analysis.beverloo.fit_uncertainty): formal, scaled, jackknife, range, headline.

Checks against independent calculations (a leave-one-out loop over numpy.polyfit) and against
synthetic data whose truth is known: a correct model with correct errors (chi2/dof ~ 1, the
formal error right, the headline not far above it), a deliberate misfit (a warning, the headline
from the misfit or the scatter), and a Beverloo law with a curved departure at small holes (the
range spread).
"""

import numpy as np
import pytest

from silo_lmp.analysis import fit_beverloo, fit_exit_velocity, fit_fixed_k, fit_linear, fit_liquid_velocity
from silo_lmp.analysis.beverloo import P_WARN, ParamError

D = np.arange(5.0, 19.0, 1.0)
C_TRUE, K_TRUE = 1.7, 2.2


def _bev(D, C=C_TRUE, k=K_TRUE, beta=1.5):
    return C * (D - k) ** beta


def test_jackknife_of_a_line_is_the_leave_one_out_polyfit():
    rng = np.random.default_rng(1)
    y = 0.3 + 0.05 * D + rng.normal(0, 0.02, D.size)
    f = fit_linear(D, y, np.full(D.size, 0.02))
    loo = np.array([np.polyfit(np.delete(D, i), np.delete(y, i), 1)[::-1] for i in range(D.size)])
    n = D.size
    jk = np.sqrt((n - 1) / n * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))
    assert f.uncertainty["a"].resampled == pytest.approx(jk[0], rel=1e-9)
    assert f.uncertainty["b"].resampled == pytest.approx(jk[1], rel=1e-9)
    for nm, u in f.uncertainty.items():
        assert isinstance(u, ParamError)
        assert u.headline == max(v for v in (u.formal, u.scaled, u.resampled, u.range) if v is not None)
        assert f.errors[nm] == u.headline and f.formal_errors[nm] == u.formal
    d = f.to_dict()
    assert d["uncertainty"]["b"]["method_of_headline"] == f.uncertainty["b"].method_of_headline
    assert d["chi2_dof"] == f.chi2 / f.dof and "p_value" in d and d["warnings"] == []


def test_correct_model_correct_errors():
    """200 seeds of 14 holes, 3 % errors: chi2/dof averages 1 (sd of the mean 0.38/sqrt(200) = 0.03:
    0.1 is 3 sd), p < 0.01 in about 1 % of the fits, the formal error of k covers the truth in ~68 %
    (binomial sd 3.3 %), the headline is larger (the largest of four estimates: it covers more, and
    is on average within 1.6 x the formal error)."""
    chi, warn, cov_formal, cov_head, ratio = [], [], [], [], []
    for seed in range(200):
        rng = np.random.default_rng(seed)
        y0 = _bev(D)
        e = 0.03 * y0
        f = fit_beverloo(D, y0 + rng.normal(0, e), e, n_bootstrap=0)
        chi.append(f.chi2_dof)
        warn.append(bool(f.warnings) and f.p_value < P_WARN)
        cov_formal.append(abs(f.params["k"] - K_TRUE) < f.formal_errors["k"])
        cov_head.append(abs(f.params["k"] - K_TRUE) < f.errors["k"])
        ratio.append(f.errors["k"] / f.formal_errors["k"])
    assert np.mean(chi) == pytest.approx(1.0, abs=0.1)
    assert np.mean(warn) < 0.04
    assert 0.58 < np.mean(cov_formal) < 0.78
    assert np.mean(cov_head) >= np.mean(cov_formal)
    assert 1.0 <= np.mean(ratio) < 1.6


def test_misfit_warns_and_headline_covers_it():
    """Data with exponent 1.8 fitted with 3/2, 1 % errors: chi2/dof >> 1, a warning, and the headline
    is the scaled, jackknife or range error, several times the formal one."""
    rng = np.random.default_rng(3)
    y0 = _bev(D, beta=1.8)
    e = 0.01 * y0
    f = fit_beverloo(D, y0 + rng.normal(0, e), e, n_bootstrap=0)
    assert f.chi2_dof > 5 and f.p_value < P_WARN
    assert any("chi2/dof" in w for w in f.warnings)
    u = f.uncertainty["k"]
    assert u.method_of_headline in ("scaled", "jackknife", "range")
    assert u.scaled == pytest.approx(u.formal * np.sqrt(f.chi2_dof))
    assert f.errors["k"] >= u.scaled > 2 * u.formal


def test_range_spread_on_a_curved_departure():
    """A 3/2 law that the smallest holes fall below (y x (1 - 0.3 exp(-(D - 5)))): moving the lower
    cut up moves k; the range fits are listed and the range error is the largest."""
    y0 = _bev(D) * (1 - 0.3 * np.exp(-(D - 5.0)))
    e = 0.005 * y0
    f = fit_beverloo(D, y0, e, n_bootstrap=0)       # no noise: every spread is the model's
    ks = {(r["lower_drops"], r["upper_drops"]): r["params"]["k"] for r in f.range_fits}
    assert set(ks) == {(lo, hi) for lo in range(3) for hi in range(2)}
    assert ks[(2, 0)] < ks[(0, 0)]          # dropping the depressed small holes lowers k
    u = f.uncertainty["k"]
    assert u.range == pytest.approx(0.5 * (max(ks.values()) - min(ks.values())))
    assert u.range > u.formal
    assert f.errors["k"] >= u.range


def test_other_fits_carry_the_same_record():
    rng = np.random.default_rng(4)
    vy = -2.0 * np.sqrt(D - K_TRUE)
    e = 0.01 * np.abs(vy)
    fv = fit_exit_velocity(D, vy * (D / 10) ** 0.2 + rng.normal(0, e), e, k=K_TRUE)   # wrong exponent
    assert fv.p_value < P_WARN and fv.warnings and fv.errors["A"] > fv.formal_errors["A"]
    ff = fit_fixed_k(D, _bev(D) + rng.normal(0, 0.03 * _bev(D)), 0.03 * _bev(D), k=K_TRUE)
    assert set(ff.uncertainty) == {"C"} and ff.uncertainty["C"].resampled is not None
    H = np.linspace(5.0, 50.0, 8)
    v = np.sqrt(18.0 * H + 20.0)
    ft = fit_liquid_velocity(H, v + rng.normal(0, 0.01 * v), 0.01 * v)
    assert set(ft.uncertainty) == {"c1", "c2"} and ft.errors["c1"] >= ft.formal_errors["c1"]
    assert abs(ft.params["c1"] - 18.0) < 3.5 * ft.errors["c1"]


def test_janssen_lambda_headline():
    """Janssen profile with 1 % noise: lambda recovered within its headline error, which is >= the
    formal one; a profile that is not Janssen (a parabola) gets the misfit warning."""
    from silo_lmp.analysis.janssen import fit_janssen, janssen

    h = np.linspace(1.0, 40.0, 20)
    rng = np.random.default_rng(6)
    p0 = janssen(h, 10.0, 15.0)
    f = fit_janssen(h, p0 + rng.normal(0, 0.1, h.size), sigma=np.full(h.size, 0.1))
    assert set(f.uncertainty) == {"slope", "lam", "p_inf"}
    assert f.lam_err == f.uncertainty["lam"].headline >= f.uncertainty["lam"].formal
    assert abs(f.lam - 15.0) < 3.5 * f.lam_err and not f.warnings
    bad = fit_janssen(h, 0.5 * h + 0.02 * h**2, sigma=np.full(h.size, 0.05))
    assert bad.p_value < P_WARN and bad.warnings
    assert bad.to_dict()["uncertainty"]["lam"]["headline"] == bad.lam_err


def test_jackknife_leaves_out_a_hole_with_all_its_seeds():
    """Two seeds per hole: the jackknife drops both points of a hole (leave-one-hole-out, checked
    against numpy.polyfit), and a range refit needs enough distinct holes, not points."""
    rng = np.random.default_rng(7)
    DD = np.repeat(D[:6], 2)
    y = 0.3 + 0.05 * DD + rng.normal(0, 0.02, DD.size)
    f = fit_linear(DD, y, np.full(DD.size, 0.02))
    loo = np.array([np.polyfit(DD[DD != h], y[DD != h], 1)[::-1] for h in D[:6]])
    jk = np.sqrt(5 / 6 * np.sum((loo - loo.mean(axis=0)) ** 2, axis=0))
    assert f.uncertainty["b"].resampled == pytest.approx(jk[1], rel=1e-9)
    y4 = _bev(np.repeat(D[:4], 2)) * (1 + rng.normal(0, 0.01, 8))
    fb = fit_beverloo(np.repeat(D[:4], 2), y4, 0.01 * y4, n_bootstrap=0)
    # 4 holes: only the full range keeps 2 parameters + 2 dof on distinct holes -> no range spread
    assert [(r["lower_drops"], r["upper_drops"]) for r in fb.range_fits] == [(0, 0)]
    assert fb.uncertainty["k"].range is None
