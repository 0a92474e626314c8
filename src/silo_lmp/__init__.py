"""silo-lmp: 2D granular silo discharge with LAMMPS.

Reproduces and extends Hirshfeld, Radzyner & Rapaport, Phys. Rev. E 56, 4404
(1997). Importing the package makes the PyPI ``lammps`` wheel usable in this
process (loads the mpich wheel's libmpi, puts our plugin on
LAMMPS_PLUGIN_PATH), so ``lammps.lammps()`` finds ``pair_style gran/wca``.
"""

from __future__ import annotations

from ._plugin import ensure_plugin_path, plugin_dir, plugin_path, preload_mpi

__version__ = "0.1.0"

preload_mpi()
ensure_plugin_path()

__all__ = ["plugin_dir", "plugin_path", "__version__"]
