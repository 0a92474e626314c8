"""The benchmark's flowing silo: build it once with gran/wca and save it as a data file.

Reduced LJ units throughout (epsilon = sigma = disk mass = 1; time in
sigma*sqrt(m/epsilon); g in sigma/time^2). The scene follows the paper
(Hirshfeld, Radzyner & Rapaport 1997, Sec. III B): a 2D box of disks of
diameter r_c = 2^(1/6) sigma between granular walls of fixed disks identical
to the bulk (base spacing 0.5 sigma, side walls spacing sigma). The hole of
width D in the base is plugged by wall disks while the grains settle; the
plug is then deleted and the grains flow for a while before the state is
written.

So that every pair style sees the same atom count for the whole timed run,
the box is periodic in y: a grain that falls out through the hole re-enters
at the top and falls back onto the pile (the paper's "no repositioning,
periodic vertical coordinate" variant, Sec. III C). The side walls run over
the whole periodic height, so the columns stay closed across the seam.
Nothing is created or deleted while timing.

Atom types: 1 = grain (integrated), 2 = wall disk (never integrated; its
velocity stays zero). Wall-wall pairs are excluded from the neighbour list.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

#: r_c / sigma = 2^(1/6): WCA cutoff and disk diameter (paper Eq. 3)
WCA_CUT = 2.0 ** (1.0 / 6.0)
#: atom types
GRAIN_TYPE = 1
WALL_TYPE = 2
#: base-wall and side-wall disk spacings (sigma), paper Sec. III B (circular grains)
BASE_SPACING = 0.5
SIDE_SPACING = 1.0
#: initial lattice spacing of the grains (sigma): > r_c, so no initial overlaps
LATTICE_SPACING = 1.2
#: largest initial speed component of a grain (sigma/time), uniform in [-v, v]
INITIAL_SPEED = 0.5
#: room between the highest initial grain and the top of the box while settling (sigma)
HEADROOM = 2.0
#: room between the settled free surface and the top of the (periodic) box once the
#: hole is open, as a fraction of the surface height: re-entering grains fall about this far.
#: Generous because a linear-contact pile, less compressed than the WCA one, stands about
#: a quarter taller: it must not reach the periodic seam.
FLOW_HEADROOM_FRACTION = 0.5
#: depth of open space below the base before the periodic wrap, in side-wall spacings;
#: grains that fall through the hole cross it, re-enter at the top and fall onto the pile
FALL_ROWS = 5
FALL_DEPTH = FALL_ROWS * SIDE_SPACING
#: slack when rounding positions onto the side-wall grid (sigma / SIDE_SPACING)
ROUND_TOL = 1.0e-9
#: margin between the side walls and the non-periodic x faces of the box (sigma)
X_MARGIN = 2.0


@dataclass(frozen=True)
class SiloSpec:
    """Geometry, physics and protocol of the benchmark silo (lengths sigma, times tau).

    width: distance between the centres of the two side-wall columns.
    hole: width D of the opening, centred in the base: the centre-to-centre distance of
        the two base disks that flank it once the plug is removed.
    n_grains: number of mobile disks.
    gravity: g (sigma/tau^2); dt: time step (tau).
    eps, sigma, gamma_n, gamma_s, mu: paper parameters of pair gran/wca.
    settle_steps: steps with the hole plugged; flow_steps: steps after opening,
    before the state is written. After settling the box top is lowered to
    FLOW_HEADROOM_FRACTION x (surface height) above the highest grain (side-wall
    disks above it deleted).
    skin: neighbour skin (sigma), identical for every pair style.
    seed: seed of the initial velocities.
    """

    width: float = 50.0
    hole: float = 10.0
    n_grains: int = 3000
    gravity: float = 10.0
    dt: float = 1.0e-3
    eps: float = 1.0
    sigma: float = 1.0
    gamma_n: float = 100.0
    gamma_s: float = 100.0
    mu: float = 0.5
    settle_steps: int = 12000
    flow_steps: int = 3000
    skin: float = 0.3
    seed: int = 20261213

    def __post_init__(self):
        if self.hole >= self.width - 2 * WCA_CUT:
            raise ValueError(f"hole D = {self.hole} must be narrower than width - 2 r_c")
        if self.n_grains < 1:
            raise ValueError(f"n_grains must be >= 1, got {self.n_grains}")

    @property
    def diameter(self) -> float:
        """Disk diameter r_c = 2^(1/6) sigma (sigma)."""
        return WCA_CUT * self.sigma


def _grain_sites(spec: SiloSpec) -> list[tuple[float, float]]:
    """Square-lattice sites for the grains inside the walls, filled row by row from the base."""
    d = spec.diameter
    x_lo, x_hi = d, spec.width - d
    per_row = int((x_hi - x_lo) / LATTICE_SPACING) + 1
    sites = []
    row = 0
    while len(sites) < spec.n_grains:
        y = d + row * LATTICE_SPACING
        for k in range(per_row):
            if len(sites) == spec.n_grains:
                break
            sites.append((x_lo + k * LATTICE_SPACING, y))
        row += 1
    return sites


def _side_rows(y_top: float) -> range:
    """Row indices k of the side-wall disks at y = k * SIDE_SPACING below a box top y_top.

    The columns run over the whole periodic height, from the bottom of the box
    (-FALL_ROWS) up to the last row below y_top, so they stay closed across the
    periodic seam; row 0 is left out (the base's corner disks sit there).
    """
    return range(-FALL_ROWS, int(math.floor(y_top / SIDE_SPACING + ROUND_TOL)))


def _wall_sites(spec: SiloSpec, y_top: float) -> tuple[list, list]:
    """(base-and-side wall sites, plug sites): fixed disk centres (sigma)."""
    walls, plug = [], []
    n_base = int(round(spec.width / BASE_SPACING))
    half_hole = 0.5 * spec.hole
    centre = 0.5 * spec.width
    for k in range(n_base + 1):
        x = k * spec.width / n_base
        (plug if abs(x - centre) < half_hole else walls).append((x, 0.0))
    for k in _side_rows(y_top):
        if k == 0:
            continue
        walls.append((0.0, k * SIDE_SPACING))
        walls.append((spec.width, k * SIDE_SPACING))
    return walls, plug


def _box_top(y_highest: float, room: float) -> float:
    """Box top (sigma) at least ``room`` above y_highest, on the side-wall row grid, so the
    periodic height is a whole number of side-wall spacings."""
    return math.ceil((y_highest + room) / SIDE_SPACING) * SIDE_SPACING


def pair_wca_commands(spec: SiloSpec) -> list[str]:
    """pair gran/wca with the paper's parameters for every type pair."""
    return [
        "pair_style gran/wca",
        f"pair_coeff * * {spec.eps} {spec.sigma} {spec.gamma_n} {spec.gamma_s} {spec.mu}",
    ]


def neighbor_commands(spec: SiloSpec) -> list[str]:
    """Groups, ghost velocities and neighbour settings: identical for every pair style."""
    return [
        f"group grains type {GRAIN_TYPE}",
        f"group walls type {WALL_TYPE}",
        f"neighbor {spec.skin} bin",
        "neigh_modify delay 0 every 1 check yes",
        f"neigh_modify exclude type {WALL_TYPE} {WALL_TYPE}",
        "comm_modify vel yes",
    ]


def motion_commands(spec: SiloSpec) -> list[str]:
    """Time step, integrator (grains only: walls stay fixed), gravity and the 2D constraint."""
    return [
        f"timestep {spec.dt}",
        "fix integrate grains nve/sphere disc",
        f"fix gravity grains gravity {spec.gravity} vector 0 -1 0",
        "fix flat grains enforce2d",
    ]


def common_commands(spec: SiloSpec) -> list[str]:
    """Everything shared by preparation and every timed run after the pair style."""
    return neighbor_commands(spec) + motion_commands(spec)


def build_commands(spec: SiloSpec) -> list[str]:
    """Commands that create the plugged silo with grains on a lattice (not yet run)."""
    grains = _grain_sites(spec)
    y_highest = max(y for _, y in grains)
    # tall enough that lowering the top after settling (the surface is then below
    # y_highest) never has to raise it past the side walls built here
    y_top = _box_top(y_highest, max(HEADROOM, FLOW_HEADROOM_FRACTION * y_highest))
    walls, plug = _wall_sites(spec, y_top)
    rng = random.Random(spec.seed)
    d = spec.diameter
    cmds = [
        "dimension 2",
        "units lj",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f p p",
        f"region box block {-X_MARGIN} {spec.width + X_MARGIN} {-FALL_DEPTH} {y_top} -0.5 0.5",
        "create_box 2 box",
    ]
    for x, y in walls + plug:
        cmds.append(f"create_atoms {WALL_TYPE} single {x} {y} 0")
    n_walls = len(walls)
    n_plug = len(plug)
    first_plug = n_walls + 1
    cmds.append(f"group plug id {first_plug}:{n_walls + n_plug}")
    for x, y in grains:
        cmds.append(f"create_atoms {GRAIN_TYPE} single {x} {y} 0")
    cmds.append(f"set type * diameter {d}")
    cmds.append("set type * mass 1.0")
    first_grain = n_walls + n_plug + 1
    for k in range(spec.n_grains):
        vx = rng.uniform(-INITIAL_SPEED, INITIAL_SPEED)
        vy = rng.uniform(-INITIAL_SPEED, INITIAL_SPEED)
        cmds.append(f"set atom {first_grain + k} vx {vx:.6f} vy {vy:.6f}")
    return cmds


def prepare(spec: SiloSpec, data_file: str, log_file: str = "none") -> dict:
    """Settle the plugged silo with gran/wca, open the hole, let it flow, write ``data_file``.

    Returns a summary: atom counts, the settled surface height (sigma) and the
    grains' mean kinetic energy at the end of settling and of the flow
    (epsilon per grain).
    """
    from silo_lmp.lmp import new_lammps

    lmp = new_lammps(["-log", log_file, "-screen", "none"])
    try:
        lmp.commands_list(build_commands(spec))
        lmp.commands_list(pair_wca_commands(spec))
        lmp.commands_list(common_commands(spec))
        lmp.commands_list(
            [
                "compute ke grains ke",
                "compute ytop grains reduce max y",
                "variable ke_grain equal c_ke/count(grains)",
                "variable ytop equal c_ytop",
                "thermo_style custom step atoms v_ke_grain c_ytop",
                f"thermo {max(spec.settle_steps // 4, 1)}",
                f"run {spec.settle_steps}",
            ]
        )
        ke_settled = lmp.extract_variable("ke_grain")
        surface = lmp.extract_variable("ytop")
        y_top = _box_top(surface, FLOW_HEADROOM_FRACTION * surface)
        box_hi = lmp.extract_box()[1][1]
        if y_top > box_hi + ROUND_TOL:
            raise RuntimeError(f"settled surface y = {surface:.2f} is too high for the box (top "
                               f"{box_hi:g}): the grains did not settle; raise settle_steps")
        lmp.commands_list(
            [
                # lower the periodic top: delete side-wall disks at or above it, then shrink
                # the box; the remaining rows meet the bottom rows one spacing apart
                f"region above block INF INF {y_top - 0.5 * SIDE_SPACING} INF INF INF",
                "group above_all region above",
                "group above intersect above_all walls",
                "delete_atoms group above compress no",
                f"change_box all y final {-FALL_DEPTH} {y_top} units box",
                "delete_atoms group plug compress no",
                f"run {spec.flow_steps}",
            ]
        )
        ke_flow = lmp.extract_variable("ke_grain")
        natoms = lmp.get_natoms()
        lmp.command(f"write_data {data_file} nocoeff")
    finally:
        lmp.close()
    return {"natoms": natoms, "surface": surface, "ke_settled": ke_settled, "ke_flow": ke_flow}
