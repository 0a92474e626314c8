"""Campaign replicas (issue 20, item 2): the ``replicas:`` key plans independent replicas (seeds,
names, own or shared piles), bad values are refused naming the key, and the set analysis's replica
table is the replicas' own statistics (checked against NumPy on the runs' results, end to end on
campaigns/tiny_replicas.yaml: 150 disks, 5000 flow steps, one worker)."""

import csv
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from scipy.stats import chi2 as chi2_dist

from silo_lmp.campaign import CampaignError, load_campaign
from silo_lmp.campaign.index import status_table
from silo_lmp.campaign.plan import build_plan
from silo_lmp.campaign.spec import REPLICA_SEED_STRIDE, campaign_from_dict
from silo_lmp.cli import main as cli_main
from silo_lmp.reports.set_report import RATIO_HOLDS, replica_row, replica_verdict
from silo_lmp.run_folder import RunFolder
from silo_lmp.run_folder.campaign import CampaignFolder

REPO = Path(__file__).resolve().parents[1]
TINY_REPLICAS = REPO / "campaigns" / "tiny_replicas.yaml"
BASE = {"seed": 7, "grains": {"n": 150}, "container": {"width": 12, "hole": 4}, "protocol": {"flow": {"steps": 5000}}}


def spec(**kw):
    return campaign_from_dict({"scene": BASE, **kw}, source="c.yaml")


def test_replicas_get_distinct_derived_seeds_suffixed_names_and_replica_values():
    s = spec(sweep={"grid": {"container.hole": [3.5, 4.5]}, "name": "D{container.hole:g}"},
             replicas={"count": 3})
    plan = build_plan(s)
    # replica outermost: replica 0 of every hole first, then replica 1, ...
    assert [r.name for r in plan.runs] == ["D3.5_r0", "D4.5_r0", "D3.5_r1", "D4.5_r1", "D3.5_r2", "D4.5_r2"]
    assert [r.scene.seed for r in plan.runs] == [7 + REPLICA_SEED_STRIDE * r for r in (0, 0, 1, 1, 2, 2)]
    assert [r.values["replica"] for r in plan.runs] == [0, 0, 1, 1, 2, 2]
    assert len({r.hash for r in plan.runs}) == 6 and not plan.piles
    # a swept seed: each swept seed has its own replicas, seed + 1000 r; the order of the sweep keys
    # does not change any run's seed
    a = build_plan(spec(sweep={"grid": {"seed": [1, 2], "container.hole": [3.5]}}, replicas={"count": 2}))
    b = build_plan(spec(sweep={"grid": {"container.hole": [3.5], "seed": [1, 2]}}, replicas={"count": 2}))
    seeds_a = {(r.values["seed"], r.values["replica"]): r.scene.seed for r in a.runs}
    seeds_b = {(r.values["seed"], r.values["replica"]): r.scene.seed for r in b.runs}
    assert seeds_a == seeds_b == {(1, 0): 1, (2, 0): 2, (1, 1): 1001, (2, 1): 1002}
    # count > 10: the suffix is zero-padded to the width of count - 1; {replica} in sweep.name replaces it
    names = [r.name for r in build_plan(spec(replicas={"count": 11})).runs]
    assert names[0] == "silo_r00" and names[-1] == "silo_r10" and len(set(names)) == 11
    names = [r.name for r in build_plan(spec(sweep={"name": "rep{replica}"}, replicas={"count": 2})).runs]
    assert names == ["rep0", "rep1"]


def test_own_piles_settle_per_replica_and_a_shared_pile_serves_every_replica():
    sweep = {"grid": {"container.hole": [3.5, 4.5]}}
    own = build_plan(spec(sweep=sweep, run={"settle_once": True}, replicas={"count": 3, "pile": "own"}))
    assert len(own.piles) == 3
    for p in own.piles:     # each pile: the two holes of one replica, settled with that replica's seed
        runs = [own.run(n) for n in p.runs]
        assert len(runs) == 2 and {r.values["replica"] for r in runs} == {runs[0].values["replica"]}
        assert p.scene.seed == runs[0].scene.seed and {r.pile.name for r in runs} == {p.name}
    shared = build_plan(spec(sweep=sweep, run={"settle_once": True}, replicas={"count": 3, "pile": "shared"}))
    assert len(shared.piles) == 1 and len(shared.piles[0].runs) == 6
    assert shared.piles[0].scene.seed == 7          # replica 0's seed; the runs keep their own seeds
    assert sorted(r.scene.seed for r in shared.runs) == [7, 7, 1007, 1007, 2007, 2007]
    # the shared pile is the same pile as replica 0's own pile
    assert shared.piles[0].hash == own.run("hole3.5_r0").pile.hash


