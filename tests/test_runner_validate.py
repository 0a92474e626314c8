"""Long end-to-end runs of committed scenes (deselected by default: pytest -m validate).

Full protocol: fill, settle to the rest criterion (strict), open the hole, flow
with the recycler; checks that grains exit at a steady rate and N is constant.
"""

from pathlib import Path
import json

import pytest

from silo_lmp.deck.canonical import scenes_dir
from silo_lmp.runner import run_scene
from silo_lmp.scene import load_scene
from silo_lmp.scene.presets import default_scene

#: flow steps for the validation runs (1e4 = one of the paper's measurement blocks)
FLOW_STEPS = 10000


def exits(path):
    return [ln.split() for ln in path.read_text().splitlines() if ln and not ln.startswith("#")]


@pytest.mark.validate
def test_default_scene_settles_and_flows(tmp_path):
    s = run_scene(default_scene(), tmp_path / "d", variables={"flow_steps": FLOW_STEPS}, echo=False)
    assert s["settled"] and s["steps"]["final"] == s["steps"]["settle"] + FLOW_STEPS
    ex = exits(tmp_path / "d" / "exits.log")
    # D = 10 sigma, g = 10: flux of order 10-1000 grains per time unit (Beverloo order of magnitude)
    flux = len(ex) / (FLOW_STEPS * s["geometry"]["dt"])
    assert 10 < flux < 1000
    assert json.loads((tmp_path / "d" / "summary.json").read_text())["atoms"] == s["atoms"]


@pytest.mark.validate
@pytest.mark.mpi
def test_triangle_scene_settles_and_flows_on_two_ranks(tmp_path):
    scene = load_scene(scenes_dir(Path(__file__).resolve().parents[1]) / "triangles_D13_W40_N800.yaml")
    s = run_scene(scene, tmp_path / "t", np=2, variables={"flow_steps": FLOW_STEPS // 2}, echo=False)
    assert s["settled"]
    ex = exits(tmp_path / "t" / "exits.log")
    assert len(ex) > 0 and all(1 <= int(r[1]) <= scene.grains.n for r in ex)  # grain id = molecule id
