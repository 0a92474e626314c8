"""Scenes to and from YAML: YAML -> dict -> validated, normalised ``Scene``."""

from __future__ import annotations

import os
from pathlib import Path

import yaml

from .errors import SceneError
from .model import Scene
from .schema import from_dict, to_dict


def scene_from_dict(data: dict, source: str | None = None) -> Scene:
    """Validated, normalised scene from a plain dict (as read from YAML)."""
    try:
        return from_dict(Scene, data).normalised()
    except SceneError as exc:
        raise (exc.with_source(source) if source else exc) from None


def load_scene(path: str | os.PathLike) -> Scene:
    """Read a scene YAML file; errors name the file and the dotted key."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"scene file {path} does not exist")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise SceneError("scene", str(path), f"not valid YAML: {exc}") from None
    return scene_from_dict(data or {}, source=str(path))


def scene_to_dict(scene: Scene) -> dict:
    """Plain dict of a scene (normalise first for the full form)."""
    return to_dict(scene)


def scene_to_yaml(scene: Scene) -> str:
    """YAML text of a scene, keys in model order (deterministic)."""
    return yaml.safe_dump(scene_to_dict(scene), sort_keys=False, default_flow_style=None)


def dump_scene(scene: Scene, path: str | os.PathLike) -> Path:
    """Write the scene as YAML (atomically: temp file + rename)."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(scene_to_yaml(scene))
    os.replace(tmp, path)
    return path
