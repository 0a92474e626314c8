"""Change a scene by dotted keys (``container.hole``), through the same validator as YAML.

``Scene.replace({"container.hole": 8})`` and a campaign's sweeps both go through
``apply_changes`` (dotted keys into the scene's plain-dict form) and then
``schema.from_dict_normalised`` (the YAML schema check and ``Scene.normalised``; the
same path as ``io.scene_from_dict``), so Python, YAML
and campaign files accept and reject exactly the same input, with the same messages
(``file: key = value: what is allowed``).

A normalised scene carries its filled-in defaults, some of which are derived from other
keys (``protocol.flow.strips`` from the width, ``protocol.settle.rest_ke`` from the grain
mass, gravity and diameter, every grain default from ``grains.model``). ``replace_scene``
first puts back None for each value that still equals its default, so that changing a key
re-derives what depends on it; a value set to anything else is kept. (A value set by hand
to exactly its default is therefore treated as the default.)

The scene model's ``Scene.replace`` calls ``replace_scene``; this module works on any scene
through its class (``type(scene)``) and so imports neither the model nor the YAML reader.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import types
import typing

from .errors import SceneError
from .schema import from_dict_normalised, to_dict


def _dataclass_of(tp):
    """The dataclass inside ``X`` or ``X | None``, else None."""
    if typing.get_origin(tp) in (typing.Union, types.UnionType):
        for a in typing.get_args(tp):
            if dataclasses.is_dataclass(a):
                return a
        return None
    return tp if dataclasses.is_dataclass(tp) else None


def defaultable_keys(cls, prefix: str = "") -> list[str]:
    """Dotted keys of dataclass ``cls`` (the scene class) whose default is None (filled in,
    or left unset, by ``normalised``)."""
    out = []
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        key = prefix + f.name
        if f.default is None:
            out.append(key)
        sub = _dataclass_of(hints[f.name])
        if sub is not None:
            out += defaultable_keys(sub, key + ".")
    return out


def get_dotted(data: dict, key: str):
    """Value at dotted ``key`` of a nested dict (KeyError if a part is missing)."""
    node = data
    for part in key.split("."):
        if not isinstance(node, dict) or part not in node:
            raise KeyError(key)
        node = node[part]
    return node


def set_dotted(data: dict, key: str, value, source: str | None = None) -> None:
    """Set dotted ``key`` in nested dict ``data`` (creating mappings on the way).

    Raises SceneError if ``key`` is empty or a part on the way holds a non-mapping value.
    Unknown keys are caught later by the schema, which lists the allowed ones.
    """
    if not isinstance(key, str) or not key or any(not p for p in key.split(".")):
        raise SceneError(str(key), value, "a dotted scene key such as container.hole", source)
    parts = key.split(".")
    node = data
    for i, part in enumerate(parts[:-1]):
        nxt = node.get(part)
        if nxt is None:
            nxt = node[part] = {}
        elif not isinstance(nxt, dict):
            where = ".".join(parts[: i + 1])
            raise SceneError(key, value, f"{where} is {nxt!r}, not a mapping, so it has no key "
                                         f"{'.'.join(parts[i + 1:])}", source)
        node = nxt
    node[parts[-1]] = value


def apply_changes(data: dict, changes: dict, source: str | None = None) -> dict:
    """A deep copy of scene dict ``data`` with every dotted key of ``changes`` set."""
    if not isinstance(changes, dict):
        raise SceneError("changes", changes, "a mapping of dotted scene keys to values", source)
    out = copy.deepcopy(data or {})
    if not isinstance(out, dict):
        raise SceneError("scene", out, "a mapping of scene keys", source)
    for k, v in changes.items():
        set_dotted(out, k, copy.deepcopy(v), source)
    return out


def _defaults_reset(scene) -> dict:
    """Plain dict of ``scene`` with None for every value that equals its (derived) default."""
    return copy.deepcopy(_defaults_reset_cached(scene))


@functools.lru_cache(maxsize=64)
def _defaults_reset_cached(scene) -> dict:
    cls = type(scene)
    data = to_dict(scene)
    reset = []
    for key in defaultable_keys(cls):
        try:
            value = get_dotted(data, key)
        except KeyError:
            continue
        if value is None:
            continue
        probe = apply_changes(data, {key: None})
        try:
            default = get_dotted(to_dict(from_dict_normalised(cls, probe)), key)
        except (SceneError, KeyError):
            continue
        if default == value:
            reset.append(key)
    for key in reset:
        set_dotted(data, key, None)
    return data


def replace_scene(scene, changes: dict, source: str | None = None):
    """A new normalised scene: ``scene`` with the dotted keys of ``changes`` set.

    Example: ``replace_scene(base, {"container.hole": 8, "grains.n": 1500})``. Validation
    and messages are those of a YAML scene; ``source`` names the file the changes came
    from in the messages. See the module docstring for derived defaults.
    """
    return from_dict_normalised(type(scene), apply_changes(_defaults_reset(scene), changes, source), source)
