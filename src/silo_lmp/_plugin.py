"""Where the compiled silo-lmp LAMMPS plugin lives, and making LAMMPS loadable.

This module is imported by the ``lammps`` wheel itself (through the
``lammps.plugins`` entry point) every time its ``lmp`` command starts or
``import lammps`` runs, so it must stay light: standard library only.
"""

from __future__ import annotations

import ctypes
import importlib.metadata as _md
import os
from pathlib import Path

#: file name of the plugin; LAMMPS auto-loads ``*plugin.so`` from LAMMPS_PLUGIN_PATH
PLUGIN_FILE = "silolmpplugin.so"

_mpi_loaded: str | None = None


def plugin_dir() -> str:
    """Return the folder that holds ``silolmpplugin.so`` (as a string).

    Raises FileNotFoundError, naming the folder searched, if the plugin was not built.
    """
    here = Path(__file__).resolve().parent / "plugins"
    if (here / PLUGIN_FILE).is_file():
        return str(here)
    # editable installs keep CMake's output in site-packages, listed in RECORD
    try:
        for f in _md.files("silo-lmp") or []:
            if Path(str(f)).name == PLUGIN_FILE:
                located = Path(f.locate()).resolve()
                if located.is_file():
                    return str(located.parent)
    except _md.PackageNotFoundError:
        pass
    raise FileNotFoundError(
        f"silo-lmp plugin {PLUGIN_FILE} not found in {here}; reinstall with 'pip install .' "
        "(the install compiles custom_styles/)"
    )


def plugin_path() -> Path:
    """Full path of the built plugin shared object."""
    return Path(plugin_dir()) / PLUGIN_FILE


def mpich_libdir() -> Path | None:
    """Folder of the mpich wheel's ``libmpi.so.12``, or None if mpich is not installed."""
    try:
        files = _md.files("mpich") or []
    except _md.PackageNotFoundError:
        return None
    for f in files:
        if Path(str(f)).name == "libmpi.so.12":
            return Path(f.locate()).resolve().parent
    return None


def preload_mpi() -> str | None:
    """Load the mpich wheel's libmpi.so.12 into this process with RTLD_GLOBAL.

    The wheel's liblammps.so needs libmpi.so.12 but carries no search path for
    it; once the library is loaded here the dynamic loader reuses it, so
    ``lammps.lammps()`` works without LD_LIBRARY_PATH. Returns the loaded path.
    """
    global _mpi_loaded
    if _mpi_loaded is not None:
        return _mpi_loaded
    libdir = mpich_libdir()
    if libdir is None:
        return None
    path = libdir / "libmpi.so.12"
    ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    _mpi_loaded = str(path)
    # also help child processes (lmp, mpirun) that we start ourselves
    old = os.environ.get("LD_LIBRARY_PATH", "")
    if str(libdir) not in old.split(":"):
        os.environ["LD_LIBRARY_PATH"] = f"{old}:{libdir}" if old else str(libdir)
    return _mpi_loaded


def ensure_plugin_path() -> None:
    """Put our plugin folder on LAMMPS_PLUGIN_PATH for this process and its children."""
    try:
        d = plugin_dir()
    except FileNotFoundError:
        return
    old = os.environ.get("LAMMPS_PLUGIN_PATH", "")
    if d not in old.split(":"):
        os.environ["LAMMPS_PLUGIN_PATH"] = f"{d}:{old}" if old else d
