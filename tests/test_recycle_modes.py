"""fix silo/recycle options: periodic-y variant (Figs. 12-13), single pass (parking), bad input."""

from __future__ import annotations

import numpy as np
import pytest

from silo_lmp.lmp import new_lammps
from support.recycle_decks import BASE_Y, RC, TRI_D, SiloDeck, read_dump, read_dump_frames, run_deck

DROP = 2.0
PARK_DEPTH = 10.0  # fix default: parking zone starts (drop + 10) d below the base
GAP_FRACTION = 0.05


def test_periodic_mode_logs_each_pass_once(tmp_path):
    """No repositioning: grains fall out of the bottom and re-enter at the top (image flag iy
    drops by one per wrap). Each pass through the base is one exit: exits of grain i equal its
    number of wraps, plus one if it is below the base now (exited, not yet wrapped)."""
    deck = SiloDeck(mode="periodic", periodic_y=True, steps=6000, every=500, fill_top=22.0, dump_moves=False)
    res = run_deck(deck, tmp_path)
    log = res.exits()
    fin = read_dump(tmp_path / "final.dump")
    grains = fin["type"] == 1
    ids = fin["id"][grains].astype(int)
    wraps = -fin["iy"][grains].astype(int)
    assert wraps.min() >= 0 and wraps.sum() >= 10  # grains did wrap around
    below = fin["y"][grains] < BASE_Y
    expected = wraps + below.astype(int)
    counts = {i: 0 for i in ids}
    for r in log:
        counts[int(r[1])] += 1
    assert [counts[i] for i in ids] == expected.tolist()
    assert len(log) == res.final["exits"] == expected.sum()
    assert res.final["natoms"] == len(fin["id"])


def test_single_pass_parks_grains_frozen_in_slots(tmp_path):
    deck = SiloDeck(mode="single", steps=4000, every=200)
    res = run_deck(deck, tmp_path)
    d = deck.diameter
    park = BASE_Y - (DROP + PARK_DEPTH) * d
    pitch = max(d, RC) + RC + GAP_FRACTION * d  # grain extent + contact (r_i + r_j) + gap
    ncol = int((deck.x_hi - deck.x_lo) / pitch)
    fin = read_dump(tmp_path / "final.dump")
    grains = fin["type"] == 1
    parked = grains & (fin["y"] < park)
    assert parked.sum() == res.final["parked"] >= 10
    assert res.final["parked"] + res.final["pending"] == res.final["exits"] == len(res.exits())
    assert res.final["recycled"] == 0 and res.final["natoms"] == len(fin["id"])
    # parked grains sit exactly on distinct slots and are at rest
    slots = {(round((x - deck.x_lo) / pitch - 0.5), round((park - y) / pitch - 0.5)) for x, y in zip(fin["x"][parked], fin["y"][parked])}
    assert len(slots) == parked.sum()
    for col, row in slots:
        assert 0 <= col < ncol and row >= 0
    xs = deck.x_lo + (np.round((fin["x"][parked] - deck.x_lo) / pitch - 0.5) + 0.5) * pitch
    np.testing.assert_allclose(fin["x"][parked], xs, atol=1e-9)
    np.testing.assert_allclose(fin["vx"][parked], 0.0, atol=1e-12)
    np.testing.assert_allclose(fin["vy"][parked], 0.0, atol=1e-12)
    # frozen: the grains parked at the first call that parked any have not moved since
    for s in res.move_steps():
        post = read_dump(tmp_path / f"post.{s}.dump")
        p0 = (post["type"] == 1) & (post["y"] < park)
        if p0.any():
            np.testing.assert_allclose(fin["x"][p0], post["x"][p0], atol=1e-12)
            np.testing.assert_allclose(fin["y"][p0], post["y"][p0], atol=1e-12)
            break


BASE = [
    "units lj", "dimension 2", "atom_style sphere", "boundary f m p",
    "region box block 0 10 0 10 -0.5 0.5", "create_box 1 box",
    "create_atoms 1 single 5 5 0", "pair_style gran/wca", "pair_coeff * * 1 1 100 100 0.5",
]


