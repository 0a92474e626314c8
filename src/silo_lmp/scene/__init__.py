"""Typed, validated silo scenes (grains, container, walls, protocol, outputs).

``Scene`` objects are built identically from Python or YAML; see
docs/scenes.md for every key, its default and its unit.
"""

from .errors import SceneError
from .geometry import SiloLayout
from .io import dump_scene, load_scene, scene_from_dict, scene_to_dict, scene_to_yaml
from .model import (
    Container, Dump, Fill, Flow, Grains, Guards, Outputs, Protocol, Restart, Scene, Settle, Unjam, Walls,
)

__all__ = [
    "Container", "Dump", "Fill", "Flow", "Grains", "Guards", "Outputs", "Protocol", "Restart", "Unjam",
    "Scene", "SceneError", "Settle", "SiloLayout", "Walls", "dump_scene", "load_scene",
    "scene_from_dict", "scene_to_dict", "scene_to_yaml",
]
