"""Exit events, flux blocks and time-series statistics against known answers and direct numpy."""

import numpy as np
import pytest

from silo_lmp.analysis import (ExitEvents, ExitLogError, ExitsFromDump, GrainTrajectory, block_average,
                               detect_equilibration, error_vs_length, measure_flux, read_exit_log,
                               statistical_inefficiency, write_dump, write_exit_log)
from silo_lmp.analysis.statistics import series_error

DT = 1.0e-3


def stream_frames(n_cols=4, per_col=30, spacing=0.8, v=2.5, every=20, n_frames=150, bottom=-1.0):
    """Grains falling at constant speed v in columns; a grain reaching y = bottom jumps up by one period.

    Column c is offset by c * spacing / n_cols so crossings interleave. The flux through
    y = 0 is exactly n_cols * v / spacing grains per unit time; grain i of column c
    crosses y = 0 at t = (y0 - 0) / v + k * period / v.
    """
    period = per_col * spacing
    y0 = np.concatenate([np.arange(per_col) * spacing + 0.1 + c * spacing / n_cols for c in range(n_cols)])
    x0 = np.repeat(np.arange(n_cols) * 1.5 + 1.0, per_col)
    n = y0.size
    frames = []
    for k in range(n_frames):
        t = k * every * DT
        y = bottom + np.mod(y0 - v * t - bottom, period)
        frames.append({"step": k * every, "box": ((0.0, 8.0), (-3.0, period + 1.0), (-0.5, 0.5)),
                       "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n), "x": x0, "y": y, "z": np.zeros(n),
                                 "vx": np.full(n, 0.2), "vy": np.full(n, -v), "vz": np.zeros(n)}})
    return frames, y0, period, n_cols * v / spacing


def expected_crossings(y0, period, v, t0, t1):
    """All crossing times of y = 0 in [t0, t1): t = y0/v + k period / v."""
    out = []
    for y in y0:
        t = y / v
        while t < t1:
            if t >= t0:
                out.append(t)
            t += period / v
    return np.sort(out)


@pytest.mark.parametrize("bottom", [-1.0, -0.02])
def test_uniform_stream_exit_times(tmp_path, bottom):
    """bottom=-1: every crossing is seen (y >= 0 then y < 0); bottom=-0.02: most are hidden by the jump."""
    v = 2.5
    frames, y0, period, flux = stream_frames(v=v, bottom=bottom)
    p = tmp_path / "s.lammpstrj"
    write_dump(p, frames)
    tr = GrainTrajectory(p, dt=DT)
    ex = ExitsFromDump(tr, base_y=0.0, grain_diameter=1.0, gravity=None, jump=5.0).run()
    ev = ex.results.events
    t0, t1 = tr.times[0], tr.times[-1]
    want = expected_crossings(y0, period, v, t0, t1)
    # a crossing in the last interval is not seen when it would be hidden by a later jump; compare inside
    got = ev.window(t0, t1 - 0.02 * 2).time
    ref = want[want < t1 - 0.04]
    assert got.size == ref.size
    # float32 positions -> crossing times good to ~1e-5 / v
    np.testing.assert_allclose(got, ref, atol=1e-4)
    np.testing.assert_allclose(ev.vy, -v, atol=1e-5)
    if bottom > -0.1:
        assert ex.results.n_jump_exits > 0
    else:
        assert ex.results.n_jump_exits == 0
    assert ev.window(t0, t1).time.size / (t1 - t0) == pytest.approx(flux, rel=0.05)


def test_exit_log_roundtrip_and_errors(tmp_path):
    ev = ExitEvents(np.array([10.0, 20.0]), np.array([0.01, 0.02]), np.array([3, 4]), np.array([1.0, 2.0]),
                    np.array([0.1, -0.2]), np.array([-3.0, -4.0]))
    p = tmp_path / "exits.log"
    write_exit_log(p, ev)
    back = read_exit_log(p, DT)
    np.testing.assert_array_equal(back.id, [3, 4])
    np.testing.assert_allclose(back.time, [0.01, 0.02])
    bad = tmp_path / "bad.log"
    bad.write_text("step id x vx vy\n")
    with pytest.raises(ExitLogError, match="line 1"):
        read_exit_log(bad, DT)
    bad.write_text(p.read_text() + "30 5 1.0 0.2\n")
    with pytest.raises(ExitLogError, match="line 5: 4 fields"):
        read_exit_log(bad, DT)


