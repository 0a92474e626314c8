"""Extreme scenes (docs/stability.md, "Extreme cases"): each runs correctly, checked against
something, or is refused with a message naming the parameter. Reduced units (disks r_c = 1).

The fast ones run here; the very deep head is a validate-marked run. Elastic energy drift,
very large damping, epsilon = 100 and g x 10 are measured by validation/stability_map.py
(the check's refusals for them: tests/test_stability_check.py).
"""

import pytest

from silo_lmp.deck.stability import ACCURACY, check_timestep
from silo_lmp.runner import run_scene
from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene, SceneError, SiloLayout
from silo_lmp.scene.geometry import settled_height


def test_a_hole_no_grain_can_pass_is_refused_naming_the_hole():
    with pytest.raises(SceneError, match=r"container.hole = 1"):
        Scene(grains=Grains(n=200), container=Container(width=15, hole=1.0)).normalised()


def test_a_container_three_grains_wide_settles_and_reports_its_jam(tmp_path):
    """W = 3 d, D = 1.5 d: far below the 4 d where blockage is common; an arch stops the flow (at
    the scene's seed it forms after 13 exits, about 11 time units after the hole opens). The jam is
    checked against the exit log: a whole jam window without an exit before the run stopped, long
    before its step cap, and the time to jam is the last exit's."""
    window = 3000
    s = Scene(name="narrow", grains=Grains(n=60), container=Container(width=3.0, hole=1.5),
              protocol=Protocol(flow=Flow(steps=30000))).normalised()
    summ = run_scene(s, tmp_path / "n", engine="python", echo=False, variables={"jam_steps": window}).summary
    assert summ.settled and summ.atoms is not None
    assert summ.flow.state == "jammed"
    exits = [int(ln.split()[0]) for ln in (tmp_path / "n" / "exits.log").read_text().splitlines()
             if not ln.startswith("#")]
    assert 0 < len(exits) == summ.exits
    assert summ.flow.last_exit_step == max(exits)
    assert summ.steps.final - max(exits) >= window                  # a whole window without an exit
    assert summ.steps.final < summ.steps.hole_opened + 30000        # stopped by the jam, not the cap
    assert summ.flow.time_to_jam == pytest.approx((max(exits) - summ.steps.hole_opened) * s.dt)
    assert any("the flow jammed" in w for w in summ.warnings)


def test_triangles_with_gamma_n_100_pass_the_check_and_settle_without_a_guard(tmp_path):
    s = Scene(name="tri100", grains=Grains(model="triangle", n=30, gamma_n=100.0),
              container=Container(width=20, hole=8), protocol=Protocol(flow=Flow(mode="none"))).normalised()
    st = check_timestep(SiloLayout(s))  # no refusal at the paper's dt = 1e-3
    assert st.dt_max > 2 * s.dt
    summ = run_scene(s, tmp_path / "t", engine="python", echo=False,
                     variables={"settle_chunk": 2000, "settle_max_chunks": 8, "settle_strict": 0}).summary
    assert summ.settle_state in ("settled", "settling", "creeping")


def test_a_very_deep_head_is_accepted_with_an_accuracy_warning_for_its_impacts():
    # fill 25x the width: the impacts from the top of the fill reach ~90 r_c/time
    w = 6.0
    n = 920
    s = Scene(grains=Grains(n=n), container=Container(width=w, hole=3.0)).normalised()
    assert settled_height(s) > 24 * w
    with pytest.warns(RuntimeWarning, match="accuracy limit .* two-body impact"):
        st = check_timestep(SiloLayout(s))
    assert st.impact_speed > 80 and any(lim.kind == ACCURACY and lim.dt_max < s.dt for lim in st.limits)


@pytest.mark.validate
def test_a_very_deep_head_runs(tmp_path):
    """~2 min: the 25 W deep column runs 30 time units of settling and a short flow without any
    guard firing. It is still settling then (measured: KE per grain 0.24, falling 28 % a chunk,
    about 17 more chunks to rest): with settle_strict = 0 the summary says so."""
    s = Scene(name="deep", grains=Grains(n=920), container=Container(width=6.0, hole=3.0),
              protocol=Protocol(flow=Flow(steps=3000))).normalised()
    summ = run_scene(s, tmp_path / "d", engine="python", echo=False,
                     variables={"settle_chunk": 2000, "settle_max_chunks": 15, "settle_strict": 0}).summary
    assert summ.settle_state in ("settled", "settling", "creeping")
    assert summ.flow.state in ("flowing", "jammed")
