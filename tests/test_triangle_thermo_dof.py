"""The thermo temperature of triangle decks: ``fix rigid/small`` removes the disks' spin dof from
``thermo_temp`` too (compute temp never counted them), which made LAMMPS stop at step 0 with
"Temperature compute degrees of freedom < 0" in containers with few wall disks (periodic y, wide
silos). The deck gives them back (deck/motion.py ``thermo_temp_dof``).

Independent check: the count LAMMPS reports (2 KE / T from the thermo output) must equal
3 per rigid body (2 translations + 1 rotation) + 2 per wall disk - 2 (centre of mass), and the
periodic-y silo that crashed before runs.
"""

import os

import pytest

from silo_lmp.deck.writer import write_deck
from silo_lmp.lmp import new_lammps
from silo_lmp.scene import Container, Fill, Flow, Grains, Protocol, Scene


def dof_after_setup(scene, folder):
    deck = write_deck(scene, folder)
    cwd = os.getcwd()
    os.chdir(folder)
    try:
        lmp = new_lammps(["-var", "deck_dir", ".", "-var", "settle_max_chunks", "1", "-var", "settle_chunk", "100",
                          "-var", "settle_strict", "0", "-screen", "none", "-log", "none"])
        lmp.file(str(deck))
        lmp.command("run 0")
        ke, temp = lmp.get_thermo("ke"), lmp.get_thermo("temp")
        n_atoms = lmp.get_natoms()
        lmp.close()
    finally:
        os.chdir(cwd)
    return 2.0 * ke / temp, n_atoms  # boltz = 1 in lj units


@pytest.mark.parametrize("mode,n,width,hole,packing", [
    ("recycle", 60, 24.0, 9.0, None),     # many wall disks: ran before too, now with the right count
    ("periodic", 1500, 80.0, 16.0, 0.45),  # Fig. 12 at W = 80 (docs/reproduction.md): dof < 0 before the fix
])
def test_thermo_dof_counts_three_per_triangle_and_the_run_starts(tmp_path, mode, n, width, hole, packing):
    fill = Fill(packing=packing) if packing else Fill()
    sc = Scene(name="tri", grains=Grains(model="triangle", n=n), container=Container(width=width, hole=hole),
               protocol=Protocol(fill=fill, flow=Flow(mode=mode, steps=100))).normalised()
    dof, n_atoms = dof_after_setup(sc, tmp_path / mode)
    n_walls = n_atoms - n * sc.grains.disks_per_grain
    assert dof == pytest.approx(3 * n + 2 * n_walls - 2, abs=1e-6)
    if mode == "periodic":
        # the count the default would have had: 2 per atom - 9 per body - 2 < 0
        assert 2 * n_atoms - 9 * n - 2 < 0
