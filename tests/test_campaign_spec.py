"""Campaign files: validation messages (file, key, value, allowed), sweep expansion, derived keys, names, hashes."""

from pathlib import Path

import pytest
import yaml

from silo_lmp.campaign import CampaignError, load_campaign
from silo_lmp.campaign.plan import build_plan
from silo_lmp.campaign.spec import campaign_from_dict
from silo_lmp.campaign.sweeps import expand
from silo_lmp.scene import SceneError

REPO = Path(__file__).resolve().parents[1]
BASE = {"grains": {"n": 150}, "container": {"width": 12, "hole": 4}, "protocol": {"flow": {"steps": 5000}}}


def spec(**kw):
    return campaign_from_dict({"scene": BASE, **kw}, source="c.yaml")


def test_grid_times_zip_in_file_order_with_derived_keys_and_free_variables():
    s = spec(sweep={"grid": {"container.hole": [3, 4], "replica": [1, 2]},
                    "zip": {"container.width": [12, 16], "grains.n": [150, 200]},
                    "derived": {"seed": "100 + replica", "protocol.flow.steps": "1000 * round(container.width)"}})
    pts = expand(s.sweep)
    assert len(pts) == 2 * 2 * 2
    assert pts[0] == {"container.hole": 3, "replica": 1, "container.width": 12, "grains.n": 150}
    assert pts[1]["container.width"] == 16 and pts[1]["grains.n"] == 200  # zip varies fastest, element-wise
    plan = build_plan(s)
    r = plan.runs[3]  # hole 3, replica 2, second zip element
    assert r.name == "hole3_replica2_width16_n200"
    assert (r.scene.seed, r.scene.grains.n, r.scene.container.width, r.scene.protocol.flow.steps) == (102, 200, 16, 16000)
    # derived defaults of the scene follow the swept width (Scene.replace): strips = W // d
    assert r.scene.protocol.flow.strips == 16
    assert r.scene.name == r.name
    assert len({x.hash for x in plan.runs}) == len(plan.runs)


def test_constant_head_derived_from_width_as_in_fig7():
    s = spec(sweep={"grid": {"container.width": [12, 24]}, "derived": {"grains.n": "round(12.5 * container.width)"},
                    "name": "W{container.width:g}_N{grains.n}"})
    runs = build_plan(s).runs
    assert [r.name for r in runs] == ["W12_N150", "W24_N300"]
    assert [r.scene.grains.n for r in runs] == [150, 300]


def test_hash_depends_on_scene_and_result_options_only():
    a = build_plan(spec(sweep={"grid": {"container.hole": [3, 4]}})).runs
    b = build_plan(spec(sweep={"grid": {"container.hole": [4, 3]}}, analysis={"beverloo": True})).runs
    assert {r.name: r.hash for r in a} == {r.name: r.hash for r in b}
    c = build_plan(spec(sweep={"grid": {"container.hole": [3, 4]}}, run={"ranks": 2})).runs
    assert a[0].hash != c[0].hash


def test_settle_once_groups_runs_by_pile_with_the_widest_hole():
    plan = build_plan(spec(sweep={"grid": {"seed": [1, 2], "container.hole": [3, 4.5]}}, run={"settle_once": True}))
    assert len(plan.piles) == 2
    for p in plan.piles:
        assert p.scene.container.hole == 4.5 and p.scene.protocol.flow.mode == "none"
        assert len(p.runs) == 2
    assert plan.runs[0].pile is not plan.runs[2].pile  # seeds 1 and 2 fill differently


def test_pile_does_not_depend_on_how_long_the_runs_flow():
    """A campaign that only lengthens the flow (e.g. ten blocks instead of four) reuses the pile."""
    short = build_plan(spec(sweep={"grid": {"container.hole": [3, 4]}}, run={"settle_once": True}))
    longer = campaign_from_dict({"scene": {**BASE, "protocol": {"flow": {"steps": 12000}}},
                                 "sweep": {"grid": {"container.hole": [3, 4]}}, "run": {"settle_once": True}},
                                source="c.yaml")
    lp = build_plan(longer)
    assert (short.piles[0].name, short.piles[0].hash) == (lp.piles[0].name, lp.piles[0].hash)
    assert short.runs[0].hash != lp.runs[0].hash  # the runs themselves differ
    assert lp.piles[0].scene.protocol.flow.steps == 0


