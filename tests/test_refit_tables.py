"""reproduction/refit_tables.py re-fits the committed per-run tables (issue 20): the committed
docs/reproduction/refits.json must be what the package's fits give on those tables now, and the
comparison must see a change (a test that cannot fail is a defect)."""

from __future__ import annotations

import copy
import importlib.util
import json
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def refit():
    spec = importlib.util.spec_from_file_location("refit_tables", REPO / "reproduction" / "refit_tables.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def fresh(refit):
    return refit.compute()


def test_committed_refits_are_reproduced(refit, fresh):
    committed = json.loads(refit.OUT.read_text())
    assert refit.differences(committed, fresh) == []


def test_the_check_sees_a_changed_number(refit, fresh):
    committed = copy.deepcopy(json.loads(refit.OUT.read_text()))
    committed["fig02_04"]["flux_3_2"]["uncertainty"]["k"]["headline"] *= 1.001
    diff = refit.differences(committed, fresh)
    assert len(diff) == 1 and "fig02_04.flux_3_2.uncertainty.k.headline" in diff[0]


def test_the_headline_numbers_the_docs_state(fresh):
    """The numbers docs/reproduction.md and README quote (issue 20 phase 1 found them on these tables)."""
    f = fresh["fig02_04"]["flux_3_2"]
    k = f["uncertainty"]["k"]
    assert f["params"]["k"] == pytest.approx(2.187, abs=5e-4)
    assert k["method_of_headline"] == "range" and k["headline"] == pytest.approx(0.048, abs=5e-4)
    assert k["formal"] == pytest.approx(0.015, abs=5e-4) and f["p_value"] < 1e-5
    assert fresh["fig02_04"]["free_exponent_sigma_above_3_2"]["headline"] == pytest.approx(3.0, abs=0.05)
    s = fresh["fig02_04_series_errors"]          # the rerun's per-run series errors (fig02_04_run_errors.csv)
    assert s is not None and s["flux_minus_committed_max_abs"] == 0.0   # the same trajectories as the table
    assert s["flux_3_2"]["params"]["k"] == pytest.approx(2.194, abs=5e-4)
    assert s["flux_3_2"]["uncertainty"]["k"]["method_of_headline"] == "range"
    assert s["flux_3_2"]["uncertainty"]["k"]["headline"] == pytest.approx(0.052, abs=5e-4)
    assert s["free_exponent_sigma_above_3_2"]["headline"] == pytest.approx(3.05, abs=0.05)
    assert 0.9 < s["error_over_block_sem"]["flux"]["median"] < 1.1 and s["unreliable"] == []
    t = fresh["fig05_06"]["N7800_ten_blocks"]["flux_3_2"]
    assert t["params"]["k"] == pytest.approx(0.78, abs=5e-3)
    assert t["uncertainty"]["k"]["headline"] == pytest.approx(0.17, abs=5e-3)
    assert t["chi2_dof"] == pytest.approx(4.7, abs=0.05)


def test_fig05_from_table_reproduces_the_committed_fits(tmp_path):
    """reproduction/fig05_triangles.py --from-table re-fits the committed table: the committed
    fig05_triangles.json (made that way) is reproduced, headline errors and methods included."""
    spec = importlib.util.spec_from_file_location("fig05_triangles", REPO / "reproduction" / "fig05_triangles.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(["--from-table", "--out", str(tmp_path)])
    fresh = json.loads((tmp_path / "fig05_triangles.json").read_text())
    committed = json.loads((REPO / "docs" / "reproduction" / "fig05_triangles.json").read_text())
    assert not (tmp_path / "fig05_triangles.csv").exists()       # the input table is not rewritten
    assert (tmp_path / "fig05_06_triangles.png").is_file()
    for name in ("flux_weighted", "flux_paper_k", "vy_same_k"):
        f, c = fresh["fits"][name], committed["fits"][name]
        for k in c["params"]:
            assert f["params"][k] == pytest.approx(c["params"][k], rel=1e-9)
        for k in c["errors"]:
            assert f["errors"][k] == pytest.approx(c["errors"][k], rel=1e-9)
            assert f["uncertainty"][k]["method_of_headline"] == c["uncertainty"][k]["method_of_headline"]
    assert fresh["fits"]["flux_weighted"]["uncertainty"]["k"]["method_of_headline"] == "scaled"
    assert fresh["head_check"] == committed["head_check"]


def test_fig08_from_table_reproduces_the_committed_fits(tmp_path):
    """reproduction/fig08_head.py --from-table: the committed fig08_head.json's head-law fits."""
    spec = importlib.util.spec_from_file_location("fig08_head", REPO / "reproduction" / "fig08_head.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    mod.main(["--from-table", "--out", str(tmp_path)])
    fresh = json.loads((tmp_path / "fig08_head.json").read_text())
    committed = json.loads((REPO / "docs" / "reproduction" / "fig08_head.json").read_text())
    assert not (tmp_path / "fig08_head.csv").exists() and (tmp_path / "fig08_head.png").is_file()
    assert fresh["fits"].keys() == committed["fits"].keys() == {"granular", "liquid", "liquid_dt0.0005"}
    for k, c in committed["fits"].items():
        for q in ("c1", "c1_err", "c2", "c2_err", "chi2"):
            assert fresh["fits"][k][q] == pytest.approx(c[q], rel=1e-9)
    # the converged liquid's c1 is far below Torricelli's 2 g even on the headline error (docs/reproduction.md)
    f = fresh["fits"]["liquid_dt0.0005"]
    assert (2 * fresh["gravity"] - f["c1"]) / f["c1_err"] > 8


@pytest.fixture(scope="module")
def friction_mod():
    spec = importlib.util.spec_from_file_location("friction_experiments",
                                                  REPO / "experiments" / "friction_experiments.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def _friction_from_table(mod, experiment, tmp_path):
    import shutil

    shutil.copyfile(REPO / "docs" / "friction" / f"{experiment}.json", tmp_path / f"{experiment}.json")
    assert mod.main([experiment, "--from-table", "--figures", str(tmp_path)]) == 0
    committed = json.loads((REPO / "docs" / "friction" / f"{experiment}.json").read_text())
    return json.loads((tmp_path / f"{experiment}.json").read_text()), committed


def _same_fit(f, c):
    for k in c["params"]:
        assert f["params"][k] == pytest.approx(c["params"][k], rel=1e-9)
    for k in c["errors"]:
        assert f["errors"][k] == pytest.approx(c["errors"][k], rel=1e-9)
        assert f["uncertainty"][k]["method_of_headline"] == c["uncertainty"][k]["method_of_headline"]


def test_janssen_from_table_reproduces_the_committed_fits(friction_mod, tmp_path):
    """experiments/friction_experiments.py janssen --from-table re-fits the committed janssen.json's
    profiles: its fits (made that way) are reproduced, and the figures are drawn."""
    fresh, committed = _friction_from_table(friction_mod, "janssen", tmp_path)
    assert (tmp_path / "janssen_fits.png").is_file()
    for f, c in zip(fresh["rows"], committed["rows"]):
        for k in ("lam", "lam_err", "p_inf", "p_inf_err", "slope_err", "chi2_dof"):
            assert f["fit"][k] == pytest.approx(c["fit"][k], rel=1e-9)
        assert f["fit"]["uncertainty"]["lam"]["method_of_headline"] == c["fit"]["uncertainty"]["lam"]["method_of_headline"]
    w10 = next(r for r in fresh["rows"] if r["W"] == 10 and r["friction_kt"])
    assert w10["fit"]["lam_err"] > 3 * w10["fit"]["uncertainty"]["lam"]["formal"]   # the jackknife, not the formal


def test_clogging_and_flux_from_table_reproduce_the_committed_fits(friction_mod, tmp_path):
    fresh, committed = _friction_from_table(friction_mod, "clogging", tmp_path)
    f, c = fresh["mean_size_fit"], committed["mean_size_fit"]
    _same_fit(f["fit"], c["fit"])
    _same_fit(f["plain_exponential"], c["plain_exponential"])
    assert f["b_err"] == pytest.approx(f["fit"]["errors"]["b"]) and f["b"] == pytest.approx(0.835, abs=5e-4)
    # the plain exponential describes the five holes as well as exp(b D^2) (docs/friction.md)
    assert f["plain_exponential"]["p_value"] > 0.5 and f["fit"]["p_value"] > 0.5
    fresh, committed = _friction_from_table(friction_mod, "flux", tmp_path)
    assert (tmp_path / "flux.png").is_file()
    for fr, cr in zip(fresh["rows"], committed["rows"]):
        _same_fit(fr["fixed_3_2"], cr["fixed_3_2"])
        _same_fit(fr["free_exponent"], cr["free_exponent"])
