"""``pair_style gran/wca friction k_t`` on 1 and 2 MPI ranks, newton on and off
(``mpirun -np N lmp -in deck``): the contact history follows a contact that is
moved rigidly across the subdomain boundary (atoms migrate between ranks), and a
dense frictional packing in motion evolves identically on 1 and 2 ranks.

Reduced LJ units.  Fixed seeds.  See tests/test_pair_gran_wca_friction.py for
the single-rank physics.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import dense_lattice, write_data
from test_pair_gran_wca_friction import DT, KT, PHI_FLIP, REL_ROUNDOFF, pair_disks
from test_pair_gran_wca_friction import _current_plugin  # noqa: F401  (autouse fixture)

from support.mpi_decks import disk_deck_head, run_grid

pytestmark = pytest.mark.mpi

#: as in test_pair_gran_wca_mpi.py: roundoff amplified by RUN_STEPS of dynamics;
#: a lost or doubled spring on migration is O(k_t xi) ~ O(1)
REL_AFTER_RUN = 1.0e-9
RUN_STEPS = 300
DRIFT_SPEED = 5.0
#: rigid moves of the driven pair (sigma): 8 x 0.3 carries both disks across x = 6
MOVES = 8
MOVE = 0.3
DRIVE_U, DRIVE_STEPS = 0.2, 5

#: the dense packing's pair coefficients (the paper's damping)
DENSE = "1.0 1.0 100.0 100.0 0.5"


def head(data, coeff: str = DENSE) -> str:
    """The decks' opening: the frictional pair style, ranks split along x, the test's time step."""
    return disk_deck_head(data, f"gran/wca friction {KT}", coeff, processors="* 1 1") + \
        f"timestep {DT}\nthermo_modify norm no\n"


def pair_deck(data):
    lines = [head(data, "1.0 1.0 0 0 0.5"),
             "group two id 2",
             f"velocity two set {-DRIVE_U * np.sin(PHI_FLIP):.17g} "
             f"{DRIVE_U * np.cos(PHI_FLIP):.17g} 0", f"run {DRIVE_STEPS}",
             "velocity all set 0 0 0"]
    for k in range(MOVES + 1):
        if k:
            lines.append(f"displace_atoms all move {MOVE} 0.05 0")
        lines += ["run 0", f"write_dump all custom ${{out}}.{k} id x fx fy tqz "
                  "modify sort id format float %.17g"]
    return "\n".join(lines) + "\n"


def dense_deck(data):
    return head(data) + f"""\
fix nve all nve/sphere disc
fix 2d all enforce2d
run {RUN_STEPS}
write_dump all custom ${{out}}.end id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
"""


def test_history_follows_contact_across_ranks(tmp_path):
    # disk 1 right of x = 6, disk 2 up-left of it across the boundary: the moves carry
    # disk 2, then both, into the right-hand subdomain
    data = write_data(tmp_path / "pair.data", pair_disks(x0=6.2, y0=5.0, box=12.0,
                                                         phi=PHI_FLIP))
    tags = run_grid(tmp_path, "pair", pair_deck(data))
    mag = KT * DRIVE_STEPS * DRIVE_U * DT
    expected = mag * np.array([-np.sin(PHI_FLIP), np.cos(PHI_FLIP)])
    e = np.array([np.cos(PHI_FLIP), np.sin(PHI_FLIP)])
    crossed = set()
    for key, tag in tags.items():
        for k in range(MOVES + 1):
            d = np.loadtxt(f"{tag}.{k}", skiprows=9)
            crossed.add((d[0, 1] < 6.0, d[1, 1] < 6.0))
            ft1 = d[0, 2:4] - np.dot(d[0, 2:4], e) * e
            ft2 = d[1, 2:4] - np.dot(d[1, 2:4], e) * e
            assert np.abs(ft1 - expected).max() <= REL_ROUNDOFF * mag, (key, k, d)
            assert np.abs(ft2 + expected).max() <= REL_ROUNDOFF * mag, (key, k, d)
    # the pair was split by the subdomain boundary x = 6, then both on one side
    assert {(False, True), (False, False)} <= crossed, crossed


def test_dense_frictional_run_identical_across_ranks_and_newton(tmp_path):
    disks = dense_lattice(np.random.default_rng(2027), 24, 20, v_scale=2.0, w_scale=4.0)
    disks.v[:, 0] += DRIFT_SPEED
    data = write_data(tmp_path / "dense.data", disks)
    tags = run_grid(tmp_path, "dense", dense_deck(data))
    base = np.loadtxt(f"{tags[(1, 'on')]}.end", skiprows=9)
    half = 0.5 * (disks.box[0, 0] + disks.box[0, 1])
    x0 = disks.x[:, 0]
    assert np.sum((x0 < half) != (base[:, 1] < half)) >= 3
    scale = np.abs(base[:, 1:]).max(axis=0) + 1.0
    for key, tag in tags.items():
        d = np.loadtxt(f"{tag}.end", skiprows=9)
        assert np.all(np.abs(d[:, 1:] - base[:, 1:]) <= REL_AFTER_RUN * scale), key


#: steps before and after the restart file of the restart test
HALF_STEPS = 150
#: a restart without the springs (the same state from a data file, which holds no contact
#: history) must differ from the uninterrupted run by far more than REL_AFTER_RUN: the lost
#: springs are O(k_t xi) ~ O(1) forces; measured 0.2 relative after HALF_STEPS steps (the restarts: 3e-12)
REL_WITHOUT_SPRINGS = 1.0e-6

RESTART_READ = """\
units lj
dimension 2
processors * 1 1
read_restart ${{restart}}
comm_modify vel yes
neighbor 0.3 bin
neigh_modify every 1 delay 0 check yes
timestep {dt}
fix nve all nve/sphere disc
fix 2d all enforce2d
run {steps}
write_dump all custom ${{out}}.end id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
"""

def data_read_deck(steps: int) -> str:
    """The restart test's control: the same state from the data file ${restart} (no springs)."""
    return head("${restart}") + f"""\
fix nve all nve/sphere disc
fix 2d all enforce2d
run {steps}
write_dump all custom ${{out}}.end id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
"""


