"""The committed coverage benchmark is reproducible from its own committed rows.

validation/results/coverage.json holds the replica statistics of every set; coverage_<set>.csv (one row per
run), coverage_<set>_prefixes.csv, coverage_beverloo_small_k.csv (one row per seed set) and
coverage_target_emulated.csv hold the numbers they were computed from. Each replica check of the JSON
is recomputed here from those rows with the package's one implementation
(``silo_lmp.analysis.replicas.replica_stats``, through validation/coverage.py's dict) and must match:
counts and goals exactly, every other number within the rounding of the CSVs (six significant digits).
Sets whose rows do not allow it are named in ``NOT_FROM_ROWS`` (the split-halves tests need per-block
values, which the CSVs do not hold).
"""

import csv
import importlib.util
import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[1]
RESULTS = REPO / "validation" / "results"
_spec = importlib.util.spec_from_file_location("coverage_validation_results", REPO / "validation" / "coverage.py")
cov = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = cov
_spec.loader.exec_module(cov)

COMMITTED = json.loads((RESULTS / "coverage.json").read_text())
#: what the JSON has that the committed rows cannot reproduce (per-block values are not in the CSVs)
NOT_FROM_ROWS = ("halves_flux", "halves_vy")
#: the CSVs keep 6 significant digits: a flux of 59.1167 is known to 5e-5, its sd of 0.3 to ~1e-4 relative
RTOL = 2e-3
ATOL = 2e-4


def _rows(name: str) -> list[dict]:
    with open(RESULTS / name, newline="") as fh:
        return list(csv.DictReader(fh))


def _f(r, key) -> float:
    v = r.get(key, "")
    return float(v) if v not in ("", None) else math.nan


def _measured(rows):
    return [r for r in rows if r.get("flux") not in ("", None)]


def _same(committed: dict, fresh: dict, where: str) -> None:
    assert fresh.get("n") == committed["n"], where
    for key, want in committed.items():
        got = fresh[key]
        if isinstance(want, bool) or isinstance(want, int) and key in ("n", "n_cover", "dof", "blocks"):
            assert got == want, f"{where}.{key}: {got} != {want}"
        elif key == "excess_sd" and isinstance(want, float):
            # sqrt(sd^2 - <e^2>): near zero a rounding of sd^2 is amplified; compare the variances on the sd^2 scale
            assert math.isclose(got ** 2, want ** 2, abs_tol=4 * RTOL * committed["sd"] ** 2), \
                f"{where}.{key}: {got} != {want}"
        elif isinstance(want, (int, float)):
            assert math.isclose(got, want, rel_tol=RTOL, abs_tol=ATOL), f"{where}.{key}: {got} != {want}"


def _stats(rows, value, error):
    return cov.replica_stats([_f(r, value) for r in rows], [_f(r, error) for r in rows])


FLUX_SETS = [n for n, s in COMMITTED["sets"].items() if "prefixes" in s]


def test_the_committed_json_has_the_sets_of_the_benchmark():
    assert set(FLUX_SETS) == {"small", "default", "default_file", "default_long", "default_t2e4", "default_file_t2e4"}
    assert {"beverloo_small", "target"} <= set(COMMITTED["sets"])


@pytest.mark.parametrize("name", FLUX_SETS)
def test_flux_sets_recomputed_from_their_rows(name):
    s = COMMITTED["sets"][name]
    rows = _measured(_rows(f"coverage_{name}.csv"))
    assert len(rows) == s["n_measured"]
    for q, (v, e) in {"flux": ("flux", "flux_error"), "flux_block_sem": ("flux", "flux_block_sem"),
                      "vy": ("vy", "vy_error"), "abs_vx": ("abs_vx", "abs_vx_error")}.items():
        _same(s[q], _stats(rows, v, e), f"{name}.{q}")
    pre = _measured(_rows(f"coverage_{name}_prefixes.csv"))
    for key, st in s["prefixes"].items():
        k = int(key)
        rs = [r for r in pre if int(r["blocks"]) == k] or [r for r in rows if int(r["n_blocks"]) == k]
        fresh = {**_stats(rs, "flux", "flux_error"), "blocks": k,
                 "run_time": float(np.median([_f(r, "window_time") for r in rs]))}
        _same(st, fresh, f"{name}.prefixes.{key}")
        _same(s["vy_prefixes"][key], {**_stats(rs, "vy", "vy_error"), "blocks": k}, f"{name}.vy_prefixes.{key}")


def test_beverloo_sweep_recomputed_from_its_rows():
    s = COMMITTED["sets"]["beverloo_small"]
    ks = _rows("coverage_beverloo_small_k.csv")
    assert len(ks) == s["n_seed_sets"]
    for name in ("formal", "scaled", "jackknife", "range", "headline"):
        _same(s[f"k_vs_{name}"], _stats(ks, "k", f"k_{name}"), f"beverloo_small.k_vs_{name}")
    rows = _measured(_rows("coverage_beverloo_small.csv"))
    z2 = dof = nc = nt = 0
    for hole, st in s["flux_per_hole"].items():
        fresh = _stats([r for r in rows if float(r["hole"]) == float(hole)], "flux", "flux_error")
        _same(st, fresh, f"beverloo_small.flux_per_hole.{hole}")
        z2, dof, nc, nt = z2 + fresh["chi2"], dof + fresh["dof"], nc + fresh["n_cover"], nt + fresh["n"]
    pooled = s["flux_pooled"]
    assert (pooled["dof"], pooled["n"]) == (dof, nt)
    assert pooled["chi2"] == pytest.approx(z2, rel=RTOL) and pooled["coverage"] == pytest.approx(nc / nt)


def test_target_set_recomputed_from_its_rows():
    s = COMMITTED["sets"]["target"]
    rows = _measured(_rows("coverage_target.csv"))
    _same(s["flux"], _stats(rows, "flux", "flux_error"), "target.flux")
    _same(s["vy"], _stats(rows, "vy", "vy_error"), "target.vy")
    em = _rows("coverage_target_emulated.csv")
    _same(s["emulated_on_fixed_runs"]["stopped_runs"], _stats(em, "flux_stop", "error_stop"),
          "target.emulated_on_fixed_runs.stopped_runs")
    fixed = _measured(_rows("coverage_small.csv"))
    d = cov.paired_difference([_f(r, "flux") for r in sorted(rows, key=lambda r: int(r["seed"]))],
                              [_f(r, "flux") for r in sorted(fixed, key=lambda r: int(r["seed"]))])
    assert d["difference"] == pytest.approx(s["flux_minus_fixed_paired"]["difference"], rel=RTOL, abs=ATOL)
    assert d["error"] == pytest.approx(s["flux_minus_fixed_paired"]["error"], rel=RTOL)


def test_every_replica_check_of_the_json_is_recomputed_here():
    """A replica check (a dict with a ratio) added to coverage.json must be added to this file's tests."""
    covered = {"flux", "flux_block_sem", "vy", "abs_vx", "prefixes", "vy_prefixes", "k_vs_formal", "k_vs_scaled",
               "k_vs_jackknife", "k_vs_range", "k_vs_headline", "flux_per_hole", "stopped_runs"}

    def walk(d, path):
        for k, v in d.items():
            if isinstance(v, dict):
                if "ratio" in v and not (set(path) | {k}) & covered:
                    yield ".".join(path + [k])
                yield from walk(v, path + [k])

    missing = [p for p in walk(COMMITTED["sets"], []) if not any(x in p for x in NOT_FROM_ROWS)]
    assert missing == []
