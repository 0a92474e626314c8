"""Forces of the grains on the container disks (``walls.lammpstrj``, scene ``outputs.wall_forces``).

The run folder's ``walls.lammpstrj`` (docs/CONTRACTS.md) holds, at the grain
dump's steps, every container disk (side walls, base, plug) with the force the
grains exert on it (``fx fy``; the wall disks are never integrated, so nothing
else contributes). It feeds the side-wall pressure of ``PressureProfile``
(Sec. IV C, Figs. 10-11) and the force balance of the pile at rest here:

    weight carried by the base (+ plug) = -sum fy over disks at the base line,
    weight carried by the side walls    = -sum fy over the side-wall disks,

whose sum equals the weight N m g of a pile at rest. With the paper's
velocity-dependent transverse force (Eqs. 5-6) there is no static friction, so
at rest the side walls carry only a small share, of either sign (no Janssen
saturation).

With ``stress`` in the grain dump the file also holds the container disks' per-atom
stress*volume: LAMMPS books half of every pair's virial on each atom of the pair, so these are
the wall halves of the grain-wall (and grain-base, grain-plug) contacts, which the grain dump
lacks. ``PressureProfile`` adds them (``results.wall_virial_included``). Units: those of the dump (reduced LJ: force epsilon/sigma).
"""

from __future__ import annotations

import numpy as np

from .trajectory import GrainTrajectory

#: a container disk belongs to a side wall if within this many grain diameters of x_lo or x_hi
WALL_TOLERANCE_DIAMETERS = 0.75
#: the base row sits exactly at base_y; a side-wall disk is above base_y + this many grain diameters
#: (>> the 1e-6 error of float32 positions, < the smallest side spacing of a scene: the first side
#: disk is one side spacing above the base)
BASE_ROW_TOLERANCE_DIAMETERS = 0.1


def open_wall_forces(path, geometry) -> GrainTrajectory:
    """Open a container-force dump (columns id type x y z vx vy vz fx fy, + c_sa[1] c_sa[2] c_sa[4] when
    the run dumped stress: the container disks' half of the grain-wall pair virials) carrying the run's
    geometry (its dt and mass); every wall disk is one "grain". Wall disks never move, so the kinetic
    term of their stress is zero either way ("included" only avoids the detection's warning)."""
    traj = GrainTrajectory(path, grouping="atom", geometry=geometry, stress_kinetic="included")
    traj.require(["fx", "fy"], "the forces on the walls (dump the wall atoms with fx fy)")
    return traj


def side_wall_masks(atoms: dict, geometry, types=None) -> tuple[np.ndarray, np.ndarray]:
    """(left, right) masks of the side-wall atoms among ``atoms`` (per-atom arrays x, y, type).

    Side-wall atoms lie above the base row (base_y + BASE_ROW_TOLERANCE_DIAMETERS d) and within WALL_TOLERANCE_DIAMETERS d of
    x_lo or x_hi; ``types`` (dump atom types) restricts them further (None: any type).
    """
    g = geometry
    wall = atoms["y"] > g.base_y + BASE_ROW_TOLERANCE_DIAMETERS * g.grain_diameter
    if types is not None:
        wall &= np.isin(atoms["type"].astype(str), [str(t) for t in types])
    tol = WALL_TOLERANCE_DIAMETERS * g.grain_diameter
    return wall & (np.abs(atoms["x"] - g.x_lo) < tol), wall & (np.abs(atoms["x"] - g.x_hi) < tol)


def wall_force_balance(wall_atoms: dict, geometry, n_grain_atoms: int) -> dict:
    """Where the weight goes: totals of the forces on the container disks of one frame.

    wall_atoms: per-atom arrays (x, y, type, fx, fy) of the container disks;
    n_grain_atoms: number of grain disks (their weight is n m g).
    Returns (forces in the dump's unit; "load" = -fy, i.e. weight carried):
    weight, load_base (base + plug), load_side_walls, load_total, load_total / weight,
    side_fraction (share of the load on the side walls), push_left / push_right
    (horizontal force on each side wall, outward positive).
    """
    g = geometry
    if g.gravity is None:
        raise ValueError("wall_force_balance: the geometry needs gravity")
    left, right = side_wall_masks(wall_atoms, g)
    side = left | right
    fy = np.asarray(wall_atoms["fy"], float)
    fx = np.asarray(wall_atoms["fx"], float)
    weight = n_grain_atoms * g.mass * g.gravity
    load_side = float(-fy[side].sum())
    load_base = float(-fy[~side].sum())
    total = load_side + load_base
    return {"weight": weight, "load_base": load_base, "load_side_walls": load_side, "load_total": total,
            "load_over_weight": total / weight, "side_fraction": load_side / total if total else float("nan"),
            "push_left": float(-fx[left].sum()), "push_right": float(fx[right].sum())}
