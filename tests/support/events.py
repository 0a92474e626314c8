"""Synthetic exit events for tests of the flux measurement, its printers and its figures."""

import numpy as np

from silo_lmp.analysis import ExitEvents

#: time step of the synthetic events
DT = 1e-3


def poisson_events(seed=0, rate=20.0, t1=30.0, dt=DT) -> ExitEvents:
    """Poisson exits at ``rate`` per time unit over [0, t1): x uniform in [-3, 3], v_x ~ N(0, 0.5),
    v_y ~ N(-5, 1); fixed seed."""
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, t1, rng.poisson(rate * t1)))
    n = t.size
    return ExitEvents(t / dt, t, np.arange(n), rng.uniform(-3, 3, n), rng.normal(0, 0.5, n), rng.normal(-5, 1, n),
                      dt=dt)
