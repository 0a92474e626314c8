"""Atomic writers for analysis outputs: JSON, CSV and figures.

Each file is written to a temporary name in the same folder and renamed into
place, so a reader never sees a half-written table or image. None replaces a file
of someone else that an active output session keeps (``run_folder.ownership``).
"""

from __future__ import annotations

import csv
import json
import os
from pathlib import Path

import numpy as np

from ..run_folder.jsonfile import atomic_write_text, plain, tmp_name
from ..run_folder.ownership import check_writable


def write_text(path, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (``run_folder.jsonfile.atomic_write_text``)."""
    p = Path(path)
    check_writable(p)
    p.parent.mkdir(parents=True, exist_ok=True)
    return atomic_write_text(p, text)


def write_json(path, data) -> Path:
    """Write ``data`` (dicts, lists, numpy arrays/scalars; NaN -> null: ``run_folder.jsonfile.plain``) as
    indented JSON, atomically."""
    return write_text(path, json.dumps(plain(data), indent=2) + "\n")


def write_csv(path, columns: dict) -> Path:
    """Write equal-length 1-D columns (name -> array) as CSV with a header row, atomically."""
    p = Path(path)
    check_writable(p)
    p.parent.mkdir(parents=True, exist_ok=True)
    names = list(columns)
    arrs = [np.asarray(columns[n]).ravel() for n in names]
    n = {a.size for a in arrs}
    if len(n) > 1:
        raise ValueError(f"write_csv {p}: columns have different lengths {sorted(n)}")
    t = tmp_name(p)
    with open(t, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for row in zip(*arrs):
            w.writerow([repr(float(v)) if isinstance(v, (float, np.floating)) else v for v in row])
    os.replace(t, p)
    return p


def save_figure(fig, path, formats=("png",), dpi: int = 150) -> list[Path]:
    """Save a matplotlib figure as ``path`` with each extension in ``formats``, atomically; returns the paths."""
    out = []
    base = Path(path)
    base.parent.mkdir(parents=True, exist_ok=True)
    for ext in formats:
        p = base.with_suffix("." + ext)
        check_writable(p)
        t = tmp_name(p)
        fig.savefig(t, format=ext, dpi=dpi, bbox_inches="tight")
        os.replace(t, p)
        out.append(p)
    return out


class StagedFolder:
    """Write a set of outputs into a hidden folder inside their destination; move them into
    place only when the block succeeds (``with StagedFolder(dest) as tmp: ...``).

    On an error the hidden folder is removed, so a failed analysis leaves no half-written
    tables behind. On success each file is moved into ``dest`` (other files already there are
    kept; a file of someone else that an output session protects is never replaced), JSON
    files last, so that a summary such as ``analysis.json`` is present only once everything
    it describes is.
    """

    def __init__(self, dest):
        self.dest = Path(dest)
        self.tmp = self.dest / f".partial-{os.getpid()}"

    def __enter__(self) -> Path:
        import shutil

        if self.tmp.exists():
            shutil.rmtree(self.tmp)
        self.tmp.mkdir(parents=True)
        return self.tmp

    def __exit__(self, exc_type, exc, tb) -> bool:
        import shutil

        try:
            if exc_type is None:
                self.commit()
        finally:
            shutil.rmtree(self.tmp, ignore_errors=True)
        return False

    def commit(self) -> None:
        files = sorted((p for p in self.tmp.rglob("*") if p.is_file()), key=lambda p: (p.suffix == ".json", str(p)))
        targets = [self.dest / f.relative_to(self.tmp) for f in files]
        for t in targets:          # refuse before moving anything
            check_writable(t)
            if t.is_dir():
                raise IsADirectoryError(f"{t}: a folder is in the way of an output file")
        for f, t in zip(files, targets):
            t.parent.mkdir(parents=True, exist_ok=True)
            os.replace(f, t)
