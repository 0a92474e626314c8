"""The one atomic writer and the one JSON sanitiser of silo-lmp.

``atomic_write_text``: the text goes to a temporary name in the same folder,
``.NAME.tmpPID``, and is renamed into place with ``os.replace`` (atomic on POSIX within
one file system), so a reader never sees half a file. One temporary-name pattern
everywhere, the one ``ownership`` knows to leave out of a marker.

``plain``: a JSON-able copy of results (numpy scalars and arrays to plain Python, NaN
and inf to None, keys to strings); numpy is not imported here (anything with
``tolist`` is converted).
"""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

#: suffix of the temporary name (``.NAME`` + TMP_SUFFIX + pid) of a file being written
TMP_SUFFIX = ".tmp"


def tmp_name(path: str | os.PathLike) -> Path:
    """The temporary name ``path`` is written under before the rename."""
    p = Path(path)
    return p.with_name(f".{p.name}{TMP_SUFFIX}{os.getpid()}")


def is_tmp_name(name: str) -> bool:
    """Whether ``name`` is a temporary name of this process (``tmp_name``)."""
    return name.endswith(f"{TMP_SUFFIX}{os.getpid()}")


def is_staging_name(name: str) -> bool:
    """Whether ``name`` is a temporary name of any process (``.NAME.tmpPID``): what an atomic write
    killed half-way leaves behind."""
    head, sep, pid = name.rpartition(TMP_SUFFIX)
    return bool(sep) and name.startswith(".") and len(head) > 1 and pid.isdigit()


def atomic_write_text(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to ``path`` atomically (temporary name in the same folder, then rename)."""
    p = Path(path)
    t = tmp_name(p)
    t.write_text(text)
    os.replace(t, p)
    return p


def plain(o):
    """JSON-able copy: numpy scalars and arrays to plain Python, NaN and inf to None, keys to str."""
    if isinstance(o, dict):
        return {str(k): plain(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [plain(v) for v in o]
    if hasattr(o, "tolist"):  # numpy array or scalar
        return plain(o.tolist())
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


def write_json(path: str | os.PathLike, data, indent: int = 2) -> Path:
    """``data`` sanitised (``plain``) as indented JSON, written atomically."""
    return atomic_write_text(path, json.dumps(plain(data), indent=indent) + "\n")


def read_json(path: str | os.PathLike, what: str = "JSON file"):
    """The parsed JSON of ``path``; FileNotFoundError or ValueError naming the file."""
    p = Path(path)
    if not p.is_file():
        raise FileNotFoundError(f"{p}: no such {what}")
    try:
        return json.loads(p.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{p}: not valid JSON ({exc})") from None
