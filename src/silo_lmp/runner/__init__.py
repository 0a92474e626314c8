"""Run scenes in-process (lammps module) or as lmp / mpirun subprocesses."""

from .errors import RunError
from .run import parse_log, prepare, run_scene

__all__ = ["RunError", "parse_log", "prepare", "run_scene"]
