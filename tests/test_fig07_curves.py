"""reproduction/fig07_width.py --curves: a subset of the Fig. 7 campaign (only some curves' rows), its rows
merged into the committed table in place of the old ones, and the errors each row is compared with
(series_error's flux_err where the row has it, else the block SEM). No LAMMPS."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
CAMPAIGN = REPO / "campaigns" / "fig07_width.yaml"


@pytest.fixture(scope="module")
def fig07():
    sys.path.insert(0, str(REPO / "reproduction"))
    spec = importlib.util.spec_from_file_location("fig07_width", REPO / "reproduction" / "fig07_width.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.filterwarnings("ignore::silo_lmp.scene.checks.NarrowSiloWarning")   # g at W = 15 d, by design
def test_subset_keeps_only_the_rough_rows_with_their_values(fig07):
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.plan import build_plan

    full = build_plan(load_campaign(CAMPAIGN))
    sub = fig07.subset_campaign(CAMPAIGN, ("r",))
    assert sub.name == "fig07_width_r"
    plan = build_plan(sub)
    assert [r.name for r in plan.runs] == ["r_W20", "r_W30", "r_W40", "r_W60"]
    # the same scenes as in the whole campaign: same hash, so same deck, seed and measurement
    by_name = {r.name: r.hash for r in full.runs}
    assert all(r.hash == by_name[r.name] for r in plan.runs)
    assert sub.measure == load_campaign(CAMPAIGN).measure


def test_bad_curves_name_the_option(fig07):
    with pytest.raises(SystemExit, match="--curves 'r,x'"):
        fig07.parse_curves("r,x")
    assert fig07.parse_curves("r, e") == ("r", "e")
    assert fig07.parse_curves(None) is None


def _row(run, flux, sem, err=""):
    c, w = run.split("_W")
    return {"run": run, "curve": c, "width": float(w), "flux": flux, "flux_sem": sem, "flux_err": err,
            "n_blocks": 10.0}


def test_merge_replaces_only_the_rerun_curve_in_place(fig07):
    old = [_row("g_W20", 112.0, 0.4), _row("r_W20", 111.0, 0.5), _row("r_W40", 105.0, 0.5), _row("p_W20", 120.0, 0.5)]
    new = [_row("r_W20", 110.0, 0.3, 0.6), _row("r_W40", 104.0, 0.3, 0.4), _row("r_W60", 104.5, 0.3, 0.5)]
    got = fig07.merge_rows(old, new, ("r",))
    assert [r["run"] for r in got] == ["g_W20", "r_W20", "r_W40", "r_W60", "p_W20"]
    assert got[0] is old[0] and got[-1] is old[-1] and got[1] is new[0]


def test_errors_series_error_where_recorded_else_block_sem(fig07):
    g = _row("g_W20", 112.0, 0.4)                 # an old row: empty flux_err -> block SEM
    r = _row("r_W20", 110.0, 0.3, 0.6)            # a new row: flux_err (series_error)
    r["flux_err_method"] = "blocking"
    assert fig07.err(g) == 0.4 and fig07.err(r) == 0.6
    assert fig07.error_method(g) == "block SEM (10 blocks)"
    assert fig07.error_method(r) == "series_error (blocking)"
    z = fig07.checks({"g": {20.0: g}, "r": {20.0: r}}, 10.0)["r_minus_g"][0]["z"]
    assert z == pytest.approx((110.0 - 112.0) / math.sqrt(0.4 ** 2 + 0.6 ** 2))
