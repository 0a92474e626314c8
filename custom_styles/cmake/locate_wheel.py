"""Print, for CMake, where the PyPI ``lammps`` wheel and the ``mpich`` wheel keep
their headers and libraries (the wheel's own CMake package config is broken).

Output: one ``KEY=VALUE`` line each for LAMMPS_INCLUDE, LAMMPS_LIBRARY,
LAMMPS_VERSION (``2025.7.22.4.0`` form), MPI_INCLUDE and MPI_LIBDIR.
The lammps package is located without importing it (importing it runs its
plugin entry points).
"""
import importlib.metadata as md
import importlib.util
import os
import sys


def main() -> int:
    spec = importlib.util.find_spec("lammps")
    if spec is None or not spec.submodule_search_locations:
        print("error: the Python package 'lammps' is not installed", file=sys.stderr)
        return 1
    root = spec.submodule_search_locations[0]
    out = {
        "LAMMPS_INCLUDE": os.path.join(root, "include", "lammps"),
        "LAMMPS_LIBRARY": os.path.join(root, "liblammps.so"),
        "LAMMPS_VERSION": md.version("lammps"),
    }
    try:
        files = md.files("mpich") or []
    except md.PackageNotFoundError:
        files = []
    for f in files:
        name = str(f)
        if name.endswith("include/mpi.h"):
            out["MPI_INCLUDE"] = str(f.locate().parent)
        elif os.path.basename(name) == "libmpi.so.12":
            out["MPI_LIBDIR"] = str(f.locate().parent)
    for key in ("MPI_INCLUDE", "MPI_LIBDIR"):
        if key not in out:
            print(f"error: the 'mpich' wheel does not provide {key}", file=sys.stderr)
            return 1
    for key, value in out.items():
        print(f"{key}={value}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
