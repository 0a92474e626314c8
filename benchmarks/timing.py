"""Timed LAMMPS runs of one pair style from the saved silo state.

Each call uses a fresh LAMMPS instance (one MPI rank) that loads the saved
data file, so every style starts from the same positions, velocities and
spins, with the same atom count, neighbour settings and integrators.
Time unit tau, steps of spec.dt.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

from silo_lmp.run_folder.lammps_log import RunTiming, all_runs
from silo_state import SiloSpec, motion_commands, neighbor_commands, pair_wca_commands
from stiffness import ContactMatch


def read_state_commands(data_file: str) -> list[str]:
    """Commands that load the saved silo state (box, atoms, velocities, spins)."""
    return [
        "dimension 2",
        "units lj",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f p p",
        f"read_data {data_file}",
    ]


def contact_distances(spec: SiloSpec, data_file: str) -> list[float]:
    """Sorted centre distances (sigma) of all pairs in contact (r < r_c) in the saved state."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_VECTOR
    from silo_lmp.lmp import new_lammps

    lmp = new_lammps()
    try:
        lmp.commands_list(read_state_commands(data_file) + pair_wca_commands(spec) + neighbor_commands(spec))
        lmp.commands_list(["compute pl all pair/local dist", "run 0 post no"])
        dist = lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_VECTOR)
        r_c = spec.diameter
        return sorted(float(r) for r in dist if r < r_c)
    finally:
        lmp.close()


def _count_contacts(lmp, compute_id: str, r_c: float) -> int:
    """Pairs closer than r_c (sigma) listed by a ``compute pair/local dist``."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_VECTOR

    dist = lmp.numpy.extract_compute(compute_id, LMP_STYLE_LOCAL, LMP_TYPE_VECTOR)
    return int((dist < r_c).sum()) if dist is not None else 0


@dataclass(frozen=True)
class StyleRun:
    """One timed repeat of one pair style.

    kernel: the frozen-state run (no integrator: same pairs for every style, forces only);
    flow: the timed run of the flowing silo (after the warm-up);
    ke_grain: mean grain kinetic energy at the end (epsilon);
    below: grains below the base at the end (in free fall under the hole: a proxy
    of the outflow rate); contacts: pairs with r < r_c at the end (the pairs for
    which a style evaluates its full contact force; the force law changes how
    compressed the pile is, hence this count); load_before/load_after: 1-minute
    load average.
    """

    style: str
    kernel: RunTiming | None
    flow: RunTiming
    ke_grain: float
    below: int
    contacts: int
    load_before: float
    load_after: float


def time_style(variant, spec: SiloSpec, match: ContactMatch, data_file: str, kernel_steps: int,
               warmup: int, steps: int, log_file: str) -> StyleRun:
    """Kernel run (if kernel_steps > 0), warm-up, then ``steps`` timed steps of the flowing silo."""
    from silo_lmp.lmp import new_lammps

    load_before = os.getloadavg()[0]
    lmp = new_lammps(["-log", log_file, "-screen", "none"])
    try:
        lmp.commands_list(read_state_commands(data_file))
        lmp.commands_list(variant.commands(spec, match))
        lmp.commands_list(neighbor_commands(spec))
        lmp.commands_list(
            [
                "compute ke grains ke",
                "variable ke_grain equal c_ke/count(grains)",
                "region below_base block INF INF INF 0 INF INF",
                "variable below equal count(grains,below_base)",
                # evaluated only when extracted at the end (not referenced while timing)
                "compute pairs all pair/local dist",
                "thermo_style custom step atoms v_ke_grain v_below",
                f"thermo {max(steps, kernel_steps, 1)}",
            ]
        )
        natoms_start = lmp.get_natoms()
        if kernel_steps > 0:
            # nothing moves: forces on the saved configuration, same neighbour pairs for all
            lmp.command(f"run {kernel_steps}")
        lmp.commands_list(motion_commands(spec))
        if warmup > 0:
            lmp.command(f"run {warmup}")
        lmp.command(f"run {steps}")
        natoms_end = lmp.get_natoms()
        ke_grain = lmp.extract_variable("ke_grain")
        below = int(lmp.extract_variable("below"))
        contacts = _count_contacts(lmp, "pairs", spec.diameter)
    finally:
        lmp.close()
    if natoms_end != natoms_start:
        raise RuntimeError(f"{variant.name}: atom count changed {natoms_start} -> {natoms_end}")
    runs = all_runs(Path(log_file).read_text())
    return StyleRun(
        style=variant.name,
        kernel=runs[0] if kernel_steps > 0 else None,
        flow=runs[-1],
        ke_grain=ke_grain,
        below=below,
        contacts=contacts,
        load_before=load_before,
        load_after=os.getloadavg()[0],
    )
