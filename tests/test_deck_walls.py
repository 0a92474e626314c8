"""Side-wall commands of the deck acting on one disk: elastic is specular with spin
unchanged; rough absorbs energy and randomises the direction (Sec. III B)."""

import math

import numpy as np
import pytest

from silo_lmp.deck import motion
from silo_lmp.lmp import new_lammps
from silo_lmp.scene import Container, Grains, Scene, SiloLayout, Walls

#: impact speed towards the wall and initial spin (reduced units)
V_IN, SPIN = 3.0, 2.0


def bounce(wall_type, seed=12345, vy=0.5):
    """One disk launched at the right side wall of a W = 10 silo; returns (v, omega) after."""
    s = Scene(seed=seed, grains=Grains(n=1), container=Container(width=10, hole=2, walls=Walls(type=wall_type)),
              gravity=1e-9).normalised()
    layout = SiloLayout(s)
    walls = [c.render() for c in motion.side_walls(layout)]
    lmp = new_lammps()
    try:
        lmp.commands_list([
            "units lj", "dimension 2", "atom_style sphere", "boundary f f p", "comm_modify vel yes",
            "region box block -8 8 -8 8 -0.5 0.5", "create_box 1 box",
            f"create_atoms 1 single {layout.reflect_hi - 1.0} 0 0",
            f"set atom 1 diameter {s.grains.r_c} mass 1.0 vx {V_IN} vy {vy} omega 0 0 {SPIN}",
            "group grains type 1",
            "pair_style zero 1.0", "pair_coeff * *",
            "fix integrate grains nve/sphere disc", *walls, "fix 2d all enforce2d",
            "timestep 0.001", "run 1000",
        ])
        v = np.array(lmp.numpy.extract_atom("v")[0][:2])
        w = float(lmp.numpy.extract_atom("omega")[0][2])
        x = float(lmp.numpy.extract_atom("x")[0][0])
    finally:
        lmp.close()
    return v, w, x, layout


def test_elastic_wall_is_specular_and_keeps_spin():
    v, w, x, layout = bounce("elastic")
    assert v[0] == pytest.approx(-V_IN, rel=1e-12)  # normal component reversed
    assert v[1] == pytest.approx(0.5, rel=1e-12)     # tangential unchanged
    assert w == SPIN
    assert x < layout.reflect_hi


def test_rough_wall_absorbs_energy_in_a_random_direction():
    speeds, dirs = [], []
    for seed in (11, 12, 13, 14, 15, 16):
        v, w, x, layout = bounce("rough", seed=seed)
        assert x < layout.reflect_hi and v[0] < 0  # sent back into the container
        assert w == SPIN  # the rule leaves the spin unchanged (as LAMMPS's wall/reflect/stochastic did)
        speeds.append(math.hypot(*v))
        dirs.append(math.atan2(v[1], v[0]))
    # wall temperature 0.01 -> rms speed ~ 0.1, far below the impact speed |v| = 3.04
    assert max(speeds) < 0.2 * math.hypot(V_IN, 0.5)
    assert np.std(dirs) > 0.05  # directions differ between seeds