@pytest.mark.parametrize(
    "args, words",
    [
        ("base_y 0 x_lo 0 x_hi 10", "diameter"),
        ("base_y 0 x_lo 5 x_hi 1 diameter 1", "x_hi"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 mode sideways", "mode"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 colour red", "colour"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 grain rigid nosuchfix", "nosuchfix"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 mode periodic", "periodic"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 vin fast", "vin"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 jitter 2", "jitter"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 vmax 0", "vmax"),
        ("base_y 0 x_lo 0 x_hi 10 diameter 1 vin constant 2 vmax 3", "vmax"),
    ],
)
def test_bad_fix_arguments_name_the_key(args, words):
    lmp = new_lammps()
    try:
        for c in BASE:
            lmp.command(c)
        with pytest.raises(Exception, match=words):
            lmp.command(f"fix rec all silo/recycle {args}")
    finally:
        lmp.close()


def test_command_needs_a_recycle_fix():
    lmp = new_lammps()
    try:
        for c in BASE:
            lmp.command(c)
        lmp.command("fix nve all nve/sphere")
        with pytest.raises(Exception, match="expected silo/recycle"):
            lmp.command("silo_recycle nve")
        with pytest.raises(Exception, match="no fix with ID"):
            lmp.command("silo_recycle nothere")
    finally:
        lmp.close()


def test_single_pass_parks_rigid_triangles(tmp_path):
    """Parked rigid bodies are at rest, whole and rigid (rigid/small integrates them with zero
    force: the fix's braking force replaces gravity below the parking level)."""
    from test_recycle_rigid import SHAPE_ATOL, _shapes_ok
    from support.recycle_decks import TRI_D

    deck = SiloDeck(grain="triangle", mode="single", width=21.0, hole=9.0, steps=6000, every=500, gravity=5.0, seed=11)
    res = run_deck(deck, tmp_path)
    fin = read_dump(tmp_path / "final.dump")
    park = BASE_Y - (DROP + PARK_DEPTH) * TRI_D
    p = (fin["mol"] > 0) & (fin["y"] < park)
    assert p.sum() == 4 * res.final["parked"] and res.final["parked"] >= 10
    np.testing.assert_allclose(fin["vx"][p], 0.0, atol=1e-12)
    np.testing.assert_allclose(fin["vy"][p], 0.0, atol=1e-12)
    assert _shapes_ok(fin) < SHAPE_ATOL
    assert res.final["natoms"] == len(fin["id"])


def test_single_mode_must_follow_force_fixes():
    lmp = new_lammps()
    try:
        for c in BASE:
            lmp.command(c)
        lmp.command("comm_modify vel yes")
        lmp.command("fix nve all nve/sphere")
        lmp.command("fix rec all silo/recycle base_y 1 x_lo 0 x_hi 10 diameter 1 mode single park -20")
        lmp.command("fix grav all gravity 10 vector 0 -1 0")
        lmp.command("fix 2d all enforce2d")  # allowed after: only zeroes z
        with pytest.raises(Exception, match="must be defined after fix grav"):
            lmp.command("run 0")
    finally:
        lmp.close()


def _replicate_periodic_rule(frames, rearm):
    """Exits per molecule from per-step centroid states, by the fix's documented rule (independent
    re-implementation): an armed grain exits when its centre of mass is below the base moving down
    (periodic mode: a grain wrapping upward through the box top arrives below the base moving up);
    it is re-armed once its centre is `rearm` above the base (e.g. after wrapping to the top)."""
    armed, counts = {}, {}
    for _step, fr in frames:
        for m, y, vy in zip(fr["mol"].astype(int), fr["y"], fr["vy"]):
            if armed.get(m, True):
                if y < BASE_Y and vy < 0.0:
                    armed[m] = False
                    counts[m] = counts.get(m, 0) + 1
            elif y >= BASE_Y + rearm:
                armed[m] = True
    return counts


def test_periodic_mode_rigid_triangles(tmp_path):
    """Periodic y with rigid/small bodies: exits per molecule equal an independent replay of the
    rule on per-step centroid states (the centroid disk is the body's centre of mass), and at least
    the number of downward wraps of its body; the centroid disk carries the body's image flag."""
    deck = SiloDeck(grain="triangle", mode="periodic", periodic_y=True, width=21.0, hole=9.0, steps=8000,
                    gravity=5.0, fill_top=25.0, dump_moves=False, seed=11, dump_track="centroids")
    res = run_deck(deck, tmp_path)
    fin = read_dump(tmp_path / "final.dump")
    c = fin["type"] == 3
    mol = fin["mol"][c].astype(int)
    counts = {m: 0 for m in mol}
    for r in res.exits():
        counts[int(r[1])] += 1
    assert (-fin["iy"][c]).sum() >= 10
    # default rearm = max(drop, 1) d with drop = 2 (docs/recycler.md)
    replay = _replicate_periodic_rule(read_dump_frames(tmp_path / "track.dump"), rearm=2.0 * TRI_D)
    assert [counts[m] for m in mol] == [replay.get(m, 0) for m in mol]
    # every net downward wrap is a fall through the hole that was logged
    assert all(counts[m] >= -iy for m, iy in zip(mol, fin["iy"][c].astype(int)))


#: grains placed below the base at the start: all due at the first silo_recycle
EARLY = tuple((x, -4.0) for x in (4.0, 5.5, 7.0, 8.5, 10.0))


@pytest.mark.mpi
def test_same_placement_on_1_2_4_ranks(tmp_path):
    """From the same state, one relocation gives the same positions and velocities on 1, 2 and
    4 ranks (rank 0 decides, ties and jitter use one seeded stream; one step of dynamics before
    differs only by summation order)."""
    out = {}
    for n in (1, 2, 4):
        deck = SiloDeck(steps=1, every=1, extra_grains=EARLY, seed=5, processors="1 4 1" if n == 4 else "* 1 1")
        res = run_deck(deck, tmp_path / f"np{n}", nprocs=n)
        assert res.final["recycled"] == len(EARLY)
        out[n] = read_dump(res.folder / "post.1.dump")
    # lattice grains get rank-dependent ids from create_atoms; the extra grains (created one by one
    # afterwards) have the same ids everywhere: the 5 highest grain ids
    def early(d):
        g = np.flatnonzero(d["type"] == 1)
        k = g[np.argsort(d["id"][g])[-len(EARLY):]]
        return np.column_stack([d["x"][k], d["y"][k], d["vx"][k], d["vy"][k]])

    def everything(d):
        a = np.column_stack([d["x"], d["y"], d["vx"], d["vy"]])
        return a[np.lexsort((np.round(a[:, 1], 6), np.round(a[:, 0], 6)))]

    assert np.all(early(out[1])[:, 1] > BASE_Y)  # they were moved up onto the surface
    for n in (2, 4):
        np.testing.assert_allclose(early(out[n]), early(out[1]), rtol=0, atol=1e-10)
        np.testing.assert_allclose(everything(out[n]), everything(out[1]), rtol=0, atol=1e-10)
