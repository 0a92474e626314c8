"""The fixed-k 3/2 law (Figs. 5-6) and the liquid's head law (Fig. 8) recover known parameters."""

import numpy as np
import pytest

from silo_lmp.analysis import fit_beverloo, fit_fixed_k, fit_liquid_velocity

#: z-score tolerated between a fitted and the true parameter (|z| > 3.5: probability < 5e-4)
Z_MAX = 3.5


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_liquid_law_recovers_c1_c2(seed):
    """v = sqrt(c1 H + c2) with 1 % noise on v: c1, c2 within their errors, chi2/dof ~ 1."""
    rng = np.random.default_rng(seed)
    H = np.array([10.0, 20.0, 40.0, 60.0, 80.0])
    c1, c2 = 14.0, 30.0
    v = np.sqrt(c1 * H + c2)
    err = 0.01 * v
    f = fit_liquid_velocity(H, -(v + rng.normal(0, err)), err)   # downward exit velocities: sign dropped
    for name, true in (("c1", c1), ("c2", c2)):
        assert abs(f.params[name] - true) < Z_MAX * f.errors[name], (name, f.params, f.errors)
    assert f.dof == 3 and f.chi2 / f.dof < 6.0
    assert f.predict(H) == pytest.approx(v, rel=0.03)


def test_liquid_law_rejects_a_head_independent_speed_only_through_c1():
    """Exactly head-independent speeds give c1 = 0 (no Torricelli growth), c2 = v^2."""
    f = fit_liquid_velocity([10, 20, 40], [5.0, 5.0, 5.0], [0.1, 0.1, 0.1])
    assert f.params["c1"] == pytest.approx(0.0, abs=1e-9)
    assert f.params["c2"] == pytest.approx(25.0)
    with pytest.raises(ValueError, match="distinct heads"):
        fit_liquid_velocity([10, 10], [5.0, 5.1], [0.1, 0.1])


def test_fixed_k_fit_agrees_with_free_k_fit_at_the_true_k():
    """Noise-free 3/2 law: with k fixed at its true value C is exact and chi2 = 0; with a wrong k, chi2 > 0."""
    d = 3.196
    D = np.arange(4, 11) * d
    y = 2.0 * (D - 0.7 * d) ** 1.5
    err = 0.02 * y
    f = fit_fixed_k(D, y, err, k=0.7, d=d, min_ratio=5)
    assert f.params["C"] == pytest.approx(2.0) and f.chi2 == pytest.approx(0.0, abs=1e-12)
    assert f.included.tolist() == (D / d >= 5).tolist()
    free = fit_beverloo(D, y, err, d=d, min_ratio=5, n_bootstrap=0)
    assert free.params["k"] == pytest.approx(0.7, abs=1e-4)
    wrong = fit_fixed_k(D, y, err, k=2.0, d=d, min_ratio=5)
    assert wrong.chi2 / wrong.dof > 10   # a k off by 1.3 d is rejected by 2 % errors


def test_surface_heights_of_a_known_flat_pile(tmp_path):
    """A square lattice of disks 20 rows high (top centres at y = 19.5 above a base at y = 0.5) plus a
    grain below the base: every frame's surface is 19.0 above the base; the exited grain is ignored."""
    from silo_lmp.analysis import RunGeometry, open_trajectory, surface_heights, write_dump

    W, rows = 10, 20
    xs, ys = np.meshgrid(np.arange(W) + 0.5, np.arange(rows) + 0.5)
    x = np.r_[xs.ravel(), 5.0]
    y = np.r_[ys.ravel(), -3.0]
    n = x.size
    atoms = {"id": np.arange(1, n + 1), "type": np.ones(n), "x": x, "y": y, "z": np.zeros(n),
             "vx": np.zeros(n), "vy": np.zeros(n), "vz": np.zeros(n)}
    frames = [{"step": 1000 * k, "box": ((0.0, W), (-5.0, 30.0), (-0.5, 0.5)), "atoms": atoms} for k in range(3)]
    write_dump(tmp_path / "d.lammpstrj", frames)
    g = RunGeometry(grain_model="disk", grain_diameter=1.0, base_y=0.5, hole_lo=4.0, hole_hi=6.0, x_lo=0.0,
                    x_hi=float(W), gravity=10.0, disk_diameter=1.0)
    h = surface_heights(open_trajectory(tmp_path / "d.lammpstrj", g, check=False), g)
    np.testing.assert_allclose(h, [19.0, 19.0, 19.0])
