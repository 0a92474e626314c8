"""Static friction through a whole silo deck with the recycler (``grains.friction_kt``):
the deck runs under plain ``lmp`` and in-process, with the same exits, and recycled grains
start with a fresh contact history (no spring of the held pile below the hole survives the
move to the free surface).

Why a recycled grain's history is fresh: the history keeps only contacts evaluated at the
current step (docs/pair_gran_wca.md, tested in test_pair_gran_wca_friction.py), and the
recycler places a grain at ``gap`` (0.05 d) above the no-overlap landing height, so at the
set-up evaluation after the move it touches nothing and its history is empty. The test checks
that premise after every recycling call (no pair of a moved grain within r_c), and the
consequence: at the first contact a recycled grain makes afterwards, the spring energy is that
of at most one step of sliding, k_t (|v_t| dt)^2 / 2, while contacts in the pile carry springs
orders of magnitude larger (which shows the measurement sees springs).

Reduced units of the disks (r_c = d = 1, m = 1, epsilon = 1). Fixed seed.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import per_atom

from silo_lmp.runner import run_scene
from silo_lmp.runner.hooks import RunHooks
from silo_lmp.scene import Container, Flow, Grains, Protocol, Scene
from support.friction_plugin import skip_if_plugin_predates_friction

KT = 1000.0
SCENE = Scene(name="fsilo", seed=4242, grains=Grains(n=150, friction_kt=KT), container=Container(width=12, hole=4),
              protocol=Protocol(flow=Flow(steps=2000))).normalised()
#: recycling calls followed by the test, each after EVERY single steps
CALLS, EVERY = 12, 100
#: a recycled grain is one whose centre rose by more than this (d) at a recycling call
RISE = 3.0
#: a fresh spring at a first contact has slid for at most one step (plus the set-up evaluation, which
#: does not advance it); the bound takes the relative surface speed after the step times this factor
#: (velocities change within the step by at most the contact's impulse: a few per cent at these speeds)
FRESH_FACTOR = 2.0


@pytest.fixture(autouse=True, scope="module")
def _current_plugin():
    skip_if_plugin_predates_friction()


def wca_energy(r, sigma):
    sr6 = (sigma / r) ** 6
    return 4.0 * (sr6 * sr6 - sr6) + 1.0


def contacts(lmp):
    """(id1, id2, r, spring energy) of every pair within r_c (pair/local + property/local, same order)."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_ARRAY

    lmp.command("run 0 post no")
    pl = lmp.numpy.extract_compute("fpl", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    pp = lmp.numpy.extract_compute("fpp", LMP_STYLE_LOCAL, LMP_TYPE_ARRAY)
    if pl is None or len(np.atleast_2d(pl)) == 0:
        return np.zeros((0, 4))
    pl, pp = np.atleast_2d(pl), np.atleast_2d(pp)
    r = pl[:, 0]
    # the two computes list the same pairs in the same order: the ids give back the distances
    x = per_atom(lmp, "x")
    ia, ib = pp[:, 0].astype(int) - 1, pp[:, 1].astype(int) - 1
    np.testing.assert_allclose(np.linalg.norm(x[ia, :2] - x[ib, :2], axis=1), r, rtol=1e-9)
    spring = pl[:, 1] - wca_energy(r, SCENE.grains.sigma)
    return np.column_stack([pp[:, 0], pp[:, 1], r, spring])


def follow_recycling(lmp) -> dict:
    ids = lambda: np.sort(np.asarray(lmp.numpy.extract_atom("id"))[:lmp.extract_global("nlocal")])  # noqa: E731
    assert np.array_equal(ids(), np.arange(1, ids().size + 1))
    lmp.commands_list(["compute fpl all pair/local dist eng", "compute fpp all property/local patom1 patom2"])
    rc = SCENE.grains.r_c
    n = SCENE.grains.n
    moved_total, near_after_move, first = 0, [], []
    pile_springs = []
    tracked: set[int] = set()
    for _ in range(CALLS):
        y0 = per_atom(lmp, "x")[:n, 1].copy()
        lmp.command("silo_recycle recycle")
        y1 = per_atom(lmp, "x")[:n, 1]
        moved = set((np.flatnonzero(y1 - y0 > RISE) + 1).tolist())
        moved_total += len(moved)
        c = contacts(lmp)   # the set-up evaluation right after the move: what the history keeps
        for a, b, r, _ in c:
            if int(a) in moved or int(b) in moved:
                near_after_move.append((int(a), int(b), r))
        tracked |= moved
        for _ in range(EVERY):
            lmp.command("run 1 pre no post no")
            if not tracked:
                continue
            c = contacts(lmp)
            v, w = per_atom(lmp, "v"), per_atom(lmp, "omega")
            x = per_atom(lmp, "x")
            touched = set()
            for a, b, r, e in c:
                i, j = int(a), int(b)
                g = i if i in tracked else (j if j in tracked else None)
                if g is None:
                    continue
                touched.add(g)
                nrm = (x[i - 1, :2] - x[j - 1, :2]) / r
                t = np.array([-nrm[1], nrm[0]])
                vt = abs(np.dot(v[i - 1, :2] - v[j - 1, :2], t) - 0.5 * r * (w[i - 1, 2] + w[j - 1, 2]))
                first.append((g, e, 0.5 * KT * (FRESH_FACTOR * vt * SCENE.dt) ** 2 + 1e-12))
            tracked -= touched
        pile_springs.append(contacts(lmp)[:, 3].max())
    return {"moved": moved_total, "near": near_after_move, "first": first, "pile": max(pile_springs)}


def test_frictional_silo_runs_in_both_engines_with_the_same_exits(tmp_path):
    a = run_scene(SCENE, tmp_path / "py", engine="python", echo=False).summary
    b = run_scene(SCENE, tmp_path / "lmp", engine="lmp", echo=False).summary
    deck = (tmp_path / "lmp" / "deck" / "in.silo").read_text()
    assert f"pair_style gran/wca friction {KT:g}" in deck
    for s in (a, b):
        assert s.settled and s.flow.state == "flowing" and s.exits > 10
    # one rank, the same library: the same trajectory, so the same exit log
    assert (tmp_path / "py" / "exits.log").read_text() == (tmp_path / "lmp" / "exits.log").read_text()


def test_recycled_grains_start_with_a_fresh_contact_history(tmp_path):
    out = run_scene(SCENE, tmp_path / "f", engine="python", echo=False,
                    hooks=RunHooks(after_deck=lambda lmp: {"follow": follow_recycling(lmp)})).summary
    f = out.extra["follow"]
    assert f["moved"] >= 5, f["moved"]                   # the recycler moved grains during the test
    assert f["near"] == [], f["near"]                    # placed clear of every disk: history empty
    assert len(f["first"]) >= 3, f["first"]              # recycled grains landed on the pile
    for g, e, bound in f["first"]:
        assert e <= bound, (g, e, bound)
    # springs in the pile are far larger than a fresh one's bound: a stale spring would be seen
    assert f["pile"] > 100 * float(np.median([b for _, _, b in f["first"]]))