@pytest.mark.parametrize("data, message", [
    ({"scene": BASE, "sweeps": {}}, "c.yaml: sweeps = {}: unknown key; allowed keys here: name, scene, sweep"),
    ({}, "c.yaml: scene = None: the base scene"),
    ({"scene": "nope.yaml"}, "c.yaml: scene = 'nope.yaml': a scene file;"),
    ({"scene": BASE, "sweep": {"grid": {"container.hole": 6}}}, "c.yaml: sweep.grid.container.hole = 6: a non-empty list"),
    ({"scene": BASE, "sweep": {"zip": {"container.hole": [3, 4], "seed": [1]}}},
     "c.yaml: sweep.zip.seed = [1]: 1 values, but sweep.zip.container.hole has 2"),
    ({"scene": BASE, "sweep": {"grid": {"seed": [1]}, "derived": {"seed": "2"}}},
     "c.yaml: sweep.derived.seed = '2': seed is already set in sweep.grid"),
    ({"scene": BASE, "run": {"ranks": 0}}, "c.yaml: run.ranks = 0: a positive number of MPI ranks"),
    ({"scene": BASE, "run": {"engine": "gpu"}}, "c.yaml: run.engine = 'gpu': expected one of auto, python, lmp"),
    ({"scene": BASE, "run": {"flow": {"target_error": 2}}}, "c.yaml: run.flow.target_error = 2.0: a relative standard error"),
    ({"scene": BASE, "run": {"flow": {"target_error": 0.1, "max_steps": 10}}},
     "c.yaml: run.flow.max_steps = 10: >= transient + min_blocks x block_steps = 70000"),
    ({"scene": BASE, "run": {"ranks": 2, "flow": {"target_error": 0.1}}}, "c.yaml: run.flow = "),
    ({"scene": {**BASE, "protocol": {"flow": {"mode": "single"}}}, "run": {"flow": {"target_error": 0.1}}},
     "c.yaml: protocol.flow.mode = 'single': an error target needs a steady flux"),
    ({"scene": BASE, "cluster": {"kind": "condor"}}, "c.yaml: cluster.kind = 'condor': expected one of slurm, pbs, sge, lsf"),
    ({"scene": BASE, "analysis": {"beverloo": {"min_ratio": -1}}}, "c.yaml: analysis.beverloo.min_ratio = -1.0: >= 0"),
])
def test_bad_campaign_input_names_file_key_value_and_what_is_allowed(data, message):
    with pytest.raises(CampaignError) as e:
        campaign_from_dict(data, source="c.yaml")
    assert str(e.value).startswith(message), str(e.value)


@pytest.mark.parametrize("sweep, message", [
    ({"grid": {"container.hole": [4, 60]}}, "c.yaml: container.hole = 60.0: must be smaller than container.width = 12"),
    ({"grid": {"container.hol": [4]}}, "c.yaml: container.hol = 4: unknown key; allowed keys here: width, hole"),
    ({"grid": {"container.width": [12]}, "derived": {"grains.n": "2.5 * container.width + 0.5"}},
     "c.yaml: grains.n = 30.5: expected an integer"),
    ({"derived": {"grains.n": "10 * container.depth"}}, "c.yaml: sweep.derived.grains.n = '10 * container.depth': "
                                                         "unknown name 'container.depth'"),
    ({"derived": {"grains.n": "__import__('os')"}}, "c.yaml: sweep.derived.grains.n = \"__import__('os')\": only numbers"),
    ({"grid": {"seed": [1, 2]}, "name": "same"}, "c.yaml: sweep.name = 'same': runs {'seed': 1} and {'seed': 2} both"),
])
def test_bad_sweep_values_are_checked_by_the_scene_validator(sweep, message):
    with pytest.raises(SceneError) as e:
        build_plan(spec(sweep=sweep))
    assert str(e.value).startswith(message), str(e.value)


def test_committed_campaign_files_are_valid(tmp_path):
    for f in sorted((REPO / "campaigns").glob("*.yaml")):
        plan = build_plan(load_campaign(f))
        assert plan.runs, f
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"scene": "../nowhere.yaml"}))
    with pytest.raises(CampaignError, match=r"bad.yaml: scene = '../nowhere.yaml': a scene file; .* does not exist"):
        load_campaign(bad)


def test_campaign_built_in_python_is_validated_like_a_file():
    """A CampaignSpec made in Python (or by dataclasses.replace) gets the file's checks and messages."""
    import dataclasses

    from silo_lmp.campaign.spec import CampaignSpec, Measure, RunPolicy, Sweep

    good = spec()
    with pytest.raises(CampaignError, match=r"run\.ranks = 0"):
        dataclasses.replace(good, run=RunPolicy(ranks=0))
    with pytest.raises(CampaignError, match=r"measure\.n_blocks = 1.*at least 2 blocks"):
        dataclasses.replace(good, measure=Measure(n_blocks=1))
    with pytest.raises(CampaignError, match=r"sweep\.zip\.grains\.n.*same length"):
        CampaignSpec("c", good.scene, sweep=Sweep(zip={"container.width": [12, 16], "grains.n": [150]}))
    with pytest.raises(CampaignError, match=r"run\.ranks"):
        CampaignSpec("c", good.scene, run=RunPolicy(ranks="2"))  # a string, as a typo in Python would give
    with pytest.raises(CampaignError, match=r"name = 'a b'"):
        CampaignSpec("a b", good.scene)
    with pytest.raises(CampaignError, match=r"scene = 'dict'.*Scene"):
        CampaignSpec("c", dict(BASE))
    ok = CampaignSpec("c", good.scene, sweep=Sweep(grid={"container.hole": [3, 4]}))
    assert len(build_plan(ok).runs) == 2


def test_derived_key_can_make_a_swept_scene_valid():
    """N swept with container.height derived from N (taller walls for more grains): the swept N alone
    is invalid against the base height, the run's scene (swept + derived) is valid."""
    base = {**BASE, "container": {"width": 12, "hole": 4, "height": 50}}
    s = campaign_from_dict({"scene": base, "sweep": {"grid": {"grains.n": [150, 2000]},
                                                     "derived": {"container.height": "0.2 * grains.n"}}},
                           source="c.yaml")
    runs = build_plan(s).runs
    assert [(r.scene.grains.n, r.scene.container.height) for r in runs] == [(150, 30.0), (2000, 400.0)]
    # a derived value that does not make it valid is still refused, naming the run
    bad = campaign_from_dict({"scene": base, "sweep": {"grid": {"grains.n": [2000]},
                                                       "derived": {"container.height": "0.01 * grains.n"}}},
                             source="c.yaml")
    with pytest.raises(CampaignError, match=r"container.height = 20.*grains.n': 2000"):
        build_plan(bad)
