"""Outflow velocity averages in the hole region (Fig. 3 open point), against a hand-computed case."""

import math

import numpy as np
import pytest

from silo_lmp.analysis import GrainTrajectory, HoleVelocity, RunGeometry, write_dump

# disks of diameter 1, base at y = 0, hole |x| < 2 (D = 4), walls at +-5
GEO = RunGeometry("disk", 1.0, 0.0, -2.0, 2.0, -5.0, 5.0, gravity=10.0)
#: positions, vx, vy of six grains (a..f) in two frames; R = |x| < 2, -0.5 <= y < 0.5
FRAMES = [
    {"x": [0.0, 1.5, 2.5, 0.0, -1.0, -1.9], "y": [0.2, -0.3, 0.0, 0.7, -0.6, 3.0],
     "vx": [1.0, -1.0, 0.0, 0.0, 0.0, 0.0], "vy": [-4.0, -2.0, -9.0, -9.0, -9.0, -9.0]},
    {"x": [0.0, 1.5, 2.5, 0.0, -1.0, -1.9], "y": [-0.2, -0.45, 0.0, 0.5, -0.6, 0.0],
     "vx": [0.0, 0.0, 0.0, 0.0, 0.0, 0.0], "vy": [-6.0, -2.0, -9.0, -9.0, -9.0, -1.0]},
]


def trajectory(tmp_path):
    n = 6
    frames = [{"step": 100 * k, "box": ((-6.0, 6.0), (-3.0, 5.0), (-0.5, 0.5)),
               "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n), "x": f["x"], "y": f["y"], "z": np.zeros(n),
                         "vx": f["vx"], "vy": f["vy"], "vz": np.zeros(n)}} for k, f in enumerate(FRAMES)]
    write_dump(tmp_path / "hole.lammpstrj", frames)
    return GrainTrajectory(tmp_path / "hole.lammpstrj", geometry=GEO)


def test_hand_computed_region_averages(tmp_path):
    hv = HoleVelocity(trajectory(tmp_path)).run()
    r = hv.results
    # inside R: frame 0 a (-4), b (-2); frame 1 a (-6), b (-2), f (-1); c is beside the hole, d on the
    # upper edge (y = 0.5 is outside: half-open), e below the slab
    assert r.n_samples == 5 and r.n_frames == 2
    assert r.residence_vy == pytest.approx(-15 / 5)
    assert r.mass_vy == pytest.approx(-3.0)        # one mass: the same as the number-weighted mean
    assert r.residence_abs_vx == pytest.approx(2 / 5)
    assert r.area == pytest.approx(4.0)
    assert r.number_density == pytest.approx(5 / (2 * 4.0))
    # continuity: flux / (n x aperture); default aperture = the width of R = D = 4
    assert hv.continuity_velocity(10.0) == pytest.approx(-10 / (0.625 * 4))
    assert hv.continuity_velocity(10.0, aperture=2.0) == pytest.approx(-8.0)
    # across the aperture, bins of one diameter: f in [-2, -1), a in [0, 1), b in [1, 2)
    assert list(r.x_edges) == [-2.0, -1.0, 0.0, 1.0, 2.0]
    assert list(r.n_x) == pytest.approx([0.5, 0.0, 1.0, 1.0])
    assert r.vy_x[0] == -1.0 and math.isnan(r.vy_x[1]) and r.vy_x[2] == -5.0 and r.vy_x[3] == -2.0


def test_region_options_and_errors(tmp_path):
    tr = trajectory(tmp_path)
    # a taller region above the base (0 <= y < 1): frame 0 a, d (y = 0.7); frame 1 d (0.5), f (0.0)
    r = HoleVelocity(tr, below=0.0, above=1.0).run().results
    assert r.n_samples == 4 and r.residence_vy == pytest.approx((-4 - 9 - 9 - 1) / 4)
    # a narrower one (|x| < 1): a in both frames only
    r = HoleVelocity(tr, half_width=1.0).run().results
    assert r.n_samples == 2 and r.residence_vy == pytest.approx(-5.0)
    assert HoleVelocity(tr, half_width=1.0).region == (-1.0, 1.0, -0.5, 0.5)
    with pytest.raises(ValueError, match="half_width > 0"):
        HoleVelocity(tr, half_width=0.0)
    with pytest.raises(ValueError, match="below \\+ above > 0"):
        HoleVelocity(tr, below=0.0, above=0.0)


def test_residence_error_over_frames(tmp_path):
    """400 frames, 1-4 grains in R per frame with independent v_y ~ N(-3, 0.5): the ratio estimator's
    error is sd / sqrt(grain-frames) (independent samples; the delta method's error of a ratio with
    independent numerators) within the estimator's noise (~10 % at n_eff ~ 400 frames: 30 %)."""
    rng = np.random.default_rng(8)
    frames, n_in = [], 0
    for k in range(400):
        m = int(rng.integers(1, 5))
        n_in += m
        x = np.concatenate([rng.uniform(-1.9, 1.9, m), np.full(4 - m, 4.0)])   # the rest beside the hole
        vy = rng.normal(-3.0, 0.5, 4)
        frames.append({"step": 100 * k, "box": ((-6.0, 6.0), (-3.0, 5.0), (-0.5, 0.5)),
                       "atoms": {"id": np.arange(1, 5), "type": np.ones(4), "x": x, "y": np.zeros(4),
                                 "z": np.zeros(4), "vx": np.zeros(4), "vy": vy, "vz": np.zeros(4)}})
    write_dump(tmp_path / "many.lammpstrj", frames)
    r = HoleVelocity(GrainTrajectory(tmp_path / "many.lammpstrj", geometry=GEO)).run().results
    e = r.residence_vy_error
    assert e.mean == r.residence_vy and r.n_samples == n_in
    assert e.error == pytest.approx(0.5 / math.sqrt(n_in), rel=0.3)
    assert r.number_density_error.mean == pytest.approx(r.number_density)
