"""Rough side walls never meet a recycled grain one rounding error beyond their plane.

The recycler puts a grain against a side wall at the grain-centre limit x_hi - r with v_x = 0 and its
inlet velocity; ``displace_atoms`` adds (target - old x) to the old x, and a + (b - a) exceeds b by one
rounding error for about one old position in twelve. ``fix silo/wall/rough`` reflects any grain on or
beyond its plane (a new velocity from the wall's rule), so with planes at the limit such a placement
would lose the recycler's velocity; LAMMPS's ``wall/reflect/stochastic``, used before, divided by
v_x = 0 there and wrote NaN coordinates (four of seven rough-wall runs of Fig. 7, docs/reproduction.md).
The deck puts the rough walls' planes ROUGH_PLANE_MARGIN outside the limit.
"""

import numpy as np

from silo_lmp.deck.motion import ROUGH_PLANE_MARGIN, side_walls
from silo_lmp.scene import Container, Grains, Scene, SiloLayout, Walls

#: random old positions tried (fixed seed): enough to hit the rounding case thousands of times
N_TRIES = 100_000


def rough_geometry(width=30.0):
    sc = Scene(name="r", grains=Grains(n=200), container=Container(width=width, hole=10.0, walls=Walls(type="rough")))
    return SiloLayout(sc.normalised())


def planes(geom):
    (fix,) = side_walls(geom)
    args = list(fix.args)
    return float(args[args.index("xlo") + 1]), float(args[args.index("xhi") + 1])


def test_rounded_placements_at_the_wall_stay_inside_the_rough_planes():
    geom = rough_geometry()
    lo, hi = planes(geom)
    old = np.random.default_rng(7).uniform(geom.reflect_lo, geom.reflect_hi, N_TRIES)
    crossed = []
    for limit, plane, beyond in ((geom.reflect_hi, hi, np.greater), (geom.reflect_lo, lo, np.less)):
        placed = old + (limit - old)              # what displace_atoms computes
        crossed.append(beyond(placed, limit).any())
        assert not beyond(placed, plane).any()    # never reaches the wall's plane
        assert np.isclose(abs(plane - limit), ROUGH_PLANE_MARGIN, rtol=1e-3)
    assert any(crossed)                           # the failure mode is real without the margin


def test_margin_is_far_below_anything_physical():
    geom = rough_geometry()
    assert ROUGH_PLANE_MARGIN < 1e-6 * geom.scene.grains.diameter
