"""Beverloo fits recover known C and k from noisy synthetic data (fixed seeds)."""

import numpy as np
import pytest

from silo_lmp.analysis import fit_beverloo, fit_exit_velocity, fit_linear

C_TRUE, K_TRUE = 1.7, 2.2
#: 5% relative noise plus a floor: like block standard errors of real runs
REL_NOISE, ABS_NOISE = 0.05, 0.1
D = np.arange(2.0, 19.0, 1.0)
#: bootstrap resamples in the tests (kept small for speed)
BOOT = 100
#: z-score tolerated between fitted and true parameters (|z| > 3.5 has probability < 5e-4 per fit)
Z_MAX = 3.5


def _data(seed, d=1.0, C=C_TRUE, k=K_TRUE, beta=1.5):
    rng = np.random.default_rng(seed)
    y = C * np.clip(D * d - k * d, 0, None) ** beta
    err = REL_NOISE * y + ABS_NOISE
    return D * d, y + rng.normal(0, err), err


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_recovers_C_and_k_within_errors(seed):
    Dd, y, e = _data(seed)
    f = fit_beverloo(Dd, y, e, d=1.0, n_bootstrap=BOOT, seed=seed)
    assert f.included.tolist() == (D >= 5).tolist()  # D/d < 5 excluded
    for name, true in (("C", C_TRUE), ("k", K_TRUE)):
        assert abs(f.params[name] - true) < Z_MAX * f.formal_errors[name], (name, f.params[name], f.formal_errors)
        # the headline is never below the formal error
        assert f.errors[name] >= f.formal_errors[name]
        # the case-resampling bootstrap (it replaced the parametric one, which redrew each flux within its
        # own error and so could only repeat the formal error) ran; its agreement with the formal error
        # is a property over many seeds (tests/test_fit_errors.py), not of one 14-hole fit
        assert f.bootstrap[name]["n"] > 0.9 * BOOT and 0 < f.bootstrap[name]["std"] < 5 * f.formal_errors[name]
    # chi2 / dof ~ 1 for correct errors
    assert 0.2 < f.chi2 / f.dof < 3.0


def test_triangle_diameter_scales_k():
    """With d = 2.85 r_c (docs/units.md) the same data in r_c units give k in grain diameters."""
    d = 1 + 2 * 1.6 / 3**0.5
    Dd, y, e = _data(5, d=d, k=0.71)
    f = fit_beverloo(Dd, y, e, d=d, n_bootstrap=0)
    assert abs(f.params["k"] - 0.71) < Z_MAX * f.errors["k"]
    assert f.included.sum() == (D >= 5).sum()


def test_free_exponent_fit():
    Dd, y, e = _data(7, beta=1.5)
    f = fit_beverloo(Dd, y, e, exponent=None, n_bootstrap=0)
    assert abs(f.params["beta"] - 1.5) < Z_MAX * f.errors["beta"]
    assert f.errors["beta"] < 0.3  # informative


def test_unweighted_fit_and_exclusion_threshold():
    Dd, y, _ = _data(3)
    f = fit_beverloo(Dd, y, None, min_ratio=6.0, n_bootstrap=20)
    assert f.included.sum() == (D >= 6).sum()
    assert abs(f.params["k"] - K_TRUE) < Z_MAX * f.errors["k"]
    with pytest.raises(ValueError, match="need at least 3"):
        fit_beverloo(Dd[:5], y[:5], None)
    with pytest.raises(ValueError, match="errors must be finite"):
        fit_beverloo(Dd, y, np.zeros_like(y))


def test_exit_velocity_fit_same_k():
    rng = np.random.default_rng(9)
    A = -2.1
    vy = A * np.sqrt(np.clip(D - K_TRUE, 0, None))
    err = 0.05 * np.abs(vy) + 0.05
    f = fit_exit_velocity(D, vy + rng.normal(0, err), err, k=K_TRUE)
    assert abs(f.params["A"] - A) < Z_MAX * f.errors["A"]
    # closed form check without noise: exact
    assert fit_exit_velocity(D, vy, None, k=K_TRUE).params["A"] == pytest.approx(A, rel=1e-12)


def test_linear_fit_matches_polyfit():
    rng = np.random.default_rng(2)
    y = 0.3 + 0.05 * D + rng.normal(0, 0.01, D.size)
    f = fit_linear(D, y)
    b, a = np.polyfit(D[D >= 5], y[D >= 5], 1)
    assert f.params["a"] == pytest.approx(a, rel=1e-9) and f.params["b"] == pytest.approx(b, rel=1e-9)


def test_hole_written_with_six_digits_is_not_dropped_by_the_cut():
    """D = 6 d with d = r_c = 1.12246 sigma, stored to 6 digits (6.73477 / 1.122462 = 5.9999986): it
    must count as D/d >= 6, while D/d = 5.99 must not."""
    from silo_lmp.analysis.beverloo import _select

    d = 1.122462
    D = np.array([6.73477, 5.99 * d, 8.0 * d])
    _, _, _, inc = _select(D, np.ones(3), None, d, 6.0)
    assert inc.tolist() == [True, False, True]
