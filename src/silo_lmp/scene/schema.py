"""Type and choice checks of the scene dataclasses: one validator for Python and YAML scenes.

``check_value`` is the only place that checks a field's type, its ``choices``
(``metadata={"choices": (...)}``) and that numbers are finite. It serves both
paths into a scene:

* ``from_dict`` builds dataclasses from plain dicts (YAML), converting nested
  mappings and lists and rejecting unknown keys;
* ``validate`` checks an already built dataclass tree (Python, or the result of
  ``from_dict``); ``Scene.normalised()`` calls it first, so a scene built in
  Python is refused exactly like the same values in YAML;
* ``from_dict_normalised`` is the one way from a plain dict to a normalised scene
  (``io.scene_from_dict`` for YAML, ``replace.replace_scene`` for dotted changes).

Only the types the scene model uses are supported: bool, int, float, str,
``X | None``, ``tuple[str, ...]`` and nested dataclasses. Errors are
``SceneError`` naming the dotted key, the value and what is expected.
"""

from __future__ import annotations

import dataclasses
import math
import numbers
import types
import typing

from .errors import SceneError

#: largest integer a scene may hold: LAMMPS reads step counts and intervals (run N,
#: dump / thermo / restart intervals) as 32-bit ints and refuses anything larger
MAX_INT = 2**31 - 1


def _describe(tp) -> str:
    if tp is bool:
        return "true or false"
    if tp is int:
        return "an integer"
    if tp is float:
        return "a number"
    if tp is str:
        return "a string"
    if dataclasses.is_dataclass(tp):
        return f"a mapping with keys {', '.join(f.name for f in dataclasses.fields(tp))}"
    if typing.get_origin(tp) is tuple:
        return "a list of strings"
    return str(tp)


def _optional(tp):
    """(inner type, whether None is allowed) of ``X | None`` (or (tp, False))."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return args[0], len(args) < len(typing.get_args(tp))
    return tp, False


def check_value(tp, value, path: str, meta=None, mappings: bool = False):
    """``value`` checked against field type ``tp`` (and ``meta["choices"]``); returns it converted.

    Conversions: integral floats to int (YAML ``150.0``), lists to tuples, numpy
    scalars to Python numbers. ``mappings``: a dict may stand for a nested
    dataclass (YAML); from Python a nested part must be an object of its class.
    """
    meta = meta or {}
    words = meta.get(WORDS)
    if words and isinstance(value, str):   # a field that takes a number or one of a few words ("auto")
        if value in words:
            return value
        raise SceneError(path, value, f"expected a positive number of steps or one of {', '.join(words)}")
    inner, nullable = _optional(tp)
    if value is None:
        if nullable:
            return None
        raise SceneError(path, value, f"expected {_describe(inner)}, not null/None")
    tp = inner
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return validate(value, path)
        if mappings and isinstance(value, dict):
            return from_dict(tp, value, path)
        if mappings:
            raise SceneError(path, value, f"expected {_describe(tp)}")
        raise SceneError(path, value, f"expected a {tp.__name__}(...) object"
                         + (" (a dict is only accepted from YAML / scene_from_dict)" if isinstance(value, dict)
                            else ""))
    if origin is tuple:
        if isinstance(value, (str, bytes)) or not isinstance(value, (list, tuple)):
            raise SceneError(path, value, "expected a list of strings"
                             + (" (a single string is not split: give a list, e.g. ['id', 'x'])"
                                if isinstance(value, str) else ""))
        for i, v in enumerate(value):
            if not isinstance(v, str):
                raise SceneError(f"{path}[{i}]", v, "expected a string")
        out = tuple(value)
    elif tp is bool:
        if not isinstance(value, (bool, _np_bool())):
            raise SceneError(path, value, "expected true or false")
        out = bool(value)
    elif tp is int:
        if isinstance(value, (bool, _np_bool())):
            raise SceneError(path, value, "expected an integer")
        if isinstance(value, numbers.Integral):
            out = int(value)
        elif isinstance(value, numbers.Real) and math.isfinite(value) and float(value).is_integer():
            out = int(value)
        else:
            raise SceneError(path, value, "expected an integer")
        if abs(out) > MAX_INT:
            raise SceneError(path, value, f"expected an integer of at most {MAX_INT} (LAMMPS reads 32-bit "
                             "step counts and intervals)")
    elif tp is float:
        if isinstance(value, (bool, _np_bool())) or not isinstance(value, numbers.Real):
            raise SceneError(path, value, "expected a number")
        out = float(value)
        if not math.isfinite(out):
            raise SceneError(path, value, "expected a finite number (not NaN or infinity)")
    elif tp is str:
        if not isinstance(value, str):
            raise SceneError(path, value, "expected a string")
        out = value
    else:  # pragma: no cover - programming error in the model
        raise TypeError(f"unsupported field type {tp} at {path}")
    choices = meta.get("choices")
    if choices is not None:
        for v in (out if isinstance(out, tuple) else (out,)):
            if v not in choices:
                raise SceneError(path, value if not isinstance(value, tuple) else list(value),
                                 f"expected one of {', '.join(map(str, choices))}")
    return out


def _np_bool():
    """numpy's bool type if numpy is loaded (a numpy bool is not a Python bool)."""
    import sys

    np = sys.modules.get("numpy")
    return np.bool_ if np is not None else bool


