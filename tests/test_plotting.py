"""Every plotting function renders headless, takes ax=None and returns the Axes (or the one given)."""

import io

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from silo_lmp import plotting
from silo_lmp.analysis import (ExitEvents, fit_beverloo, fit_exit_velocity, fit_linear,
                               measure_flux, single_pass_curve, strata)
from silo_lmp.analysis.stress_snapshot import StressSnapshot

DT = 1e-3


def _render(ax):
    assert isinstance(ax, Axes)
    buf = io.BytesIO()
    ax.figure.savefig(buf, format="png")
    assert buf.getvalue()[:4] == b"\x89PNG"


def _events(seed=0, rate=20.0, t1=30.0):
    rng = np.random.default_rng(seed)
    t = np.sort(rng.uniform(0, t1, rng.poisson(rate * t1)))
    n = t.size
    return ExitEvents(t / DT, t, np.arange(n), rng.uniform(-3, 3, n), rng.normal(0, 0.5, n), rng.normal(-5, 1, n))


def _given_ax():
    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def test_flux_and_error_plots():
    r = measure_flux(_events(), 0.0, 30.0, DT, block_steps=2500)
    _render(plotting.plot_flux_series(r.series, r))
    _render(plotting.plot_error_curve(r.error))
    ax = _given_ax()
    assert plotting.plot_flux_series(r.series, ax=ax) is ax
    with pytest.raises(ValueError, match="wall time"):
        plotting.plot_error_curve(r.error, x="wall_time")


def test_beverloo_plots():
    D = np.arange(3.0, 15.0)
    y = 1.5 * (D - 2.0) ** 1.5
    e = 0.05 * y + 0.1
    f = fit_beverloo(D, y, e, n_bootstrap=0)
    free = fit_beverloo(D, y, e, exponent=None, n_bootstrap=0)
    _render(plotting.plot_flux_vs_hole(D, y, e, f, free))
    _render(plotting.plot_flux_vs_hole(D, y, e, f, scale_by_d=True))
    vy = -2 * np.sqrt(D - 2.0)
    _render(plotting.plot_exit_vy(D, vy, None, fit_exit_velocity(D, vy, None, k=f.params["k"])))
    _render(plotting.plot_exit_vx(D, 0.1 * D, None, fit_linear(D, 0.1 * D + 0.01 * np.sin(D))))
    ax = _given_ax()
    assert plotting.plot_exit_vy(D, vy, ax=ax) is ax


def test_map_and_velocity_plots():
    xc, yc = np.linspace(0.5, 9.5, 10), np.linspace(0.5, 19.5, 20)
    X, Y = np.meshgrid(xc, yc, indexing="ij")
    f = 20 - Y + 0.1 * X
    _render(plotting.plot_map(f, xc, yc, label="pressure", empty_mask=X > 9))
    v = np.stack([np.zeros_like(X), -np.ones_like(Y)], axis=-1)
    _render(plotting.plot_velocity(v, xc, yc, every=2))
    with pytest.raises(ValueError, match="no finite"):
        plotting.plot_map(np.full_like(f, np.nan), xc, yc)


def test_pressure_snapshot_paths_single_pass_plots():
    y = np.linspace(0.5, 19.5, 20)
    prof = {"depth": 20 - y, "p_total": 0.8 * (20 - y), "p_wall": 0.7 * (20 - y)}
    _render(plotting.plot_pressure_depth([prof, {**prof, "p_wall": None}], labels=["W=10", "W=20"]))
    rng = np.random.default_rng(1)
    x, yy = rng.uniform(0, 10, 50), rng.uniform(0, 10, 50)
    w = rng.exponential(1.0, 50)
    snap = StressSnapshot(100, np.arange(50), x, yy, w, 1.6 * w.mean(), w > 1.6 * w.mean())
    _render(plotting.plot_stress_snapshot(snap, 1.1225, walls=(np.zeros(5), np.arange(5.0))))
    _render(plotting.plot_strata(x, yy, strata(yy, 4, 0, 10), n_strata=4))
    curves = [single_pass_curve(_events(seed=s, rate=r), D, 0.0, 30.0, 1.0) for s, (r, D) in
              enumerate([(10.0, 6.0), (20.0, 10.0)])]
    _render(plotting.plot_scaled_flux(curves))
    _render(plotting.plot_vy_time(curves))


def test_paths_plot(tmp_path):
    from silo_lmp.analysis import GrainPaths, GrainTrajectory, write_dump

    n = 5
    frames = []
    for k in range(6):
        y = 1.0 - 0.5 * k + 2.0 * np.arange(n)
        y = np.where(y < 0, y + 10, y)  # a jump: must be cut, not drawn
        frames.append({"step": k, "box": ((0, 10), (0, 20), (-0.5, 0.5)),
                       "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n), "x": np.arange(n) + 0.5, "y": y,
                                 "z": np.zeros(n), "vx": np.zeros(n), "vy": np.zeros(n), "vz": np.zeros(n)}})
    write_dump(tmp_path / "p", frames)
    gp = GrainPaths(GrainTrajectory(tmp_path / "p")).run()
    segs = gp.segments(jump=2.0)
    assert all(np.max(np.hypot(*np.diff(s, axis=0).T)) <= 2.0 for s in segs)
    assert len(segs) == n + 1  # the first grain's path is cut once at its jump
    _render(plotting.plot_paths(gp, jump=2.0))
