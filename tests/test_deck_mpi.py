"""Same physics on 1 and 2 MPI ranks: a deck's first steps give the same trajectories.

The initial state comes from the data file, so both runs start bit-identical;
afterwards only the summation order of forces differs between rank counts.
Over SHORT_STEPS steps of falling and first collisions that roundoff (1e-16)
grows to far below TOL, while a real difference (ghost velocities missing from
the damping, a body split across ranks, a wall lost at a subdomain boundary)
changes positions by orders of magnitude more.
"""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from silo_lmp.deck import write_deck
from silo_lmp.scene import Container, Dump, Flow, Grains, Outputs, Protocol, Scene, Walls

BIN = Path(sys.executable).parent
SHORT_STEPS = 400
#: positions must agree to this (length units: r_c for disks, sigma for triangles); see the module docstring
TOL = 1e-6


def final_frame(path: Path) -> np.ndarray:
    lines = path.read_text().splitlines()
    starts = [i for i, ln in enumerate(lines) if ln.startswith("ITEM: TIMESTEP")]
    i = starts[-1]
    n = int(lines[i + 3])
    rows = np.array([[float(v) for v in ln.split()] for ln in lines[i + 9:i + 9 + n]])
    return rows[np.argsort(rows[:, 0])]


def run(scene, work: Path, np_: int) -> np.ndarray:
    write_deck(scene, work)
    cmd = [str(BIN / "lmp"), "-in", "in.silo", "-log", "none", "-var", "settle_chunk", str(SHORT_STEPS),
           "-var", "settle_max_chunks", "1", "-var", "settle_strict", "0", "-var", "flow_steps", "0"]
    if np_ > 1:
        cmd = [str(BIN / "mpirun"), "-np", str(np_), *cmd]
    out = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, (out.stdout + out.stderr)[-2000:]
    return final_frame(work / "dump.lammpstrj")


SCENES = {
    "disks": Scene(name="mpi_disks", grains=Grains(n=300), container=Container(width=16, hole=5),
                   protocol=Protocol(flow=Flow(mode="none"))),
    # rough walls (about 10 reflections in these steps): their random numbers are keyed on atom id, step
    # and wall, not on the rank (LAMMPS's wall/reflect/stochastic seeds one stream per rank)
    "rough": Scene(name="mpi_rough", grains=Grains(n=300), container=Container(width=16, hole=5, walls=Walls(type="rough")),
                   protocol=Protocol(flow=Flow(mode="none"))),
    "triangles": Scene(name="mpi_tri", grains=Grains(model="triangle", n=60), container=Container(width=20, hole=8),
                       protocol=Protocol(flow=Flow(mode="none"))),
}


@pytest.mark.mpi
@pytest.mark.parametrize("kind", sorted(SCENES))
def test_one_and_two_ranks_agree(kind, tmp_path):
    s = SCENES[kind]
    cols = ("id", "x", "y", "vx", "vy") + (("mol",) if kind == "triangles" else ())
    s = Scene(**{**s.__dict__, "outputs": Outputs(dump=Dump(every=SHORT_STEPS, columns=cols, phases=("settle",)))})
    a = run(s, tmp_path / "np1", 1)
    b = run(s, tmp_path / "np2", 2)
    assert a.shape == b.shape and np.array_equal(a[:, 0], b[:, 0])
    assert np.abs(a[:, 1:3] - b[:, 1:3]).max() < TOL
    # the grains moved (fell and collided), so agreement is not trivial
    moved = np.abs(a[:, 3:5]).max()
    assert moved > 1.0
