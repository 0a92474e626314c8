"""Rough side walls never meet a recycled grain one rounding error beyond their plane.

The recycler puts a grain against a side wall at the grain-centre limit x_hi - r with v_x = 0 and its
inlet velocity; ``displace_atoms`` adds (target - old x) to the old x, and a + (b - a) exceeds b by one
rounding error for about one old position in twelve. ``fix silo/wall/rough`` reflects any grain on or
beyond its plane (a new velocity from the wall's rule), so with planes at the limit such a placement
would lose the recycler's velocity; LAMMPS's ``wall/reflect/stochastic``, used before, divided by
v_x = 0 there and wrote NaN coordinates (four of seven rough-wall runs of Fig. 7, docs/reproduction.md).
The deck puts the rough walls' planes ROUGH_PLANE_MARGIN outside the limit.
"""

import math

import numpy as np
import pytest

from silo_lmp.deck.motion import ROUGH_PLANE_MARGIN, rough_plane_margin, side_walls
from silo_lmp.scene import Container, Grains, Scene, SiloLayout, Walls

#: random old positions tried (fixed seed): enough to hit the rounding case thousands of times
N_TRIES = 100_000


def rough_layout(width=30.0):
    # the hole does not matter here; it stays in the continuous feed's measured range (W >= 2.4 D)
    hole = min(10.0, width / 2.4)
    sc = Scene(name="r", grains=Grains(n=200), container=Container(width=width, hole=hole, walls=Walls(type="rough")))
    return SiloLayout(sc.normalised())


def planes(layout):
    (fix,) = side_walls(layout)
    args = list(fix.args)
    return float(args[args.index("xlo") + 1]), float(args[args.index("xhi") + 1])


def test_rounded_placements_at_the_wall_stay_inside_the_rough_planes():
    layout = rough_layout()
    lo, hi = planes(layout)
    old = np.random.default_rng(7).uniform(layout.reflect_lo, layout.reflect_hi, N_TRIES)
    crossed = []
    for limit, plane, beyond in ((layout.reflect_hi, hi, np.greater), (layout.reflect_lo, lo, np.less)):
        placed = old + (limit - old)              # what displace_atoms computes
        crossed.append(beyond(placed, limit).any())
        assert not beyond(placed, plane).any()    # never reaches the wall's plane
        assert np.isclose(abs(plane - limit), ROUGH_PLANE_MARGIN, rtol=1e-3)
        assert rough_plane_margin(limit) == ROUGH_PLANE_MARGIN   # a silo of ordinary width
    assert any(crossed)                           # the failure mode is real without the margin


#: the margin must stay this many rounding errors (units in the last place of the wall position)
#: clear of the plane: displace_atoms' a + (b - a) is off by at most one
MIN_MARGIN_ULPS = 1000
#: and below this fraction of a grain diameter, so that no grain feels the wall moved
MAX_MARGIN_DIAMETERS = 1e-6


def deck_planes(layout):
    """(xlo, xhi) of the rough walls as LAMMPS reads them: parsed from the rendered deck line."""
    words = side_walls(layout)[0].line().split()
    return float(words[words.index("xlo") + 1]), float(words[words.index("xhi") + 1])


@pytest.mark.parametrize("width", [12.0, 30.0, 333.3, 2500.0, 20001.7])
def test_the_deck_keeps_a_margin_far_above_rounding_and_far_below_anything_physical(width):
    """The margin as written in the deck text (not the Python constant): on both walls, outside
    the grain-centre limit by many rounding errors of the wall position, and by far less than
    a grain diameter. The widths include limits that are not short decimals and walls more than
    1000 lengths out, where the deck's 12 significant digits would round a 1e-9 margin away."""
    layout = rough_layout(width)
    lo, hi = deck_planes(layout)
    d = layout.scene.grains.diameter
    for margin, limit in ((hi - layout.reflect_hi, layout.reflect_hi), (layout.reflect_lo - lo, layout.reflect_lo)):
        assert MIN_MARGIN_ULPS * math.ulp(limit) < margin < MAX_MARGIN_DIAMETERS * d, (width, margin)