def test_restart_carries_history_across_rank_counts(tmp_path):
    """A dense frictional packing drifting across ranks: run HALF_STEPS on 2 ranks, write_restart,
    run on. The restart read on 1 and on 2 ranks and run for HALF_STEPS equals the uninterrupted
    run (1e-9, as across ranks), with newton on and off; the same state read from a data file
    (no springs) does not (control)."""
    from support.mpi_decks import read_dump, run_deck

    disks = dense_lattice(np.random.default_rng(2029), 24, 20, v_scale=2.0, w_scale=4.0)
    disks.v[:, 0] += DRIFT_SPEED
    data = write_data(tmp_path / "dense.data", disks)
    write = tmp_path / "in.write"
    write.write_text(head(data) + f"""\
fix nve all nve/sphere disc
fix 2d all enforce2d
run {HALF_STEPS}
write_restart ${{out}}.restart
write_data ${{out}}.data nocoeff
run {HALF_STEPS}
write_dump all custom ${{out}}.end id x y vx vy omegaz fx fy tqz modify sort id format float %.17g
""")
    read = tmp_path / "in.read"
    read.write_text(RESTART_READ.format(dt=DT, steps=HALF_STEPS))
    from_data = tmp_path / "in.data"
    from_data.write_text(data_read_deck(HALF_STEPS))
    ref_tag = tmp_path / "w_np1_on"
    run_deck(write, ref_tag, 1, {"newton": "on"})
    base = read_dump(f"{ref_tag}.end")
    scale = np.abs(base[:, 1:]).max(axis=0) + 1.0
    half = 0.5 * (disks.box[0, 0] + disks.box[0, 1])
    assert np.sum((disks.x[:, 0] < half) != (base[:, 1] < half)) >= 3   # disks migrated between ranks

    def deviation(path):
        return np.max(np.abs(read_dump(path)[:, 1:] - base[:, 1:]) / scale)

    for newton in ("on", "off"):
        w = tmp_path / f"w_np2_{newton}"
        run_deck(write, w, 2, {"newton": newton})
        assert deviation(f"{w}.end") <= REL_AFTER_RUN, ("uninterrupted", newton)
        for nproc in (1, 2):
            r = tmp_path / f"r_{newton}_np{nproc}"
            run_deck(read, r, nproc, {"restart": f"{w}.restart"})
            assert deviation(f"{r}.end") <= REL_AFTER_RUN, ("restart", newton, nproc)
    c = tmp_path / "from_data"
    run_deck(from_data, c, 2, {"newton": "on", "restart": f"{tmp_path / 'w_np2_on'}.data"})
    assert deviation(f"{c}.end") >= REL_WITHOUT_SPRINGS
