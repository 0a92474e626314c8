"""Single-pass curves (Figs. 16-17): every exit of the run is in a bin, the last step included."""

import numpy as np
import pytest

from silo_lmp.analysis import ExitEvents, flux_series, single_pass_curve

DT = 1.0e-3


def events(steps, vy=None):
    steps = np.asarray(steps, float)
    n = steps.size
    vy = -np.arange(1, n + 1, dtype=float) if vy is None else np.asarray(vy, float)
    return ExitEvents(steps, steps * DT, np.arange(n), np.zeros(n), np.zeros(n), vy, dt=DT)


@pytest.mark.parametrize("opened, final, bin_steps", [(2000, 5000, 250), (1, 3001, 100), (777, 2777, 500),
                                                      (2000, 5100, 250)])
def test_an_exit_at_the_last_step_is_counted(opened, final, bin_steps):
    """Exits at the opening, on interior bin edges and at exactly the run's last step (the case that was
    dropped: with (final - opened) a multiple of the bin the last step is the last bin's right edge,
    and time = step * dt, edge = t_open + k * bin are rounded products): the area under the flux curve
    equals the number of exits, and the last exit's vy is in the last bin."""
    rng = np.random.default_rng(3)
    steps = np.sort(np.concatenate([[opened], rng.integers(opened, final, 37), opened + bin_steps * np.arange(1, 4),
                                    [final, final]]))
    ev = events(steps)
    c = single_pass_curve(ev, 10.0, opened * DT, final * DT, bin_steps * DT)
    widths = np.diff(c.series.edges)
    assert np.sum(c.flux * widths) == pytest.approx(steps.size, abs=1e-9)
    # the scaled curve keeps the area (flux D^-3/2 against t D^3/2)
    assert np.sum(c.scaled_flux * widths * 10.0**1.5) == pytest.approx(steps.size, abs=1e-9)
    # the two exits at the last step are in the last bin, with their vy
    lo = c.series.edges[-2]
    in_last = ev.time >= lo - 1e-12
    assert c.series.counts[-1] == np.sum(in_last) >= 2
    assert c.vy[-1] == pytest.approx(np.mean(ev.vy[in_last]))


def test_hand_computed_bins():
    """Bins of 1 time unit from t = 0 to t = 3: exits at t = 0, 0.5, 1, 2.999, 3 -> counts 2, 1, 2."""
    ev = events([0, 500, 1000, 2999, 3000], vy=[-1, -2, -3, -4, -6])
    c = single_pass_curve(ev, 4.0, 0.0, 3.0, 1.0)
    assert list(c.series.counts) == [2, 1, 2]
    assert list(c.vy) == [-1.5, -3.0, -5.0]
    assert list(c.time) == [0.5, 1.5, 2.5]
    assert list(c.scaled_flux) == pytest.approx([2 / 8, 1 / 8, 2 / 8])
    assert list(c.scaled_time) == pytest.approx([4.0, 12.0, 20.0])


def test_half_open_blocks_are_unchanged():
    """flux_series without closed_last keeps the blocks half-open: an exit at the last edge belongs to
    the next block (the measurement's blocks follow one another)."""
    ev = events([0, 1000, 2000])
    assert list(flux_series(ev, [0.0, 1.0, 2.0]).counts) == [1, 1]
    assert list(flux_series(ev, [0.0, 1.0, 2.0], closed_last=True).counts) == [1, 2]
