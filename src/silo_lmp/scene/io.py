"""Scenes to and from YAML: YAML -> dict -> validated, normalised ``Scene``.

Scene files are read with ``SceneLoader``, PyYAML's safe loader with two changes
every user expects: numbers in exponent notation without a dot (``5e-4``,
``1e6``) are numbers (YAML 1.1 would read them as strings), and a key given
twice in one mapping is an error (YAML would silently keep the last one).
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import yaml

from ..run_folder.jsonfile import atomic_write_text

from .errors import SceneError
from .model import Scene
from .schema import from_dict_normalised, to_dict

#: exponent notation that YAML 1.1 leaves as a string: no dot (1e6, 5e-4) or an unsigned
#: exponent (2.5e3); the standard float pattern already covers 1.0e-3 and .5
_EXPONENT_FLOAT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")


class SceneLoader(yaml.SafeLoader):
    """Safe YAML loader for scene files (see the module docstring)."""


SceneLoader.add_implicit_resolver("tag:yaml.org,2002:float", _EXPONENT_FLOAT, list("-+0123456789."))


def _recursive_alias(root) -> int | None:
    """Line of the first anchor used inside the value it names (``a: &x [*x]``), or None: such a
    document has no finite data (and every walk over it would recurse forever)."""
    done: set = set()

    def walk(node, ancestors: set) -> int | None:
        if not isinstance(node, (yaml.MappingNode, yaml.SequenceNode)) or id(node) in done:
            return None
        if id(node) in ancestors:
            return node.start_mark.line + 1
        ancestors.add(id(node))
        children = [c for kv in node.value for c in kv] if isinstance(node, yaml.MappingNode) else node.value
        for child in children:
            found = walk(child, ancestors)
            if found:
                return found
        ancestors.discard(id(node))
        done.add(id(node))
        return None

    return walk(root, set())


def _duplicate_keys(node, path: str = "") -> tuple[str, int, int] | None:
    """(dotted key, first line, repeated line) of the first key given twice in a mapping, or None."""
    if isinstance(node, yaml.MappingNode):
        seen: dict = {}
        for key, value in node.value:
            if key.tag == "tag:yaml.org,2002:merge":
                continue
            name = key.value if isinstance(key, yaml.ScalarNode) else None
            sub = f"{path}.{name}" if path else str(name)
            if name is not None:
                if name in seen:
                    return sub, seen[name] + 1, key.start_mark.line + 1
                seen[name] = key.start_mark.line
            found = _duplicate_keys(value, sub)
            if found:
                return found
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            found = _duplicate_keys(item, f"{path}[{i}]")
            if found:
                return found
    return None


def parse_scene_yaml(text: str, source: str = "scene", what: str = "scene"):
    """The plain data of a scene YAML text (SceneLoader; also campaign files: ``what``); SceneError for
    invalid YAML, a repeated key or a recursive alias."""
    loader = SceneLoader(text)
    loader.name = source        # YAML error marks name the file, not "<unicode string>"
    try:
        node = loader.get_single_node()
        if node is None:
            return None
        loop = _recursive_alias(node)
        if loop:
            raise SceneError(what, source, f"not valid as a {what}: a recursive YAML alias (the anchor on line "
                             f"{loop} is used inside the value it names, as in `a: &x [*x]`): it has no finite "
                             "value; write the values out instead of the alias")
        dup = _duplicate_keys(node)
        if dup:
            key, first, again = dup
            raise SceneError(key, f"line {again}", f"key given twice (first on line {first}); YAML would keep "
                             "only the last one: remove one of them", source)
        return loader.construct_document(node)
    except yaml.YAMLError as exc:
        raise SceneError(what, source, f"not valid YAML: {exc}") from None
    finally:
        loader.dispose()


def scene_from_dict(data: dict, source: str | None = None) -> Scene:
    """Validated, normalised scene from a plain dict (as read from YAML); errors name ``source``."""
    return from_dict_normalised(Scene, data, source)


def read_scene_text(path: str | os.PathLike, what: str = "scene") -> str:
    """The text of a scene file (or of another YAML input of silo-lmp: ``what`` = "campaign");
    clear errors (naming the file) for a folder, a missing, unreadable, binary or non-UTF-8 file."""
    p = Path(path)
    if p.is_dir():
        raise SceneError(what, str(p), f"is a folder, not a {what} file (give the .yaml file)")
    if not p.is_file():
        raise FileNotFoundError(f"{what} file {p} does not exist")
    try:
        raw = p.read_bytes()
    except OSError as exc:
        raise SceneError(what, str(p), f"cannot be read: {exc.strerror or exc}") from None
    if raw[:2] in (b"\xff\xfe", b"\xfe\xff"):
        raise SceneError(what, str(p), "is UTF-16 text: save it as UTF-8")
    if b"\x00" in raw:
        raise SceneError(what, str(p), f"is a binary file, not a YAML {what}")
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise SceneError(what, str(p), f"is not UTF-8 text (byte {exc.start}): save it as UTF-8") from None


def load_scene(path: str | os.PathLike) -> Scene:
    """Read a scene YAML file; errors name the file and the dotted key.

    The top level must be a mapping with at least one key: an empty or comments-only
    file is an error (use ``default_scene()`` / ``--default`` for the built-in scene).
    """
    source = str(path)
    data = parse_scene_yaml(read_scene_text(path), source)
    if data is None or data == {}:
        raise SceneError("scene", data, "the file has no keys (empty or only comments); write the scene's "
                         "keys (docs/scenes.md), or use --default for the built-in scene", source)
    if not isinstance(data, dict):
        raise SceneError("scene", data, "the top level must be a mapping of scene keys (name, grains, "
                         "container, protocol, outputs, ...)", source)
    return scene_from_dict(data, source=source)


def scene_to_dict(scene: Scene) -> dict:
    """Plain dict of a scene (normalise first for the full form)."""
    return to_dict(scene)


def scene_to_yaml(scene: Scene) -> str:
    """YAML text of a scene, keys in model order (deterministic)."""
    return yaml.safe_dump(scene_to_dict(scene), sort_keys=False, default_flow_style=None)


def dump_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write the scene as YAML (atomically: temp file + rename)."""
    return atomic_write_text(path, scene_to_yaml(scene))
