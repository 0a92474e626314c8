"""Error target as a budget: the flow runs block after block until the flux's relative error reaches the target."""

import math

import numpy as np
import pytest

from silo_lmp.analysis import read_exit_log
from silo_lmp.run_folder.log_lines import HOLE_OPENED
from silo_lmp.runner import run_scene
from silo_lmp.analysis.statistics import series_error
from silo_lmp.runner.blocks import (MIN_EFFECTIVE_FOR_TARGET, FlowBudget, budget_hooks, budget_variables, flux_error,
                                    target_met)
from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene
from support.timing import assert_matches, between, independent_sums

#: 150 disks, W = 12, D = 4.5: about 15 exits per 1000 steps, so ~25 % per-block spread; 0.1 needs ~7-10 blocks
SCENE = Scene(name="b", grains=Grains(n=150), container=Container(width=12, hole=4.5),
              protocol=Protocol(flow=Flow(steps=5000))).normalised()


def _independent_error(folder, budget, opened, flow_steps, dt):
    """The flux's series_error recomputed from the exit log, binned with numpy here (bins of
    block_steps / m steps, m from the number of exits as bins_per_block documents)."""
    ev = read_exit_log(folder / "exits.log", dt)
    nb = (flow_steps - budget.transient) // budget.block_steps
    s0 = opened + budget.transient  # half-open bins [start, end) in integer steps
    steps = np.rint(ev.step).astype(int)
    inside = steps[(steps >= s0) & (steps < s0 + nb * budget.block_steps)]
    m = max(1, min(round(inside.size / nb), budget.block_steps))
    edges = s0 + np.arange(nb * m + 1) * budget.block_steps / m
    counts = np.histogram(inside, bins=edges - 1e-9)[0]
    return series_error(counts * m / budget.block_steps), nb


def test_runs_until_the_target_then_stops(tmp_path):
    b = FlowBudget(target_error=0.1, block_steps=1000, min_blocks=3, max_steps=60000, transient_steps=1000)
    s = run_scene(SCENE, tmp_path / "t", echo=False, hooks=budget_hooks(SCENE, b), variables=budget_variables()).summary
    fb = s.extra["flow_budget"]
    assert fb["stopped"] == "target" and fb["reached"]
    assert fb["rel_error"] <= 0.1 and fb["n_eff"] >= MIN_EFFECTIVE_FOR_TARGET and fb["reliable"]
    # it stopped at the first check that met the rule: the checks before did not
    hist = fb["history"]
    assert all(not (h["rel_error"] is not None and h["rel_error"] <= 0.1 and h["reliable"]
                    and h["n_eff"] >= MIN_EFFECTIVE_FOR_TARGET) for h in hist[:-1])
    # checks only at geometrically growing block counts
    assert [h["flow_steps"] for h in hist] == [1000 + 1000 * c for c in b.check_blocks()[:len(hist)]]
    assert b.check_blocks()[:4] == [3, 5, 8, 12]
    assert s.flow_steps == fb["flow_steps"] == hist[-1]["flow_steps"]
    err, nb = _independent_error(tmp_path / "t", b, s.steps.hole_opened, fb["flow_steps"], SCENE.dt)
    assert nb == fb["blocks"] and err.rel_error == pytest.approx(fb["rel_error"], rel=1e-12)
    assert err.n_eff == pytest.approx(fb["n_eff"], rel=1e-12)
    assert all(h2["wall_s"] >= h1["wall_s"] for h1, h2 in zip(hist, hist[1:]))
    # LAMMPS's timer breakdown of the flow sums every chunk the runner ran after the deck
    log = (tmp_path / "t" / "log.lammps").read_text()
    assert_matches(s.timing.flow, independent_sums(between(log, HOLE_OPENED.regex, None)))
    assert s.timing.flow.steps == fb["flow_steps"] and s.timing.flow.breakdown_steps > 0


def test_stop_rule_bias_on_poisson_streams():
    """The early-stopping bias of the rule, measured: 400 Poisson exit streams (0.05 exits per step,
    target 2 %, min_blocks 5): the mean of (flux at stop - true) / reported error is below 0.2 (its
    sampling sd over 400 streams is 1/sqrt(400) = 0.05; measured 0.07), and the reported 1-sigma
    interval covers the true flux in 68 +- 7 % of the streams (binomial sd 2.3 %, 3 sd)."""
    b = FlowBudget(target_error=0.02, block_steps=1000, min_blocks=5, max_steps=400_000, transient_steps=0)
    rate, z = 0.05, []
    for seed in range(400):
        rng = np.random.default_rng(seed)
        steps = np.sort(rng.integers(0, b.max_steps, rng.poisson(rate * b.max_steps)))
        for c in b.check_blocks():
            err, nb = flux_error(steps, 0, b.transient + c * b.block_steps, b)
            if target_met(err, nb, b):
                break
        z.append((err.mean - rate) / err.error)
    z = np.asarray(z)
    assert abs(z.mean()) < 0.2
    assert 0.61 <= np.mean(np.abs(z) < 1) <= 0.75


def test_stops_at_the_cap_when_the_target_is_out_of_reach(tmp_path):
    b = FlowBudget(target_error=0.001, block_steps=1000, min_blocks=3, max_steps=6000, transient_steps=1000)
    s = run_scene(SCENE, tmp_path / "c", echo=False, hooks=budget_hooks(SCENE, b), variables=budget_variables()).summary
    fb = s.extra["flow_budget"]
    assert (fb["stopped"], fb["reached"], fb["flow_steps"], fb["blocks"]) == ("max_steps", False, 6000, 5)
    assert fb["rel_error"] > 0.001


@pytest.mark.parametrize("kw, message", [
    ({"target_error": 0}, "target_error = 0"),
    ({"target_error": 0.1, "min_blocks": 1}, "min_blocks = 1"),
    ({"target_error": 0.1, "max_steps": 100}, "max_steps = 100"),
])
def test_bad_budget_is_refused(kw, message):
    with pytest.raises(ValueError, match=message):
        budget_hooks(SCENE, FlowBudget(**kw))
    with pytest.raises(ValueError, match="steady flux"):
        budget_hooks(SCENE.replace({"protocol.flow.mode": "single"}), FlowBudget(target_error=0.1))


def test_a_jam_ends_an_error_target_run_and_is_reported_with_its_time_to_jam(tmp_path):
    """A hole little wider than a grain (1.2 d) clogs: the error-target loop runs in the deck's
    jam windows, so the run stops at the jam (far before max_steps) and the summary reports a
    jammed flow with its time to jam, as the deck's own flow loop does."""
    s = SCENE.replace({"container.hole": 1.2})
    b = FlowBudget(target_error=0.01, block_steps=1000, min_blocks=3, max_steps=400000, transient_steps=1000)
    window = 1000
    out = run_scene(s, tmp_path / "j", echo=False, hooks=budget_hooks(s, b),
                    variables={**budget_variables(), "jam_steps": window}).summary
    fb = out.extra["flow_budget"]
    assert (fb["stopped"], fb["reached"]) == ("jammed", False)
    assert out.flow.state == "jammed" and out.flow.time_to_jam is not None and out.flow.time_to_jam >= 0
    # the last window had no exit and the run stopped right after it
    last = out.flow.last_exit_step if out.flow.last_exit_step is not None else out.steps.hole_opened
    assert window <= out.flow.step - last < 2 * window
    assert fb["flow_steps"] < b.max_steps // 10
