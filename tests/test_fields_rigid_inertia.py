"""Rotational kinetic energy of rigid triangles in the maps (Figs. 14-15 for triangles) against LAMMPS.

A few flowing triangles (fix rigid/small, the paper's grains); at one step LAMMPS's own
``compute erotate/rigid`` and ``compute ke/rigid`` of the rigid-body fix give the bodies'
rotational and translational kinetic energies (from the principal moments rigid/small computes from
the member disks: corners m r^2 plus a sphere's 0.4 m (r_c/2)^2 per finite-size member). The maps
rebuild each grain's spin from its member disks' velocities (molecule ids) and use the scene's
moment of inertia: their area integrals must equal LAMMPS's totals. A moment of inertia without the
members' own 0.4 m (r_c/2)^2 (point-mass corners) would be 14 % low: the test would fail.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from silo_lmp.analysis import FieldMaps, GrainTrajectory, Grid
from silo_lmp.deck import write_deck
from silo_lmp.lmp import new_lammps
from silo_lmp.scene import Container, Grains, Protocol, Scene
from silo_lmp.scene.model import Flow

#: LAMMPS writes the dump with 15 significant digits (format below); float32 positions in the reader
#: give ~1e-6 relative error on r x v: energies agree to this
REL = 1e-4


def test_map_rotational_ke_of_triangles_equals_lammps_erotate_rigid(tmp_path):
    s = Scene(name="tri", grains=Grains(model="triangle", n=40), container=Container(width=30, hole=10),
              protocol=Protocol(flow=Flow(mode="recycle", steps=2000))).normalised()
    g = s.grains
    deck = write_deck(s, tmp_path / "deck")
    args = ["-log", "none", "-screen", "none", "-var", "deck_dir", str(deck.parent),
            "-var", "settle_chunk", "2000", "-var", "settle_max_chunks", "1", "-var", "settle_strict", "0"]
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        lmp = new_lammps(args)
        lmp.file(str(deck))
        lmp.command("compute erot_test grains erotate/rigid integrate")
        lmp.command("compute ke_test grains ke/rigid integrate")
        lmp.command("thermo_style custom step c_erot_test c_ke_test")
        lmp.command("run 0")
        erot = lmp.extract_compute("erot_test", 0, 0)
        ke = lmp.extract_compute("ke_test", 0, 0)
        lmp.command("write_dump grains custom tri.dump id type mol x y z vx vy vz "
                    "modify sort id format float %.15g")
    finally:
        os.chdir(cwd)
        lmp.close()
    assert erot > 0 and ke > 0   # the grains move and spin
    tr = GrainTrajectory(tmp_path / "tri.dump", dt=s.dt, grouping="mol")
    fm = FieldMaps(tr, Grid.regular(-40, 40, -40, 200, 2.0), inertia=g.moment_of_inertia,
                   disk_diameter=g.r_c).run()
    area = fm.grid.bin_area
    assert tr.frame(0).n_grains == g.n   # every grain inside the grid
    assert float(np.sum(fm.ke_rot_density * area)) == pytest.approx(erot, rel=REL)
    assert float(np.sum(fm.ke_trans_density * area)) == pytest.approx(ke, rel=REL)
    # the members' own inertia matters: point-mass corners alone would miss it
    a = 0.5 * g.r_c
    point = g.moment_of_inertia - 4 * 0.4 * g.mass * a * a
    assert point / g.moment_of_inertia < 0.9
