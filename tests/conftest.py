"""Shared fixtures for the silo-lmp tests.

LAMMPS set-up helpers for ``pair_style gran/wca`` tests (reduced LJ units:
epsilon = sigma = m = 1).  Disks are written to a LAMMPS data file
(``atom_style sphere``) so the same configuration can be read in-process and by
``mpirun ... lmp`` decks.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field

import numpy as np
import pytest

from silo_lmp.lmp import new_lammps

#: r_c / sigma = 2^(1/6)
WCA_CUT = 2.0 ** (1.0 / 6.0)
#: neighbour skin used by the helper decks (sigma)
SKIN = 0.3


@dataclass
class Disks:
    """A configuration of disks/spheres (unit mass, diameter r_c).

    x, v, omega: (N, 3) positions (sigma), velocities (sigma/time), spins (1/time).
    types: (N,) atom types starting at 1.  box: (3, 2) lo/hi per axis.
    ids are 1..N in array order.
    """

    x: np.ndarray
    v: np.ndarray
    omega: np.ndarray
    box: np.ndarray
    types: np.ndarray = field(default=None)
    ntypes: int = 1

    def __post_init__(self):
        if self.types is None:
            self.types = np.ones(len(self.x), dtype=int)


def write_data(path, disks: Disks) -> str:
    """Write ``disks`` as an atom_style sphere data file; positions are wrapped into the box."""
    lo, hi = disks.box[:, 0], disks.box[:, 1]
    x = lo + np.mod(disks.x - lo, hi - lo)
    lines = ["silo-lmp test configuration", "", f"{len(x)} atoms", f"{disks.ntypes} atom types", ""]
    for k, ax in enumerate("xyz"):
        lines.append(f"{lo[k]:.17g} {hi[k]:.17g} {ax}lo {ax}hi")
    lines += ["", "Atoms # sphere", ""]
    for i in range(len(x)):
        lines.append(f"{i + 1} {disks.types[i]} {WCA_CUT:.17g} 1.0 "
                     f"{x[i, 0]:.17g} {x[i, 1]:.17g} {x[i, 2]:.17g}")
    lines += ["", "Velocities", ""]
    for i in range(len(x)):
        v, w = disks.v[i], disks.omega[i]
        lines.append(f"{i + 1} " + " ".join(f"{c:.17g}" for c in (*v, *w)))
    with open(path, "w") as fh:
        fh.write("\n".join(lines) + "\n")
    return str(path)


def setup_commands(data_file, pair_coeffs, *, dim=2, newton="on", boundary="p p p",
                   comm_vel=True, atom_style="sphere", pair_style="gran/wca"):
    """LAMMPS commands that read ``data_file`` and define the pair style (no run)."""
    cmds = [
        "units lj",
        f"dimension {dim}",
        f"atom_style {atom_style}",
        "atom_modify map array",
        f"boundary {boundary}",
        f"newton {newton}",
    ]
    if comm_vel:
        cmds.append("comm_modify vel yes")
    cmds += [
        f"read_data {data_file}",
        "set group all mass 1.0",
        f"pair_style {pair_style}",
        *[f"pair_coeff {c}" for c in pair_coeffs],
        f"neighbor {SKIN} bin",
    ]
    return cmds


def per_atom(lmp, name):
    """Per-atom array ``name`` of an in-process (1-rank) LAMMPS, rows ordered by atom id."""
    ids = np.asarray(lmp.numpy.extract_atom("id"))
    nlocal = lmp.extract_global("nlocal")
    arr = np.array(lmp.numpy.extract_atom(name))[:nlocal]
    return arr[np.argsort(ids[:nlocal])]


def per_atom_compute(lmp, cid, ncols):
    """Per-atom compute ``cid`` (array with ncols columns, or vector if ncols == 0), by id."""
    from lammps import LMP_STYLE_ATOM, LMP_TYPE_ARRAY, LMP_TYPE_VECTOR

    ids = np.asarray(lmp.numpy.extract_atom("id"))
    nlocal = lmp.extract_global("nlocal")
    kind = LMP_TYPE_VECTOR if ncols == 0 else LMP_TYPE_ARRAY
    arr = np.array(lmp.numpy.extract_compute(cid, LMP_STYLE_ATOM, kind))[:nlocal]
    return arr[np.argsort(ids[:nlocal])]


def isolated_pairs(rng, n_pairs, *, dim=2, r_range=(0.8, 1.3), cell=4.0, straddle=True):
    """``n_pairs`` two-disk configurations, each alone in its own cell of a periodic grid.

    Cells are ``cell`` sigma wide (> r_max + r_c + skin, so pairs never see each
    other); with ``straddle`` the grid is offset by half a cell so the pairs of the
    first row/column straddle the periodic boundary (exercising ghost atoms).
    Atom 2k+1 and 2k+2 form pair k.  Velocities and spins have random directions
    and log-uniform magnitudes (speeds 0.01..10 sigma/time, spins 0.01..20 /time)
    so both branches of Eq. (5)'s min(...) and approaching/separating pairs occur.
    Returns (Disks, pair distances r (n_pairs,)).
    """
    n_side = int(np.ceil(n_pairs ** (1.0 / dim)))
    grid = np.stack(np.meshgrid(*[np.arange(n_side)] * dim, indexing="ij"), -1).reshape(-1, dim)
    grid = grid[:n_pairs].astype(float)
    centres = np.zeros((n_pairs, 3))
    centres[:, :dim] = (grid + (0.0 if straddle else 0.5)) * cell
    r = rng.uniform(*r_range, n_pairs)
    u = rng.normal(size=(n_pairs, 3))
    if dim == 2:
        u[:, 2] = 0.0
    u /= np.linalg.norm(u, axis=1)[:, None]
    x = np.empty((2 * n_pairs, 3))
    x[0::2] = centres + 0.5 * r[:, None] * u
    x[1::2] = centres - 0.5 * r[:, None] * u

    def random_vectors(lo, hi, planar):
        d = rng.normal(size=(2 * n_pairs, 3))
        if planar:
            d[:, 2] = 0.0
        d /= np.linalg.norm(d, axis=1)[:, None]
        return d * np.exp(rng.uniform(np.log(lo), np.log(hi), 2 * n_pairs))[:, None]

    v = random_vectors(0.01, 10.0, planar=(dim == 2))
    if dim == 2:
        omega = np.zeros((2 * n_pairs, 3))
        omega[:, 2] = rng.choice([-1.0, 1.0], 2 * n_pairs) * np.exp(
            rng.uniform(np.log(0.01), np.log(20.0), 2 * n_pairs))
    else:
        omega = random_vectors(0.01, 20.0, planar=False)
    box = np.zeros((3, 2))
    box[:dim, 1] = n_side * cell
    if dim == 2:
        box[2] = (-0.5, 0.5)
    return Disks(x, v, omega, box), r


def dense_lattice(rng, nx, ny, *, spacing=1.0, jitter=0.08, margin=None, v_scale=1.0,
                  w_scale=2.0):
    """A dense 2D packing: triangular lattice (``spacing`` < r_c, so every neighbour
    overlaps) with uniform jitter of +-``jitter`` on each coordinate.

    ``ny`` must be even (periodic-compatible).  With ``margin`` = None the box is
    the periodic cell; otherwise the box extends ``margin`` sigma beyond the disks
    (for non-periodic boundaries).  Gaussian velocities (std v_scale) and spins
    (std w_scale).
    """
    if ny % 2:
        raise ValueError(f"ny must be even for a periodic triangular lattice, got {ny}")
    dy = spacing * np.sqrt(3.0) / 2.0
    ii, jj = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    x = np.zeros((nx * ny, 3))
    x[:, 0] = (ii + 0.5 * (jj % 2) + 0.25).ravel() * spacing
    x[:, 1] = (jj + 0.5).ravel() * dy
    x[:, :2] += rng.uniform(-jitter, jitter, size=(nx * ny, 2))
    v = np.zeros_like(x)
    v[:, :2] = rng.normal(scale=v_scale, size=(nx * ny, 2))
    omega = np.zeros_like(x)
    omega[:, 2] = rng.normal(scale=w_scale, size=nx * ny)
    box = np.array([[0.0, nx * spacing], [0.0, ny * dy], [-0.5, 0.5]])
    if margin is not None:
        box[:2, 0] = x[:, :2].min(axis=0) - margin
        box[:2, 1] = x[:, :2].max(axis=0) + margin
    return Disks(x, v, omega, box)


@pytest.fixture
def make_lammps():
    """Factory for in-process LAMMPS instances (closed at teardown)."""
    made = []

    def factory():
        lmp = new_lammps()
        made.append(lmp)
        return lmp

    yield factory
    for lmp in made:
        lmp.close()


@pytest.fixture
def lmp_bin():
    """Paths of the venv's ``mpirun`` and ``lmp`` (skip if missing)."""
    import shutil
    import sys

    bindir = os.path.dirname(sys.executable)
    mpirun = os.path.join(bindir, "mpirun")
    lmp = os.path.join(bindir, "lmp")
    if not (os.path.exists(mpirun) and os.path.exists(lmp)):
        mpirun, lmp = shutil.which("mpirun"), shutil.which("lmp")
    if not (mpirun and lmp):
        pytest.skip("mpirun or lmp not found next to the Python interpreter")
    return mpirun, lmp
