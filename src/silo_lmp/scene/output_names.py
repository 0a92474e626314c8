"""Output file names a scene may give (``outputs.dump.file``, ``outputs.restart.file``).

They are written into the run folder (or the deck folder, for ``lmp -in``), so each
must be a plain file name: no folder part, not absolute, not ``.``/``..``, no spaces;
they may not collide with each other, with the wall-force dump, or with the run
folder's own files (``silo_lmp.run_folder.files.RESERVED_NAMES``).
"""

from __future__ import annotations

import fnmatch

from ..run_folder import files as F
from .errors import SceneError


def _plain(key: str, name) -> None:
    if not isinstance(name, str) or not name:
        raise SceneError(key, name, "a file name")
    if any(ch.isspace() for ch in name):
        raise SceneError(key, name, "a file name without spaces")
    if "/" in name or "\\" in name or name in (".", "..") or name.startswith("~"):
        raise SceneError(key, name, "a plain file name in the run folder (no folder part, not absolute, "
                                    "not '.' or '..')")


def _clash(a: str, b: str) -> bool:
    """Whether two names (the second may be a restart pattern with '*') can name the same file."""
    return a == b or fnmatch.fnmatchcase(a, b) or fnmatch.fnmatchcase(b, a)


def check_output_names(outputs) -> None:
    """Raise SceneError naming the key if an output name is not a plain, unique file name."""
    names: list[tuple[str, str]] = []
    if outputs.dump is not None:
        names.append(("outputs.dump.file", outputs.dump.file))
    if outputs.restart is not None:
        names.append(("outputs.restart.file", outputs.restart.file))
    for key, name in names:
        _plain(key, name)
        for reserved in F.RESERVED_NAMES + (F.DECK_FILE, F.DATA_FILE, F.MOLECULE_FILE):
            if _clash(name, reserved):
                raise SceneError(key, name, f"a name other than {reserved!r} (silo-lmp writes that file)")
        if outputs.wall_forces and _clash(name, F.WALL_FORCES_FILE):
            raise SceneError(key, name, f"a name other than {F.WALL_FORCES_FILE!r} (the wall-force dump, "
                                        "outputs.wall_forces)")
        if outputs.contacts and _clash(name, F.CONTACTS_FILE):
            raise SceneError(key, name, f"a name other than {F.CONTACTS_FILE!r} (the contact dump, "
                                        "outputs.contacts)")
    if len(names) == 2 and _clash(names[0][1], names[1][1]):
        raise SceneError(names[1][0], names[1][1], f"a name other than outputs.dump.file = {names[0][1]!r}")
