"""``pair_style gran/wca`` gives the same forces and torques on 1 and 2 MPI
ranks, with newton on and off (``mpirun -np N lmp -in deck``), before and after a
short damped run in which disks migrate between ranks.

Reduced LJ units.  Fixed seeds.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import dense_lattice, write_data

from support import reference_wca as ref
from support.mpi_decks import disk_deck_head, read_dump, run_grid

pytestmark = pytest.mark.mpi

#: run 0: every rank count / newton setting sums the same pair terms per atom,
#: possibly in another order: roundoff, 1e-12 of the per-atom force scale
#: (see REL_ROUNDOFF in test_pair_gran_wca.py)
REL_ROUNDOFF = 1.0e-12
#: after RUN_STEPS steps roundoff differences (1e-16) are amplified by the
#: dynamics; measured <= 1e-11 relative after 300 steps; 1e-9 still exposes any
#: communication error (a missing ghost spin or torque is O(1))
REL_AFTER_RUN = 1.0e-9
RUN_STEPS = 300
#: sigma/time, see mpi_runs
DRIFT_SPEED = 5.0
PAPER = "1.0 1.0 100.0 100.0 0.5"

def deck(data, coeff: str, steps: int) -> str:
    """Forces after run 0 (dump .0), state after ``steps`` damped steps (dump .1)."""
    return disk_deck_head(data, "gran/wca", coeff) + f"""\
fix nve all nve/sphere disc
fix 2d all enforce2d
timestep 1.0e-3
thermo 100
run 0
write_dump all custom ${{out}}.0 id fx fy fz tqx tqy tqz modify sort id format float %.17g
run {steps}
write_dump all custom ${{out}}.1 id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
"""


@pytest.fixture(scope="module")
def mpi_runs(tmp_path_factory, request):
    """Run the deck on {1, 2} ranks x newton {on, off}; return dumps and the disks."""
    tmp = tmp_path_factory.mktemp("mpi")
    disks = dense_lattice(np.random.default_rng(2026), 24, 20, v_scale=2.0, w_scale=4.0)
    # uniform drift (untouched by the relative damping): the packing slides by
    # DRIFT_SPEED * RUN_STEPS * dt = 1.5 sigma, so disks migrate between ranks
    disks.v[:, 0] += DRIFT_SPEED
    data = write_data(tmp / "dense.data", disks)
    tags = run_grid(tmp, "wca", deck(data, PAPER, RUN_STEPS))
    out = {key: (read_dump(f"{tag}.0"), read_dump(f"{tag}.1")) for key, tag in tags.items()}
    return disks, out


def test_run0_forces_identical_across_ranks_and_newton(mpi_runs):
    disks, out = mpi_runs
    box = disks.box[:2, 1] - disks.box[:2, 0]
    res = ref.all_pairs_2d(disks.x[:, :2], disks.v[:, :2], disks.omega[:, 2], box,
                           1.0, 1.0, 100.0, 100.0, 0.5)
    tol = REL_ROUNDOFF * (res["fscale"] + 1.0)
    base = out[(1, "on")][0]
    assert np.array_equal(base[:, 0], np.arange(1, len(disks.x) + 1))
    assert np.all(np.abs(base[:, 1:3] - res["f"]).max(axis=1) <= tol)
    assert np.all(np.abs(base[:, 6] - res["tau"]) <= tol)
    for key, (d0, _) in out.items():
        assert np.all(np.abs(d0[:, 1:] - base[:, 1:]).max(axis=1) <= tol), key


def test_state_after_run_identical_across_ranks_and_newton(mpi_runs):
    disks, out = mpi_runs
    base = out[(1, "on")][1]
    # the run must move disks across the rank boundary (x = half the box on 2 ranks)
    half = 0.5 * (disks.box[0, 0] + disks.box[0, 1])
    x0 = disks.x[:, 0]
    x1 = base[:, 1]
    assert np.sum((x0 < half) != (x1 < half)) >= 3
    for key, (_, d1) in out.items():
        for col in range(1, d1.shape[1]):
            a, b = d1[:, col], base[:, col]
            assert np.allclose(a, b, rtol=0, atol=REL_AFTER_RUN * (np.abs(b).max() + 1.0)), \
                (key, col)