@pytest.mark.parametrize("replicas, run, message", [
    ({"count": 1}, {}, "c.yaml: replicas.count = 1: an integer >= 2"),
    ({"count": "4"}, {}, "c.yaml: replicas.count = '4': an integer >= 2"),
    ({"count": 2.5}, {}, "c.yaml: replicas.count = 2.5: an integer >= 2"),
    ({"count": True}, {}, "c.yaml: replicas.count = True: an integer >= 2"),
    ({"pile": "own"}, {}, "c.yaml: replicas.count = None: the number of replicas"),
    ({"count": 2, "pile": "mine"}, {}, "c.yaml: replicas.pile = 'mine': expected one of own, shared"),
    ({"count": 2, "pile": "shared"}, {}, "c.yaml: replicas.pile = 'shared': a shared pile needs run.settle_once: true"),
    ({"count": 2, "seeds": [1, 2]}, {}, "c.yaml: replicas.seeds = [1, 2]: unknown key; allowed keys here: count, pile"),
    (8, {}, "c.yaml: replicas = 8: a mapping {count: N, pile: own|shared}"),
])
def test_bad_replicas_are_refused_naming_the_key(replicas, run, message):
    with pytest.raises(CampaignError) as e:
        spec(replicas=replicas, run=run)
    assert str(e.value).startswith(message), str(e.value)


def test_replica_seeds_meeting_a_swept_seed_and_a_sweep_key_named_replica_are_refused():
    with pytest.raises(CampaignError, match=r"c.yaml: replicas.count = 2: runs seed1001_r0 and seed1_r1 get the "
                                            r"same scene \(seed 1001\)"):
        build_plan(spec(sweep={"grid": {"seed": [1, 1001]}}, replicas={"count": 2}))
    with pytest.raises(CampaignError, match=r"c.yaml: sweep.grid.replica = \[1, 2\]: 'replica' is the replica index"):
        spec(sweep={"grid": {"replica": [1, 2]}}, replicas={"count": 2})


def test_replica_row_is_the_replicas_own_statistics_and_the_verdict_follows_the_ratio():
    x, e = np.array([10.0, 11.0, 9.5, 10.5, 10.2]), np.array([0.6, 0.5, 0.7, 0.6, 0.6])
    r = replica_row("g", "flux", x, e)
    sd = np.std(x, ddof=1)
    assert r["mean"] == pytest.approx(x.mean()) and r["sd"] == pytest.approx(sd)
    assert r["sd_of_mean"] == pytest.approx(sd / math.sqrt(5)) and r["mean_err"] == pytest.approx(e.mean())
    assert r["ratio"] == pytest.approx(sd / e.mean()) and r["ratio_uncertainty"] == pytest.approx(r["ratio"] / math.sqrt(8))
    c2 = np.sum(((x - x.mean()) / e) ** 2)
    assert r["chi2"] == pytest.approx(c2) and r["p_value"] == pytest.approx(chi2_dist.sf(c2, 4)) and r["dof"] == 4
    assert r["verdict"].startswith("the per-run errors hold")          # ratio 0.98
    assert replica_verdict(2.0, 0.2, 30, 1e-5).startswith("the per-run errors are TOO SMALL")
    assert replica_verdict(0.3, 0.05, 30, 0.9999).startswith("the per-run errors are too large")
    assert replica_verdict(1.5, 0.4, 4, 0.2).startswith("the per-run errors are consistent")   # too few replicas
    assert RATIO_HOLDS == (0.8, 1.25)
    assert replica_row("g", "flux", [1.0], [0.1])["verdict"].startswith("fewer than 2 replicas")


def test_one_replica_statistics_for_the_campaign_table_and_the_coverage_benchmark():
    """replicas.csv's row and coverage.json's dict are the same ``analysis.replicas.replica_stats``; a run
    without an error is left out (counted), not turned into a NaN ratio; the result is read-only."""
    import dataclasses
    import importlib.util
    import sys

    from silo_lmp.analysis.replicas import ReplicaStats, replica_stats

    x = [10.0, 11.0, 9.5, 10.5, 10.2, 12.0]
    e = [0.6, 0.5, 0.7, 0.6, 0.6, None]
    st = replica_stats(x, e)
    assert isinstance(st, ReplicaStats) and st.n == 5 and st.n_excluded == 1
    assert st.mean == pytest.approx(np.mean(x[:5])) and st.sd == pytest.approx(np.std(x[:5], ddof=1))
    assert "1 replica without a value or an error left out" in st.verdict
    with pytest.raises(dataclasses.FrozenInstanceError):
        st.n = 3
    row = replica_row("g", "flux", x, e)
    assert (row["n"], row["n_excluded"], row["ratio"], row["chi2"]) == (5, 1, st.ratio, st.chi2)
    spec_ = importlib.util.spec_from_file_location("coverage_for_replicas", REPO / "validation" / "coverage.py")
    cov = importlib.util.module_from_spec(spec_)
    sys.modules[spec_.name] = cov
    spec_.loader.exec_module(cov)
    d = cov.replica_stats(x, e)
    assert (d["n"], d["ratio"], d["ratio_err"], d["p"], d["coverage"]) == (5, st.ratio, st.ratio_err, st.p_value,
                                                                           st.coverage)
    assert st.ratio_err > st.ratio_uncertainty == pytest.approx(st.ratio / math.sqrt(8))


