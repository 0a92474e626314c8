"""The analyses of the friction experiments (docs/friction.md) against independent calculations:
the Janssen fit on synthetic profiles (known p_inf, lambda; the hydrostatic limit), the side-wall
profile on a synthetic wall whose force per length is known, and the clogging statistics
(intervals between kicks, Kaplan-Meier jam probability, exponential tail) on hand-made and
sampled data. Fixed seeds; no LAMMPS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from silo_lmp.analysis.clogging import ccdf, exponential_tail, intervals, jam_probability, mean_size
from silo_lmp.analysis.janssen import SATURATION_DEPTHS, fit_janssen, hydrostatic_slope, janssen, side_wall_profile
from silo_lmp.run_folder import RunGeometry

#: synthetic noise (absolute, force per length) and the number of standard errors a fitted
#: value may miss the truth by (a fit that is wrong by more fails; 3 sigma: 0.3 % false alarms)
NOISE, Z = 0.5, 3.0


def test_janssen_fit_recovers_p_inf_and_lambda():
    rng = np.random.default_rng(14)
    h = np.arange(1.0, 60.0, 2.0)
    p = janssen(h, 80.0, 15.0) + rng.normal(0, NOISE, h.size)
    f = fit_janssen(h, p, sigma=np.full(h.size, NOISE))
    assert abs(f.p_inf - 80.0) <= Z * f.p_inf_err and abs(f.lam - 15.0) <= Z * f.lam_err
    assert f.lam_err < 0.05 * f.lam and f.saturated
    assert 0.3 < f.chi2_dof < 2.0


def test_janssen_fit_of_a_hydrostatic_line_is_not_saturated():
    rng = np.random.default_rng(15)
    h = np.arange(1.0, 40.0, 2.0)
    p = 2.5 * h + rng.normal(0, NOISE, h.size)
    f = fit_janssen(h, p, sigma=np.full(h.size, NOISE))
    assert not f.saturated and f.lam > SATURATION_DEPTHS * h.max()
    assert abs(f.slope - 2.5) <= Z * f.slope_err
    a, da = hydrostatic_slope(h, p)
    assert abs(a - 2.5) <= Z * da


def test_side_wall_profile_sums_the_wall_forces_per_depth_strip():
    """Two walls of disks at spacing 1 whose horizontal force is c (y_s - y) x spacing, i.e. a
    normal stress c h: with three disks per strip of dy = 3 placed symmetrically about its centre,
    the strip sums divided by dy are exactly c h at the strip centres."""
    geo = RunGeometry(grain_model="disk", grain_diameter=1.0, base_y=0.0, hole_lo=-2.0, hole_hi=2.0,
                      x_lo=-5.0, x_hi=5.0, gravity=10.0, dt=1e-3, mass=1.0)
    gx = np.repeat(np.linspace(-4.5, 4.5, 10), 30)
    gy = np.tile(np.arange(0.5, 30.5, 1.0), 10)   # grain centres: top row at 29.5 everywhere
    ys = 29.5
    wy = np.arange(1.0, 40.0, 1.0)
    c = 3.0
    fx = np.where(wy < ys, c * (ys - wy) * 1.0, 0.0)
    walls = {"x": np.concatenate([np.full(wy.size, -5.5), np.full(wy.size, 5.5)]),
             "y": np.concatenate([wy, wy]), "type": np.full(2 * wy.size, 2),
             "fx": np.concatenate([fx, -fx])}
    prof = side_wall_profile({"x": gx, "y": gy}, walls, geo, dy=3.0)
    assert prof.y_surface == pytest.approx(ys)
    inner = prof.depth < ys - 3     # the strips above the last, partial one
    np.testing.assert_allclose(prof.p[inner], c * prof.depth[inner], rtol=1e-12)
    np.testing.assert_allclose(prof.p_left, prof.p_right)


def test_intervals_between_kicks():
    # opened at 100; kicks at 500 and 900; exits; run ended at 1500 while flowing
    exits = [120, 150, 300, 520, 530, 1000, 1100, 1400]
    iv = intervals(exits, [500, 900], 100, 1500, 1e-2, ended_jammed=False)
    assert iv.size.tolist() == [3, 2, 3]
    assert iv.jammed.tolist() == [True, True, False]
    np.testing.assert_allclose(iv.time_to_jam, [2.0, 0.3, 6.0])
    assert iv.avalanche_sizes.tolist() == [3, 2] and iv.failed_kicks == 0
    # a kick that did not restart the flow: an interval without exits
    iv = intervals([120, 950], [500, 700], 100, 1000, 1e-2, ended_jammed=True)
    assert iv.size.tolist() == [1, 0, 1] and iv.failed_kicks == 1 and iv.jammed.all()
    assert iv.avalanche_sizes.tolist() == [1, 1]


def test_jam_probability_is_kaplan_meier():
    # no censoring: the empirical fraction
    t = np.array([1.0, 2.0, 3.0, 4.0])
    assert jam_probability(t, np.ones(4, bool), 2.5) == pytest.approx(0.5)
    # censored at 1.5 (leaves the risk set): S(2.5) = (1 - 1/4)(1 - 1/2) by hand
    t = np.array([1.0, 1.5, 2.0, 3.0])
    assert jam_probability(t, np.array([True, False, True, True]), 2.5) == pytest.approx(1 - 0.75 * 0.5)
    assert jam_probability(t, np.array([True, False, True, True]), 0.5) == 0.0


def test_exponential_tail_recovers_the_scale():
    rng = np.random.default_rng(16)
    s0 = 40.0
    sizes = 1 + np.floor(rng.exponential(s0, 400))   # exponential, discretised: mean excess s0 - 1/2
    f = exponential_tail(sizes, s_min=1)
    assert abs(f.s0 - (s0 - 0.5)) <= Z * f.s0_err and f.n == 400
    assert f.mean == pytest.approx(sizes.mean()) and f.mean_err == pytest.approx(sizes.std(ddof=1) / math.sqrt(400))
    s, frac = ccdf(sizes)
    assert frac[0] == 1.0 and np.all(np.diff(frac) < 0)


def test_mean_size_counts_the_censored_interval():
    # avalanches 3 and 2 ended by jams, then 3 grains of a flow still going: (3 + 2 + 3) / 2
    iv = intervals([120, 150, 300, 520, 530, 1000, 1100, 1400], [500, 900], 100, 1500, 1e-2, ended_jammed=False)
    m = mean_size(iv)
    assert (m.jams, m.exits) == (2, 8) and m.mean == pytest.approx(4.0) and m.err == pytest.approx(4.0 / math.sqrt(2))
    # no jam: only a lower bound, exits / ln(20)
    m = mean_size(intervals([120, 150], [], 100, 1500, 1e-2, ended_jammed=False))
    assert math.isnan(m.mean) and m.lower_95 == pytest.approx(2 / math.log(20.0))


def test_censored_mean_size_recovers_the_exponential_mean():
    """Exponential sizes (mean 30) cut by a fixed budget of grains (the run's length): the
    censored estimate recovers the mean within its error."""
    rng = np.random.default_rng(17)
    sizes = rng.exponential(30.0, 60)
    budget = 900.0
    csum = np.cumsum(sizes)
    done = sizes[csum <= budget]
    exits = np.concatenate([np.arange(1, budget + 1)])   # one exit per step: steps are grain counts
    kicks = np.cumsum(done).astype(int) + 1
    iv = intervals(exits, kicks, 0, int(budget), 1.0, ended_jammed=False)
    m = mean_size(iv)
    assert m.jams == done.size and abs(m.mean - 30.0) <= Z * m.err


def test_side_wall_profile_does_not_alias_against_the_wall_disk_spacing():
    """A uniform wall pressure p0 on disk walls at the granular walls' spacing 0.891 (each disk
    carries p0 x spacing) is p0 in every strip of dy = 2, although strips hold 2 or 3 disks; the
    plain sum / dy jumped between 0.89 p0 and 1.34 p0."""
    geo = RunGeometry(grain_model="disk", grain_diameter=1.0, base_y=0.0, hole_lo=-2.0, hole_hi=2.0,
                      x_lo=-5.0, x_hi=5.0, gravity=10.0, dt=1e-3, mass=1.0)
    gx = np.repeat(np.linspace(-4.5, 4.5, 10), 30)
    gy = np.tile(np.arange(0.5, 30.5, 1.0), 10)
    s, p0 = 0.891, 7.0
    wy = np.arange(0.3, 40.0, s)
    fx = np.where(wy < 29.5, p0 * s, 0.0)
    walls = {"x": np.concatenate([np.full(wy.size, -5.5), np.full(wy.size, 5.5)]),
             "y": np.concatenate([wy, wy]), "type": np.full(2 * wy.size, 2),
             "fx": np.concatenate([fx, -fx])}
    prof = side_wall_profile({"x": gx, "y": gy}, walls, geo, dy=2.0)
    full = prof.depth < 29.5 - 2.0
    np.testing.assert_allclose(prof.p[full], p0, rtol=1e-9)
