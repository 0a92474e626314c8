"""``compute dissipation/atom`` gives the same per-atom powers and the same dissipated energy on 1
and 2 MPI ranks, with newton on and off (``mpirun -np N lmp``): a dense drifting packing whose
disks cross the periodic boundary and migrate between ranks (ghost shares go to their owners by
the pair's reverse comm with newton on; the tallied energy travels with the atoms).

Reduced LJ units.  Fixed seed.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import dense_lattice, write_data

from support.mpi_decks import disk_deck_head, read_dump, run_grid

pytestmark = pytest.mark.mpi

#: run 0: the same pair terms per atom, summed in another order: round-off
REL_ROUNDOFF = 1.0e-12
#: after the run: round-off amplified by the dynamics (as test_pair_gran_wca_mpi's 1e-9)
REL_AFTER_RUN = 1.0e-9
RUN_STEPS = 300
PAPER = "1.0 1.0 100.0 100.0 0.5"


def deck(data) -> str:
    return disk_deck_head(data, "gran/wca", PAPER) + f"""\
compute d all dissipation/atom
compute dsum all reduce sum c_d[4] c_d[5]
fix nve all nve/sphere disc
fix 2d all enforce2d
timestep 1.0e-3
thermo_style custom step c_dsum[1] c_dsum[2]
thermo_modify format float %.17g
run 0
write_dump all custom ${{out}}.0 id c_d[1] c_d[2] c_d[4] modify sort id format float %.17g
run {RUN_STEPS // 2}
run {RUN_STEPS // 2}
write_dump all custom ${{out}}.1 id c_d[4] c_d[5] modify sort id format float %.17g
print "TOTAL $(c_dsum[2]:%.17g)"
"""


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("dissmpi")
    disks = dense_lattice(np.random.default_rng(2026), 24, 20, v_scale=2.0, w_scale=4.0)
    disks.v[:, 0] += 5.0    # drift: disks migrate between ranks
    data = write_data(tmp / "dense.data", disks)
    tags = run_grid(tmp, "diss", deck(data))
    out = {}
    for key, tag in tags.items():
        log = open(f"{tag}.log").read()
        total = float([ln for ln in log.splitlines() if ln.startswith("TOTAL ")][-1].split()[1])
        out[key] = (read_dump(f"{tag}.0"), read_dump(f"{tag}.1"), total)
    return out


def test_run0_powers_identical(runs):
    ref0 = runs[(1, "on")][0]
    assert ref0[:, 1].sum() > 0 and ref0[:, 2].sum() > 0
    scale = np.abs(ref0[:, 1:]).max()
    for key, (d0, _, _) in runs.items():
        assert np.array_equal(d0[:, 0], ref0[:, 0]), key
        assert np.abs(d0[:, 1:] - ref0[:, 1:]).max() <= REL_ROUNDOFF * scale, key


def test_dissipated_energy_same_totals(runs):
    ref_total = runs[(1, "on")][2]
    ref1 = runs[(1, "on")][1]
    assert ref_total > 0
    for key, (_, d1, total) in runs.items():
        assert total == pytest.approx(ref_total, rel=REL_AFTER_RUN), key
        # per atom too: the energy followed its atom through migration
        assert np.allclose(d1[:, 2], ref1[:, 2], rtol=0, atol=REL_AFTER_RUN * np.abs(ref1[:, 2]).max()), key
        assert total == pytest.approx(d1[:, 2].sum(), rel=1e-12), key
