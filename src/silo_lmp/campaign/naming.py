"""Run names from the swept values: ``hole6_seed2``, or a format such as ``D{container.hole:g}d``.

Automatic names join, for every swept key (grid and zip, in file order), the key's last part
(two parts when two keys end alike: ``walls-type``) and the value (numbers with ``:g``,
booleans on/off). A ``sweep.name`` format is ``str.format`` with the run's values, dotted
keys reached as attributes (``{container.hole:g}``) and free variables by name. Names keep
only letters, digits and ``. _ + -`` (other characters become ``-``); they must be unique.
"""

from __future__ import annotations

import re
from types import SimpleNamespace

from .errors import CampaignError

_BAD = re.compile(r"[^A-Za-z0-9._+\-]")


def clean(text: str) -> str:
    """A folder-safe name."""
    return _BAD.sub("-", text).strip("-") or "run"


def value_label(v) -> str:
    if isinstance(v, bool):
        return "on" if v else "off"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, str):
        return v
    return clean(str(v))


def key_labels(keys: list[str]) -> dict:
    """Short label of each dotted key: its last part, or the last two if that is ambiguous."""
    out = {}
    for k in keys:
        parts = k.split(".")
        label = parts[-1]
        if sum(1 for o in keys if o.split(".")[-1] == label) > 1:
            label = "-".join(parts[-2:])
        out[k] = label
    return out


def _namespace(values: dict) -> dict:
    """Format fields: top-level names; dotted keys as nested attribute namespaces."""
    root: dict = {}
    for key, v in values.items():
        parts = key.split(".")
        node = root
        for p in parts[:-1]:
            node = node.setdefault(p, {})
            if not isinstance(node, dict):
                break
        else:
            node[parts[-1]] = v

    def ns(d):
        return {k: (SimpleNamespace(**ns(v)) if isinstance(v, dict) else v) for k, v in d.items()}

    return ns(root)


#: longest run name (a folder name: most file systems allow 255 bytes)
MAX_NAME = 255


def check_folder_name(name: str, fmt: str | None, values: dict, source: str | None = None) -> str:
    """``name`` if it is a plain folder name (not ``.``/``..`` or other dots only, not hidden, not too
    long); else CampaignError naming the sweep's name template."""
    bad = None
    if set(name) <= {"."}:
        bad = f"{name!r} is not a folder name (it means the folder itself or its parent)"
    elif name.startswith("."):
        bad = f"{name!r} would be a hidden folder"
    elif len(name.encode()) > MAX_NAME:
        bad = f"a name of {len(name.encode())} bytes is longer than a folder name may be ({MAX_NAME})"
    if bad:
        raise CampaignError("sweep.name", fmt if fmt is not None else "(automatic)",
                            f"the run with {values} gets the name {name[:60]!r}: {bad}; run names must be plain "
                            "folder names (letters, digits, . _ + -, not starting with a dot): change sweep.name "
                            "(or the swept values)", source)
    return name


def run_name(values: dict, swept: list[str], fmt: str | None, base_name: str, source: str | None = None) -> str:
    """The name of one run (see the module docstring)."""
    return check_folder_name(_run_name(values, swept, fmt, base_name, source), fmt, values, source)


def _run_name(values: dict, swept: list[str], fmt: str | None, base_name: str, source: str | None = None) -> str:
    if fmt is not None:
        try:
            return clean(fmt.format(**_namespace(values)))
        except (KeyError, AttributeError, IndexError, ValueError) as exc:
            raise CampaignError("sweep.name", fmt, f"a format of the sweep keys, e.g. \"D{{container.hole:g}}\" "
                                f"({type(exc).__name__}: {exc})", source) from None
    if not swept:
        return clean(base_name)
    labels = key_labels(swept)
    return clean("_".join(f"{labels[k]}{value_label(values[k])}" for k in swept))


def check_unique(names: list[str], points: list[dict], fmt: str | None, source: str | None = None) -> None:
    seen: dict = {}
    for n, p in zip(names, points):
        if n in seen:
            raise CampaignError("sweep.name", fmt or "(automatic)",
                                f"runs {seen[n]} and {p} both get the name {n!r}: give a sweep.name format that "
                                "tells them apart", source)
        seen[n] = p