@pytest.fixture(scope="module")
def tiny_replicas(tmp_path_factory):
    out = tmp_path_factory.mktemp("rep") / "c"
    assert cli_main(["campaign", str(TINY_REPLICAS), "--out", str(out), "--workers", "1", "--quiet"]) == 0
    return out


def test_tiny_replicas_campaign_reports_the_replica_table_of_its_runs(tiny_replicas, capsys):
    out = tiny_replicas
    index = CampaignFolder(out).read_index()
    plan = build_plan(load_campaign(TINY_REPLICAS))
    assert [r.name for r in index.runs] == [r.name for r in plan.runs] and len(index.runs) == 8
    assert all(r.status == "done" for r in index.runs)
    # every run folder ran its replica's seed (seed 1 + 1000 r) and settled its own pile (pile: own)
    for r in index.runs:
        s = RunFolder(r.folder).summary
        assert s.scene["seed"] == 1 + REPLICA_SEED_STRIDE * r.values["replica"]
        assert s.settle_once is None and s.steps.settle > 0
    summary = json.loads((out / "analysis" / "summary.json").read_text())
    rep = summary["replicas"]
    assert rep["pile"] == "own" and "independent" in rep["note"]
    with open(out / "analysis" / "replicas.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == 2 * 3                   # two holes x (flux, vy, abs_vx)
    for row in rows:
        hole = float(row["group"].removeprefix("hole"))
        runs = [r for r in index.runs if r.values["container.hole"] == hole]
        assert len(runs) == 4
        vk, ek = {"flux": ("flux", "flux_err"), "vy": ("vy", "vy_err"), "abs_vx": ("abs_vx", "abs_vx_err")}[row["quantity"]]
        x = np.array([r.result.get(vk) for r in runs])
        e = np.array([r.result.get(ek) for r in runs])
        sd = np.std(x, ddof=1)
        assert int(row["n"]) == 4
        assert float(row["mean"]) == pytest.approx(x.mean(), rel=1e-12)
        assert float(row["sd"]) == pytest.approx(sd, rel=1e-12)
        assert float(row["sd_of_mean"]) == pytest.approx(sd / 2, rel=1e-12)
        assert float(row["mean_err"]) == pytest.approx(e.mean(), rel=1e-12)
        assert float(row["ratio"]) == pytest.approx(sd / e.mean(), rel=1e-12)
        assert float(row["ratio_uncertainty"]) == pytest.approx(sd / e.mean() / math.sqrt(6), rel=1e-12)
        c2 = np.sum(((x - x.mean()) / e) ** 2)
        assert float(row["chi2"]) == pytest.approx(c2, rel=1e-12)
        assert float(row["p_value"]) == pytest.approx(chi2_dist.sf(c2, 3), rel=1e-9)
    # summary.json's flux groups are the csv's flux rows
    flux_rows = [r for r in rows if r["quantity"] == "flux"]
    assert [g["group"] for g in rep["groups"]] == [r["group"] for r in flux_rows]
    for g, r in zip(rep["groups"], flux_rows):
        assert g["ratio"] == pytest.approx(float(r["ratio"]), rel=1e-12) and g["verdict"] == r["verdict"]
    # Beverloo over replicas: the fit of the replica means and the sd of k over the four replica sets
    bev = summary["beverloo"]["all"]
    br = bev["replicas"]
    assert br["n_sets"] == 4 and len(br["per_replica"]) == 4
    ks = np.array([p["k"] for p in br["per_replica"]])
    assert br["k_sd"] == pytest.approx(np.std(ks, ddof=1), rel=1e-12)
    assert br["k_sd_of_mean"] == pytest.approx(np.std(ks, ddof=1) / 2, rel=1e-12)
    for h, m in zip(br["holes"], br["mean_flux"]):
        assert m == pytest.approx(np.mean([r.result.flux for r in index.runs if r.values["container.hole"] == h]))
    # the printed lines (end of `silo-lmp campaign` and `campaign status`) show those numbers
    text = status_table(index)
    assert text.count("replica") >= 1 and "replicas (own piles):" in text
    for g in rep["groups"]:
        assert (f"{g['group']}: flux mean {g['mean']:.4g}, sd {g['sd']:.2g} (sd of the mean {g['sd_of_mean']:.2g}), "
                f"mean per-run error {g['mean_err']:.2g}, ratio sd/err {g['ratio']:.2f} +- "
                f"{g['ratio_uncertainty']:.2f}") in text
        assert g["verdict"] in text
    assert f"k over 4 replica sets: sd {br['k_sd']:.2g}" in text
    capsys.readouterr()
    assert cli_main(["campaign", "status", str(out)]) == 0
    assert capsys.readouterr().out.strip() == text.strip()


def test_committed_tiny_replicas_file_matches_its_description():
    data = yaml.safe_load(TINY_REPLICAS.read_text())
    assert data["replicas"] == {"count": 4, "pile": "own"} and data["scene"]["grains"]["n"] == 150
