"""Every canonical deck runs a few hundred steps under plain lmp on 1 and 2 MPI ranks.

The run-length knobs are shortened with -var (settle 2 x 100 steps, not strict,
200 flow steps); thermo_modify lost error in the deck makes a lost atom fail
the run, and we also check the atom count printed when the hole opens.
"""

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from silo_lmp.deck.canonical import inputs_dir

BIN = Path(sys.executable).parent
INPUTS = inputs_dir(Path(__file__).resolve().parents[1])
DECKS = sorted(p.name for p in INPUTS.iterdir() if (p / "in.silo").is_file())
SHORT = ["-var", "settle_chunk", "100", "-var", "settle_max_chunks", "2", "-var", "settle_strict", "0",
         "-var", "flow_steps", "200"]


def n_atoms(deck: Path) -> int:
    return int(re.search(r"^(\d+) atoms$", (deck / "silo.data").read_text(), re.M).group(1))


@pytest.mark.mpi
@pytest.mark.parametrize("np_", [1, 2])
@pytest.mark.parametrize("name", DECKS)
def test_canonical_deck_runs(name, np_, tmp_path):
    src = INPUTS / name
    work = tmp_path / name
    shutil.copytree(src, work)
    cmd = [str(BIN / "lmp"), "-in", "in.silo", "-log", "log.lammps", *SHORT]
    if np_ > 1:
        cmd = [str(BIN / "mpirun"), "-np", str(np_), *cmd]
    out = subprocess.run(cmd, cwd=work, capture_output=True, text=True, timeout=120)
    text = out.stdout + out.stderr
    assert out.returncode == 0 and "ERROR" not in text, text[-3000:]
    m = re.search(r"^silo-lmp: hole opened at step \d+ with (\d+) atoms", text, re.M)
    assert m and int(m.group(1)) == n_atoms(src)
    assert re.search(r"^silo-lmp: flow done at step 400$", text, re.M)
    # the thermo atom count never changes (no lost or deleted atoms)
    counts = {int(c) for c in re.findall(r"^\s+\d+\s+(\d+)\s+\S+\s+\S+\s+\S+\s*$", text, re.M)}
    assert counts == {n_atoms(src)}