def _poisson_events(rate_fn, t1, seed):
    """Inhomogeneous Poisson events by thinning (rate_fn <= rate max)."""
    rng = np.random.default_rng(seed)
    rmax = 30.0
    t = np.sort(rng.uniform(0, t1, rng.poisson(rmax * t1)))
    t = t[rng.uniform(0, rmax, t.size) < rate_fn(t)]
    n = t.size
    return ExitEvents(t / DT, t, np.arange(n), rng.uniform(-3, 3, n), rng.normal(0, 0.5, n), rng.normal(-5, 1, n))


def test_measure_flux_blocks_equal_direct_numpy():
    ev = _poisson_events(lambda t: 20.0 * np.ones_like(t), 120.0, seed=4)
    r = measure_flux(ev, 0.0, 120.0, DT, steady=7.0)  # paper blocks: 10 x 1e4 steps = 100 time units
    edges = 7.0 + 10.0 * np.arange(11)
    counts = np.histogram(ev.time, edges)[0]
    f = counts / 10.0
    assert r.flux.n_blocks == 10
    assert r.flux.mean == pytest.approx(f.mean(), rel=1e-12)
    assert r.flux.std == pytest.approx(f.std(ddof=1), rel=1e-12)
    assert r.flux.sem == pytest.approx(f.std(ddof=1) / np.sqrt(10), rel=1e-12)
    k = np.digitize(ev.time, edges) - 1
    vy = [ev.vy[k == i].mean() for i in range(10)]
    assert r.vy.mean == pytest.approx(np.mean(vy), rel=1e-12)
    inwin = (ev.time >= 7.0) & (ev.time < 107.0)
    assert r.mean_abs_vx == pytest.approx(np.abs(ev.vx[inwin]).mean(), rel=1e-12)
    assert r.n_exits == inwin.sum()
    with pytest.raises(ValueError, match="too short"):
        measure_flux(ev, 0.0, 120.0, DT, steady=115.0)


def test_transient_is_discarded():
    """Flux ramps up as 20 (1 - exp(-t/tau)) after opening; what is kept must be steady within its error.

    The bias left by starting at t0 is the remaining deficit 20 tau exp(-t0/tau) spread over the
    measured window; the detector must cut enough for it to be below one standard error, and must
    cut something (the ramp is long: tau = 4 time units, 8 fine bins).
    """
    tau, rate, t1 = 4.0, 20.0, 120.0
    ev = _poisson_events(lambda t: rate * (1 - np.exp(-t / tau)), t1, seed=11)
    for method in ("chodera", "mser"):
        r = measure_flux(ev, 0.0, t1, DT, block_steps=8000, method=method, sample_steps=500)
        bias = rate * tau * np.exp(-r.t_steady / tau) / (r.t_end - r.t_steady)
        assert r.t_steady > 0.0, method
        assert bias < r.flux.sem, (method, r.t_steady, bias, r.flux.sem)
        assert abs(r.flux.mean - rate) < 3 * r.flux.sem + bias, method
    # keeping the transient (no detection) biases the mean by rate * tau / window = 0.67 > sem
    r0 = measure_flux(ev, 0.0, t1, DT, block_steps=12000, steady=None)
    assert rate * tau / (r0.t_end - r0.t_steady) > r.flux.sem


def test_statistical_inefficiency_ar1():
    """AR(1) with coefficient phi has g = (1 + phi) / (1 - phi)."""
    rng = np.random.default_rng(0)
    phi, n = 0.8, 100_000
    e = rng.normal(size=n)
    x = np.empty(n)
    x[0] = e[0]
    for i in range(1, n):
        x[i] = phi * x[i - 1] + e[i]
    g = statistical_inefficiency(x)
    assert g == pytest.approx((1 + phi) / (1 - phi), rel=0.1)  # 10%: estimator noise at n = 1e5
    assert statistical_inefficiency(rng.normal(size=5000)) == pytest.approx(1.0, abs=0.2)


def test_error_curve_white_noise_and_block_average():
    rng = np.random.default_rng(1)
    x = rng.normal(3.0, 2.0, 4000)
    c = error_vs_length(x, sample_time=0.5, wall_per_time=2.0)
    assert c.sem[-1] == pytest.approx(x.std(ddof=1) * np.sqrt(c.g / x.size), rel=1e-12)
    assert c.sem[-1] == series_error(x).error   # the curve ends on the headline error
    np.testing.assert_allclose(c.wall_time, c.run_time * 2.0)
    # ~ sigma / sqrt(n) at every length: each point is its own estimate now (no longer one g for all
    # lengths), whose noise is ~20 % at n ~ 100, so the check is on the mean over 40 seeds (3 sd of
    # that mean: 0.1) at lengths >= 100, about 1.05: blocking's conservative plateau reading (the
    # largest SE down to 16 blocks) is biased up by a few percent for white noise
    ratios = []
    for seed in range(40):
        y = np.random.default_rng(100 + seed).normal(3.0, 2.0, 4000)
        cy = error_vs_length(y, sample_time=0.5)
        ratios.append((cy.sem * np.sqrt(cy.length) / 2.0)[cy.length >= 100])
    np.testing.assert_allclose(np.mean(ratios, axis=0), 1.05, atol=0.1)
    b = block_average(x, 10)
    np.testing.assert_allclose(b.block_values, x.reshape(10, -1).mean(axis=1))
    with pytest.raises(ValueError):
        detect_equilibration(x[:5])


