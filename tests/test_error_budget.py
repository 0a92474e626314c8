"""The fit error against campaign time (``analysis.error_budget.prefix_fits``) on synthetic sweeps whose
answer is known: Poisson exits at the 2D Beverloo rate C (D - k d)^(3/2) (C = 4.2, k = 2.1, d = 1, holes
D = 5..10, ten blocks of 1e4 steps of dt 1e-3; fixed seeds).

* Each prefix of a run is measured as a run of that length measures itself (``flux.prefix_flux`` ==
  ``measure_flux`` on the first n blocks; the whole run gives its own ``FluxResult``), and the last prefix's
  fit is the set's Beverloo fit weighted by the runs' ``flux_error`` (not the block SEMs).
* The fits' errors are honest: over 40 synthetic sweeps the sd of k at the shortest prefix (2 blocks) and at
  the full length agrees with the mean formal error (the 3/2 law is exact here, chi2/dof ~ 1) within 25 %
  (the sd of 40 values is known to 11 %; the mean error to a few %), and the headline is never below it.
"""

import math
from types import SimpleNamespace

import numpy as np
import pytest

from silo_lmp.analysis import ExitEvents, fit_beverloo, measure_flux
from silo_lmp.analysis.error_budget import prefix_fits
from silo_lmp.analysis.flux import prefix_flux

DT, STEPS, BLOCK = 1e-3, 100_000, 10_000
C, K = 4.2, 2.1
HOLES = (5.0, 6.0, 7.0, 8.0, 9.0, 10.0)


class _Key(dict):
    def __getattr__(self, name):
        return self[name]


def _run(D, rng):
    rate = C * (D - K) ** 1.5
    t = np.sort(rng.uniform(0.0, STEPS * DT, rng.poisson(rate * STEPS * DT)))
    ev = ExitEvents(t / DT, t, np.arange(t.size), np.zeros(t.size), np.zeros(t.size), np.full(t.size, -5.0), "log", DT)
    fr = measure_flux(ev, 0.0, STEPS * DT, DT, block_steps=BLOCK, n_blocks=10, steady=None)
    m = SimpleNamespace(name=f"D{D:g}", flux=fr, geometry=SimpleNamespace(dt=DT, hole=D, grain_diameter=1.0),
                        key=_Key(wall_per_step=1e-4, settle_steps=0), transient_steps=0, block_steps=BLOCK)
    return m, ev


def _sweep(seed):
    rng = np.random.default_rng(seed)
    runs = [_run(D, rng) for D in HOLES]
    evs = {m.name: ev for m, ev in runs}
    return [m for m, _ in runs], evs


def test_a_prefix_is_measured_as_a_run_of_that_length():
    ms, evs = _sweep(1)
    m, ev = ms[2], evs[ms[2].name]
    fr = m.flux
    p3 = prefix_flux(ev, fr, 3)
    direct = measure_flux(ev, 0.0, 3 * BLOCK * DT, DT, block_steps=BLOCK, n_blocks=3, steady=None)
    assert p3.flux.n_blocks == 3 and p3.flux.mean == pytest.approx(np.mean(fr.flux.block_values[:3]), rel=1e-12)
    assert p3.flux_error.error == direct.flux_error.error
    assert p3.flux_error.error > 1.5 * fr.flux_error.error          # sqrt(10 / 3) = 1.8 for Poisson exits
    assert prefix_flux(ev, fr, 10).flux_error.error == fr.flux_error.error
    with pytest.raises(ValueError, match="n_blocks must be an integer from 2"):
        prefix_flux(ev, fr, 11)


def test_prefix_fits_are_weighted_by_the_runs_honest_errors_and_carry_the_full_uncertainty():
    ms, evs = _sweep(2)
    rows = prefix_fits(ms, 1.0, 5.0, 5, events=lambda m: evs[m.name])
    assert [r["fraction"] for r in rows] == [0.2, 0.4, 0.6, 0.8, 1.0]
    assert [r["blocks_min"] for r in rows] == [2, 4, 6, 8, 10] and all(r["weights"] == "flux_error" for r in rows)
    full = fit_beverloo([m.geometry.hole for m in ms], [m.flux.flux.mean for m in ms],
                        [m.flux.flux_error.error for m in ms], 1.0, 5.0, n_bootstrap=0)
    last = rows[-1]
    assert last["k"] == full.params["k"] and last["k_err"] == full.errors["k"]
    assert last["k_uncertainty"] == full.uncertainty["k"].to_dict()
    sem = fit_beverloo([m.geometry.hole for m in ms], [m.flux.flux.mean for m in ms],
                       [m.flux.flux.sem for m in ms], 1.0, 5.0, n_bootstrap=0)
    assert last["k_formal"] != sem.uncertainty["k"].formal          # not the block-SEM weights
    for r in rows:
        u = r["k_uncertainty"]
        assert set(u) == {"formal", "scaled", "resampled", "range", "headline", "method_of_headline"}
        assert r["k_err"] == u["headline"] == max(v for k, v in u.items() if k in ("formal", "scaled", "resampled",
                                                                                     "range") and v is not None)
        assert math.isfinite(r["chi2_dof"]) and 0 <= r["p_value"] <= 1
    assert rows[0]["k_formal"] > 1.8 * rows[-1]["k_formal"]          # sqrt(5) for Poisson exits
    assert rows[0]["wall_s"] < rows[-1]["wall_s"]


def test_prefix_fit_errors_cover_the_scatter_of_k_over_synthetic_sweeps():
    ks = {0.2: [], 1.0: []}
    formal = {0.2: [], 1.0: []}
    for seed in range(100, 140):
        ms, evs = _sweep(seed)
        for r in prefix_fits(ms, 1.0, 5.0, 5, events=lambda m: evs[m.name]):
            if r["fraction"] in ks:
                ks[r["fraction"]].append(r["k"])
                formal[r["fraction"]].append(r["k_formal"])
                assert r["k_err"] >= r["k_formal"]
    for f in ks:
        sd, e = np.std(ks[f], ddof=1), np.mean(formal[f])
        assert sd / e == pytest.approx(1.0, abs=0.25), (f, sd, e)
        assert np.mean(ks[f]) == pytest.approx(K, abs=3 * sd / math.sqrt(len(ks[f])))
