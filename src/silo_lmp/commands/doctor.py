"""``silo-lmp doctor``: report LAMMPS, MPI and plugin status, with a clear verdict."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from .._plugin import mpich_libdir, plugin_dir
from ..lmp import new_lammps

#: styles the plugin must register, as (category, name); silo/wall/rough is the newest (a plugin built
#: before it runs every deck but the rough-wall ones)
REQUIRED_STYLES = [("pair", "gran/wca"), ("fix", "silo/wall/rough")]


def diagnose() -> tuple[list[str], list[str]]:
    """Return (report lines, problems); problems is empty when everything works."""
    lines: list[str] = []
    problems: list[str] = []
    lines.append(f"python:        {sys.executable}")
    libdir = mpich_libdir()
    lines.append(f"mpich wheel:   {libdir or 'NOT FOUND'}")
    if libdir is None:
        problems.append("the mpich wheel is missing: pip install 'lammps[mpi]'")
    bindir = str(Path(sys.executable).parent)
    for tool in ("lmp", "mpirun"):
        found = shutil.which(tool) or shutil.which(tool, path=bindir)
        lines.append(f"{tool + ':':<15}{found or 'NOT FOUND'}")
        if not found:
            problems.append(f"'{tool}' is not installed next to {sys.executable}")
    try:
        pdir = plugin_dir()
        lines.append(f"plugin folder: {pdir}")
    except FileNotFoundError as exc:
        problems.append(str(exc))
        pdir = None
    try:
        lmp = new_lammps()
    except Exception as exc:  # report every failure mode of loading LAMMPS
        problems.append(f"cannot start LAMMPS in Python: {exc}")
        return lines, problems
    try:
        lines.append(f"LAMMPS:        {lmp.version()} ({'MPI' if lmp.has_mpi_support else 'serial'})")
        for cat, name in REQUIRED_STYLES:
            ok = lmp.has_style(cat, name)
            lines.append(f"{cat + ' ' + name + ':':<21}{'registered' if ok else 'MISSING'}")
            if not ok:
                problems.append(
                    f"{cat} style {name} is not registered (plugin folder {pdir}; "
                    "LAMMPS_PLUGIN_PATH must include it)"
                )
    finally:
        lmp.close()
    return lines, problems


def _run(args) -> int:
    lines, problems = diagnose()
    print("\n".join(lines))
    if problems:
        print("\nPROBLEMS:")
        for p in problems:
            print(f"  - {p}")
        return 1
    print("\nall good: silo-lmp styles load in LAMMPS")
    return 0


def register(sub) -> None:
    p = sub.add_parser("doctor", help="check LAMMPS, MPI and the silo-lmp plugin")
    p.set_defaults(func=_run)
