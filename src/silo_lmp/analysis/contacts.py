"""Reader of the per-contact dump (``outputs.contacts``: ``contacts.lammpstrj``, docs/CONTRACTS.md).

A LAMMPS ``dump local`` of ``compute property/local patom1 patom2 ptype1 ptype2`` and ``compute
pair/local dx dy fx fy p3 p4`` (pair_gran_wca's single() extras): per contact the atom ids i, j and
types, the branch vector d = x_i - x_j (minimum image) and the force on i from j, normal part
(fnx, fny: Eqs. 3-4, along d) and transverse part (ftx, fty: Eq. 5). The force on j is minus it.

``ContactDump(path)`` scans the file once (byte offsets of the frames, like ``scan_dump``) and
reads one frame at a time (``frame(k)``, ``at_step(step)``) as a ``ContactFrame``; the numbers are
parsed by numpy in C (``np.fromstring``), a few ms per 10^4 contacts.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..run_folder.dump_columns import CONTACT_COLUMNS
from .errors import DumpFormatError


@dataclass(frozen=True)
class ContactFrame:
    """One frame of contacts: ids (n,) i, j; types itype, jtype; branch (n, 2) = x_i - x_j;
    force_normal, force_tangential (n, 2): on i from j; ``force`` their sum."""

    step: int
    i: np.ndarray
    j: np.ndarray
    itype: np.ndarray
    jtype: np.ndarray
    branch: np.ndarray
    force_normal: np.ndarray
    force_tangential: np.ndarray

    @property
    def force(self) -> np.ndarray:
        return self.force_normal + self.force_tangential

    @property
    def n_contacts(self) -> int:
        return int(self.i.size)


class ContactDump:
    """The frames of a contact dump (module docstring): ``steps``, ``n_frames``, ``frame(k)``, ``at_step(s)``."""

    def __init__(self, path: str | os.PathLike):
        self.path = os.fspath(path)
        offsets, steps, counts, cols = [], [], [], None
        try:
            fh = open(self.path, "rb")
        except OSError as exc:
            raise DumpFormatError(f"{self.path}: cannot read the contact dump ({exc.strerror})") from None
        with fh:
            pos = 0
            while True:
                line = fh.readline()
                if not line:
                    break
                if line.strip() == b"":
                    pos += len(line)
                    continue
                if not line.startswith(b"ITEM: TIMESTEP"):
                    raise DumpFormatError(f"{self.path}: byte {pos}: expected 'ITEM: TIMESTEP', got "
                                          f"{line[:40]!r} (not a LAMMPS local dump, or cut mid-frame)")
                head = [fh.readline() for _ in range(8)]
                try:
                    step = int(head[0])
                    n = int(head[2])
                except (ValueError, IndexError):
                    raise DumpFormatError(f"{self.path}: byte {pos}: malformed frame header") from None
                if not head[7].startswith(b"ITEM: ENTRIES"):
                    raise DumpFormatError(f"{self.path}: step {step}: expected 'ITEM: ENTRIES', got {head[7][:40]!r}")
                names = tuple(head[7].split()[2:])
                if cols is None:
                    cols = names
                    missing = [c for c in CONTACT_COLUMNS if c.encode() not in cols]
                    if missing:
                        raise DumpFormatError(f"{self.path}: columns {', '.join(missing)} missing (have "
                                              f"{b' '.join(cols).decode()}; a dump of outputs.contacts has "
                                              f"{' '.join(CONTACT_COLUMNS)})")
                elif names != cols:
                    raise DumpFormatError(f"{self.path}: step {step}: columns differ from the first frame's")
                body = fh.tell()
                for _ in range(n):
                    if not fh.readline():
                        raise DumpFormatError(f"{self.path}: step {step}: {n} entries announced, file ends early")
                offsets.append(body)
                steps.append(step)
                counts.append(n)
                pos = fh.tell()
        self._offsets = np.asarray(offsets, dtype=np.int64)
        self._counts = np.asarray(counts, dtype=np.int64)
        self._steps = np.asarray(steps, dtype=np.int64)
        self._steps.setflags(write=False)
        self._cols = [c.decode() for c in (cols or ())]
        self._index = {int(s): k for k, s in enumerate(self._steps)}   # a repeated step: the last frame

    @property
    def steps(self) -> np.ndarray:
        return self._steps

    @property
    def n_frames(self) -> int:
        return int(self._steps.size)

    def has_step(self, step: int) -> bool:
        return int(step) in self._index

    def at_step(self, step: int) -> ContactFrame:
        k = self._index.get(int(step))
        if k is None:
            raise ValueError(f"{self.path}: no contact frame at step {step} (the contact dump must share "
                             "the grain dump's steps: outputs.contacts writes at outputs.dump.every)")
        return self.frame(k)

    def frame(self, k: int) -> ContactFrame:
        n = int(self._counts[k])
        ncol = len(self._cols)
        if n == 0:
            a = np.zeros((0, ncol))
        else:
            with open(self.path, "rb") as fh:
                fh.seek(int(self._offsets[k]))
                text = b"".join(fh.readline() for _ in range(n))
            a = np.fromstring(text, sep=" ")   # C parser (text mode is not deprecated)
            if a.size != n * ncol:
                raise DumpFormatError(f"{self.path}: step {self._steps[k]}: {a.size} numbers, expected "
                                      f"{n} contacts x {ncol} columns")
            a = a.reshape(n, ncol)
        c = {nm: a[:, q] for q, nm in enumerate(self._cols)}
        if not np.all(np.isfinite(a)):
            raise DumpFormatError(f"{self.path}: step {self._steps[k]}: non-finite values")
        return ContactFrame(int(self._steps[k]), c["i"].astype(np.int64), c["j"].astype(np.int64),
                            c["itype"].astype(np.int64), c["jtype"].astype(np.int64),
                            np.column_stack([c["dx"], c["dy"]]), np.column_stack([c["fnx"], c["fny"]]),
                            np.column_stack([c["ftx"], c["fty"]]))


def open_contacts(path) -> ContactDump:
    return ContactDump(path)
