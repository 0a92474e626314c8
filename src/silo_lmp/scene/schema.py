"""Build frozen dataclasses from plain dicts with type checks and dotted-path errors.

Only the types the scene model uses are supported: bool, int, float, str,
``X | None``, ``tuple[str, ...]`` and nested dataclasses. A field may carry
``metadata={"choices": (...)}`` to restrict its values.
"""

from __future__ import annotations

import dataclasses
import types
import typing

from .errors import SceneError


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


def _convert(tp, value, path: str, meta) -> object:
    origin = typing.get_origin(tp)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        if value is None:
            return None
        return _convert(args[0], value, path, meta)
    if dataclasses.is_dataclass(tp):
        if isinstance(value, tp):
            return value
        return from_dict(tp, value, path)
    if origin is tuple:
        if isinstance(value, str) or not isinstance(value, (list, tuple)):
            raise SceneError(path, value, "expected a list of strings")
        for i, v in enumerate(value):
            if not isinstance(v, str):
                raise SceneError(f"{path}[{i}]", v, "expected a string")
        out = tuple(value)
    elif tp is bool:
        if not isinstance(value, bool):
            raise SceneError(path, value, "expected true or false")
        out = value
    elif tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            if isinstance(value, float) and value.is_integer() and not isinstance(value, bool):
                value = int(value)
            else:
                raise SceneError(path, value, "expected an integer")
        out = value
    elif tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(path, value, "expected a number")
        out = float(value)
    elif tp is str:
        if not isinstance(value, str):
            raise SceneError(path, value, "expected a string")
        out = value
    else:  # pragma: no cover - programming error in the model
        raise TypeError(f"unsupported field type {tp} at {path}")
    choices = meta.get("choices")
    if choices is not None:
        items = out if isinstance(out, tuple) else (out,)
        for v in items:
            if v not in choices:
                raise SceneError(path, value, f"expected one of {', '.join(map(str, choices))}")
    return out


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
            raise SceneError(
                f"{path + '.' if path else ''}{key}", data[key],
                f"unknown key; allowed keys here: {', '.join(fields)}",
            )
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            sub = f"{path + '.' if path else ''}{name}"
            kwargs[name] = _convert(hints[name], data[name], sub, f.metadata)
    return cls(**kwargs)


def to_dict(obj) -> dict:
    """Plain-dict form of a (nested) scene dataclass; tuples become lists."""
    out = {}
    for f in dataclasses.fields(obj):
        v = getattr(obj, f.name)
        if dataclasses.is_dataclass(v):
            v = to_dict(v)
        elif isinstance(v, tuple):
            v = list(v)
        out[f.name] = v
    return out
