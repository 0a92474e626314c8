"""Turn LAMMPS failures of a silo deck into clear messages."""

from __future__ import annotations

import re


class RunError(RuntimeError):
    """A run stopped by a guard or a LAMMPS error; no results were written."""


#: fix id of a guard in the deck -> what it means and what to do
GUARDS = {
    "guard_overlap": "excessive overlap: two disks came closer than the guard distance "
                     "(protocol.guards.min_distance); the time step is too large for these forces "
                     "or the damping is unstable",
    "guard_nan": "the kinetic energy became NaN: the integration blew up (lower dt)",
    "guard_energy": "the kinetic energy per grain exceeded 10 m g (box height): the integration is unstable",
    "not_at_rest": "the grains were not at rest after settling (raise protocol.settle.max_chunks or "
                   "rest_ke, or add protocol.settle.damping)",
}


def explain(text: str) -> str:
    """A one-paragraph explanation of the first failure found in LAMMPS output ``text``."""
    m = re.search(r"[Ff]ix[- ]id (\w+)[^\n]*?step (\d+)", text) or re.search(r"fix halt[^\n]*?(\w+)", text)
    if m:
        fid = m.group(1)
        step = m.group(2) if m.re.groups >= 2 else "?"
        if fid in GUARDS:
            return f"run stopped at step {step}: {GUARDS[fid]}"
    if re.search(r"Lost atoms", text):
        line = re.search(r"ERROR[^\n]*Lost atoms[^\n]*", text)
        return "run stopped: atoms were lost (left the box); the integration is unstable or a wall leaks" + (
            f" [{line.group(0)}]" if line else "")
    if re.search(r"Non-numeric atom coords", text):
        return "run stopped: atom coordinates became NaN (simulation unstable; lower dt)"
    m = re.search(r"ERROR[^\n]*", text)
    if m:
        return f"LAMMPS error: {m.group(0)}"
    return "LAMMPS failed without an error message (see log.lammps)"