def test_grain_bouncing_at_the_base_counts_once(tmp_path):
    """Like the recycler's log: one exit per pass; counted again only after rising > rearm above the base."""
    ys = [1.0, -0.2, 0.3, -0.3, 3.0, -0.5, -1.0]   # down, bounce (< rearm = 2), down, up (> rearm), down
    frames = [{"step": 10 * k, "box": ((0, 10), (-5, 10), (-0.5, 0.5)),
               "atoms": {"id": [1], "type": [1], "x": [5.0], "y": [y], "z": [0.0], "vx": [0.0], "vy": [-1.0],
                         "vz": [0.0]}} for k, y in enumerate(ys)]
    write_dump(tmp_path / "b", frames)
    ev = ExitsFromDump(GrainTrajectory(tmp_path / "b", dt=DT), 0.0, 1.0, jump=5.0).run().results.events
    np.testing.assert_allclose(ev.step, [10 * (1.0 / 1.2), 40 + 10 * (3.0 / 3.5)], rtol=1e-5)  # float32 y


def test_trajectory_carries_geometry_and_time_step(tmp_path):
    """An analysis of a trajectory opened with its geometry needs no geometry or dt arguments: the same
    events as with every argument given by hand; the events carry dt into measure_flux."""
    from silo_lmp.analysis import open_trajectory
    from silo_lmp.run_folder import RunGeometry

    frames, *_ = stream_frames()
    p = tmp_path / "s.lammpstrj"
    write_dump(p, frames)
    dt = 2.0e-3                          # not the reader's default: must come from the geometry
    geo = RunGeometry("disk", 1.0, 0.0, 0.5, 7.5, 0.0, 8.0, gravity=None, dt=dt)
    tr = open_trajectory(p, geo)
    assert tr.geometry is geo and tr.dt == dt and tr.times[1] == pytest.approx(20 * dt)
    ev = ExitsFromDump(tr).run().results.events
    by_hand = ExitsFromDump(GrainTrajectory(p, dt=dt), base_y=0.0, grain_diameter=1.0).run().results.events
    np.testing.assert_array_equal(ev.time, by_hand.time)
    assert ev.dt == dt and len(ev) > 20
    t0, t1 = tr.times[0], tr.times[-1]
    a = measure_flux(ev, t0, t1, block_steps=200, sample_steps=50, steady=None)
    b = measure_flux(ev, t0, t1, dt, block_steps=200, sample_steps=50, steady=None)
    assert a.flux.mean == b.flux.mean and a.block_time == pytest.approx(200 * dt)
    with pytest.raises(ValueError, match="give base_y, grain_diameter"):
        ExitsFromDump(GrainTrajectory(p))
    bare = ExitEvents(ev.step, ev.time, ev.id, ev.x, ev.vx, ev.vy)
    with pytest.raises(ValueError, match="carry no time step"):
        measure_flux(bare, t0, t1)


def test_an_exit_on_a_block_edge_counts_in_the_block_it_opens():
    """Exit log steps are integers; blocks start at integer steps. time = step * dt and the edges
    (start + k * block time) are rounded products, so an exit at the very step of an edge must still
    land in the block that starts there (half-open blocks in steps), as an integer histogram puts it."""
    rng = np.random.default_rng(7)
    # 1001 * dt + 1000 * dt > 2001 * dt in floating point: the first edges are such rounded ones
    opened, transient, block, nb = 1, 1000, 1000, 8
    start = opened + transient
    edges_steps = start + block * np.arange(nb + 1)
    steps = np.sort(np.concatenate([rng.integers(opened, edges_steps[-1] + 500, 400), edges_steps[:-1],
                                    edges_steps[1:-1] - 1]))
    n = steps.size
    ev = ExitEvents(steps.astype(float), steps * DT, np.arange(n), np.zeros(n), np.zeros(n), -np.ones(n), dt=DT)
    r = measure_flux(ev, opened * DT, (edges_steps[-1] + 500) * DT, DT, block_steps=block, n_blocks=nb,
                     steady=start * DT, sample_steps=100)
    counts = np.histogram(steps, edges_steps)[0]
    assert list(r.flux.block_values) == pytest.approx(list(counts / (block * DT)), rel=1e-12)
