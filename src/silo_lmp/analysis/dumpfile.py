"""Structure of LAMMPS text dump files: a validating pre-scan and a small writer.

MDAnalysis's DumpReader (used for the per-atom data, see ``trajectory``)
finds frames by counting lines, so a truncated frame or a changing atom count
would be read as garbage; it also drops the box origin (positions are shifted
so the box starts at 0). ``DumpIndex`` scans the file once, checks every frame
header and the line count of every frame, and keeps per frame the step, the
box bounds (to undo the shift) and the byte offset. Errors name the file,
frame index (0-based) and step.

``write_dump`` writes frames in the LAMMPS ``dump custom`` text format (used by
the tests, the benchmark and anyone converting data from other programs).
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from ..run_folder.jsonfile import tmp_name
from .errors import DumpFormatError

#: header lines before the atom lines of one frame (TIMESTEP x2, NUMBER x2, BOX x4, ATOMS x1)
HEADER_LINES = 9


@dataclass(frozen=True)
class DumpIndex:
    """Per-frame metadata of a dump file.

    steps: timestep of each frame; box_lo, box_hi: (n_frames, 3) box bounds
    (orthogonal boxes; for triclinic, the bounding box); boundary: the
    LAMMPS boundary flags of the first frame (e.g. ("ff", "ff", "pp"));
    columns: per-atom column names (constant over the file); n_atoms.
    """

    path: str
    n_atoms: int
    columns: tuple[str, ...]
    boundary: tuple[str, ...]
    steps: np.ndarray
    box_lo: np.ndarray
    box_hi: np.ndarray
    offsets: np.ndarray

    @property
    def n_frames(self) -> int:
        return len(self.steps)

    def periodic(self) -> tuple[bool, bool, bool]:
        """Whether x, y, z are periodic (boundary flag 'pp')."""
        return tuple(b == "pp" for b in self.boundary)  # type: ignore[return-value]

    def require(self, names, why: str) -> None:
        """Raise MissingColumnError unless every column in ``names`` is present."""
        from .errors import MissingColumnError

        missing = [c for c in names if c not in self.columns]
        if missing:
            raise MissingColumnError(
                f"{self.path}: column(s) {missing} needed for {why} are not in the dump "
                f"(columns: {' '.join(self.columns)})"
            )


def _expect(line: bytes, prefix: bytes, path, frame, step, what) -> None:
    if not line.startswith(prefix):
        got = line.decode(errors="replace").strip() or "<end of file>"
        raise DumpFormatError(
            f"{path}: frame {frame} (step {step}) is corrupt or truncated: expected {what!r}, got {got[:60]!r}"
        )


def scan_dump(path: str | os.PathLike) -> DumpIndex:
    """Scan a LAMMPS text dump, validating its structure; return its ``DumpIndex``.

    Raises FileNotFoundError if absent, DumpFormatError for an empty file, a bad
    header, a truncated or corrupt frame (naming it), a changing atom count or
    changing columns, and for header items MDAnalysis cannot read (e.g. ``ITEM: UNITS``).
    """
    path = str(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{path}: dump file not found")
    steps, los, his, offsets = [], [], [], []
    n_atoms = columns = boundary = None
    with open(path, "rb") as f:
        frame = 0
        while True:
            off = f.tell()
            line = f.readline()
            if not line:
                break
            step = "?"
            _expect(line, b"ITEM: TIMESTEP", path, frame, step, "ITEM: TIMESTEP")
            sline = f.readline()
            try:
                step = int(sline)
            except ValueError:
                raise DumpFormatError(f"{path}: frame {frame}: bad timestep line {sline[:40]!r}") from None
            line = f.readline()
            if line.startswith(b"ITEM: UNITS") or line.startswith(b"ITEM: TIME"):
                raise DumpFormatError(
                    f"{path}: frame {frame} (step {step}) has {line.strip().decode()!r}; MDAnalysis cannot "
                    "read it: remove 'dump_modify units/time yes'"
                )
            _expect(line, b"ITEM: NUMBER OF ATOMS", path, frame, step, "ITEM: NUMBER OF ATOMS")
            try:
                n = int(f.readline())
            except ValueError:
                raise DumpFormatError(f"{path}: frame {frame} (step {step}): bad atom count line") from None
            if n_atoms is None:
                n_atoms = n
                if n <= 0:
                    raise DumpFormatError(f"{path}: frame 0 has {n} atoms")
            elif n != n_atoms:
                raise DumpFormatError(
                    f"{path}: atom count changes from {n_atoms} (frame 0) to {n} at frame {frame} "
                    f"(step {step}); the reader needs a constant atom count (dump a fixed group, keep N constant)"
                )
            line = f.readline()
            _expect(line, b"ITEM: BOX BOUNDS", path, frame, step, "ITEM: BOX BOUNDS")
            flags = tuple(line.split()[3:])
            if any(fl in (b"xy", b"xz", b"yz") for fl in flags):
                flags = flags[3:]
            lo, hi = [], []
            for dim in range(3):
                parts = f.readline().split()
                try:
                    lo.append(float(parts[0]))
                    hi.append(float(parts[1]))
                except (IndexError, ValueError):
                    raise DumpFormatError(
                        f"{path}: frame {frame} (step {step}) is corrupt or truncated in the box bounds"
                    ) from None
            line = f.readline()
            _expect(line, b"ITEM: ATOMS", path, frame, step, "ITEM: ATOMS <columns>")
            cols = tuple(c.decode() for c in line.split()[2:])
            if columns is None:
                columns = cols
                boundary = tuple(fl.decode() for fl in flags)
            elif cols != columns:
                raise DumpFormatError(
                    f"{path}: columns change at frame {frame} (step {step}): {' '.join(cols)} "
                    f"instead of {' '.join(columns)}"
                )
            ncol = len(cols)
            for i in range(n):
                aline = f.readline()
                if i == 0 or i == n - 1:
                    nf = len(aline.split())
                    if nf != ncol or not aline.endswith(b"\n"):
                        what = "truncated" if (nf < ncol or not aline.endswith(b"\n")) else "corrupt"
                        raise DumpFormatError(
                            f"{path}: frame {frame} (step {step}) is {what}: atom line {i + 1} of {n} has "
                            f"{nf} fields, expected {ncol}"
                        )
            steps.append(step)
            los.append(lo)
            his.append(hi)
            offsets.append(off)
            frame += 1
    if n_atoms is None:
        raise DumpFormatError(f"{path}: empty dump file")
    steps_a = np.asarray(steps, dtype=np.int64)
    if len(steps_a) > 1 and np.any(np.diff(steps_a) <= 0):
        k = int(np.nonzero(np.diff(steps_a) <= 0)[0][0]) + 1
        raise DumpFormatError(
            f"{path}: steps do not increase at frame {k} (step {steps_a[k]} after {steps_a[k - 1]}); "
            "concatenated or restarted dumps must be cleaned first"
        )
    return DumpIndex(path, int(n_atoms), columns, boundary, steps_a, np.asarray(los, float),
                     np.asarray(his, float), np.asarray(offsets, np.int64))


def write_dump(path, frames, boundary=("ff", "ff", "pp")) -> None:
    """Write frames in LAMMPS ``dump custom`` text format.

    ``frames`` is an iterable of dicts with keys ``step`` (int), ``box`` (
    ((xlo, xhi), (ylo, yhi), (zlo, zhi))) and ``atoms`` (a dict column name ->
    1-D array, in column order; ``id`` and ``type`` are written as integers,
    also ``mol`` and image flags ``ix iy iz``). Positions are written at full
    double precision. The file is written to ``path`` atomically.
    """
    int_cols = {"id", "type", "mol", "ix", "iy", "iz"}
    tmp = tmp_name(path)   # the one temporary-name pattern (run_folder.jsonfile)
    with open(tmp, "w") as f:
        for fr in frames:
            atoms = fr["atoms"]
            cols = list(atoms)
            n = len(atoms[cols[0]])
            f.write(f"ITEM: TIMESTEP\n{int(fr['step'])}\nITEM: NUMBER OF ATOMS\n{n}\n")
            f.write(f"ITEM: BOX BOUNDS {' '.join(boundary)}\n")
            for lo, hi in fr["box"]:
                f.write(f"{lo!r} {hi!r}\n")
            f.write("ITEM: ATOMS " + " ".join(cols) + "\n")
            arrs = []
            for c in cols:
                a = np.asarray(atoms[c])
                arrs.append(a.astype(np.int64) if c in int_cols else a.astype(np.float64))
            fmt = " ".join("%d" if c in int_cols else "%.17g" for c in cols)
            table = np.column_stack([a.astype(object) for a in arrs])
            np.savetxt(f, table, fmt=fmt)
    os.replace(tmp, path)