def _key(path: str, name: str) -> str:
    return f"{path}.{name}" if path else name


def validate(obj, path: str = ""):
    """Check every field of the dataclass ``obj`` (recursively); return it with values converted.

    Raises SceneError naming the first offending dotted key.
    """
    cls = type(obj)
    hints = typing.get_type_hints(cls)
    changed = {}
    for f in dataclasses.fields(cls):
        if not f.init:
            continue
        v = getattr(obj, f.name)
        out = check_value(hints[f.name], v, _key(path, f.name), f.metadata)
        if out is not v:
            changed[f.name] = out
    return dataclasses.replace(obj, **changed) if changed else obj


def from_dict(cls, data, path: str = ""):
    """Return ``cls(**data)`` after checking keys and value types; errors name ``path.key``."""
    where = path or "scene"
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise SceneError(where, data, f"expected {_describe(cls)}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    for key in data:
        if key not in fields:
            raise SceneError(_key(path, str(key)), data[key],
                             f"unknown key; allowed keys here: {', '.join(fields)}")
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            kwargs[name] = check_value(hints[name], data[name], _key(path, name), f.metadata, mappings=True)
    return cls(**kwargs)


def from_dict_normalised(cls, data, source: str | None = None):
    """``from_dict(cls, data).normalised()``: the validated, normalised scene (``cls``: the
    scene class) of plain dict ``data``; errors name ``source`` (the file) if given."""
    try:
        return from_dict(cls, data).normalised()
    except SceneError as exc:
        raise (exc.with_source(source) if source else exc) from None


#: field metadata key: an option beyond the paper that is left out of the plain-dict form
#: (scene files, summaries, campaign run hashes) while it is None (off), so adding it changes
#: neither the files nor the hashes of scenes that do not use it
OMIT_IF_NONE = "omit_if_none"
#: field metadata: words a numeric field also accepts (e.g. ("auto", "none"))
WORDS = "words"


def to_dict(obj) -> dict:
    """Plain-dict form of a (nested) scene dataclass; tuples become lists; fields marked
    OMIT_IF_NONE are left out while None."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if v is None and f.metadata.get(OMIT_IF_NONE):
            continue
        if dataclasses.is_dataclass(v):
            v = to_dict(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out


def differences(a: dict, b: dict, prefix: str = "") -> list[tuple[str, object, object]]:
    """Every dotted key whose value differs between two nested dicts (e.g. two scenes'
    ``to_dict``), as (key, value in a, value in b); a key missing on one side gives None there."""
    out: list[tuple[str, object, object]] = []
    for k in sorted(set(a) | set(b)):
        x, y = a.get(k), b.get(k)
        if isinstance(x, dict) and isinstance(y, dict):
            out += differences(x, y, f"{prefix}{k}.")
        elif x != y:
            out.append((f"{prefix}{k}", x, y))
    return out
