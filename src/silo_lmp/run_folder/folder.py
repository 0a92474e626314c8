"""``RunFolder``: one run folder on disk, read through the contract (docs/CONTRACTS.md)."""

from __future__ import annotations

import os
from functools import cached_property
from pathlib import Path

from . import files as F
from .errors import SummaryError
from .geometry import RunGeometry
from .ownership import Marker, read_marker
from .summary import RunSummary


class RunFolder:
    """A run folder written by ``silo-lmp run`` (or about to be).

    Paths: ``scene_file``, ``summary_file``, ``log_file``, ``exit_log``, ``deck_dir``,
    ``deck_file``, ``dump_file`` (the scene's ``outputs.dump.file``), ``wall_forces_file``,
    ``analysis_dir``. Content: ``summary`` (the typed ``RunSummary``), ``geometry``
    (its ``RunGeometry``), ``scene_dict`` (the normalised scene the summary records; the scene
    layer builds a ``Scene`` of it),
    ``marker`` (what silo-lmp wrote there). ``is_complete``: the run finished and wrote
    its summary. Reading is lazy and cached; make a new object after a new run.
    """

    def __init__(self, path: str | os.PathLike):
        self.path = Path(path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    def __fspath__(self) -> str:
        return str(self.path)

    def __eq__(self, other) -> bool:
        return isinstance(other, RunFolder) and self.path.resolve() == other.path.resolve()

    def __hash__(self) -> int:
        return hash(self.path.resolve())

    @property
    def name(self) -> str:
        return self.path.name

    # -- paths -------------------------------------------------------------------------------
    @property
    def scene_file(self) -> Path:
        return self.path / F.SCENE_FILE

    @property
    def summary_file(self) -> Path:
        return self.path / F.SUMMARY_FILE

    @property
    def log_file(self) -> Path:
        return self.path / F.LOG_FILE

    @property
    def exit_log(self) -> Path:
        return self.path / F.EXIT_LOG

    @property
    def deck_dir(self) -> Path:
        return self.path / F.DECK_DIR

    @property
    def deck_file(self) -> Path:
        return self.deck_dir / F.DECK_FILE

    @property
    def wall_forces_file(self) -> Path:
        return self.path / F.WALL_FORCES_FILE

    @property
    def contacts_file(self) -> Path:
        return self.path / F.CONTACTS_FILE

    @property
    def analysis_dir(self) -> Path:
        return self.path / F.ANALYSIS_DIR

    @property
    def dump_file(self) -> Path | None:
        """The grain dump the scene asked for (None if it asked for none), from the summary's scene,
        else the default name."""
        if self.summary_file.is_file():
            name = self.summary.dump_file_name
            return self.path / name if name else None
        return self.path / F.DUMP_FILE

    # -- content -----------------------------------------------------------------------------
    @property
    def marker(self) -> Marker | None:
        return read_marker(self.path)

    @property
    def is_run_folder(self) -> bool:
        """Whether silo-lmp's marker says this is a run folder."""
        m = self.marker
        return m is not None and m.kind == "run"

    @property
    def has_summary(self) -> bool:
        """Whether the folder holds a summary.json (readable or not: ``summary`` says)."""
        return self.summary_file.is_file()

    @property
    def is_complete(self) -> bool:
        """The run finished: a readable summary.json that the marker lists."""
        m = self.marker
        if m is None or m.kind != "run" or F.SUMMARY_FILE not in m.files or not self.summary_file.is_file():
            return False
        try:
            self.summary
        except SummaryError:
            return False
        return True

    @cached_property
    def summary(self) -> RunSummary:
        """The typed run summary (SummaryError naming the file if absent or invalid)."""
        return RunSummary.read(self.summary_file)

    @property
    def geometry(self) -> RunGeometry:
        return self.summary.geometry

    @property
    def scene_dict(self) -> dict:
        """The normalised scene as the summary records it (``scene_to_dict``); build a ``Scene`` with
        ``silo_lmp.scene.scene_from_dict`` (the scene layer's job, not the contract's)."""
        return self.summary.scene


def is_run_folder(path: str | os.PathLike) -> bool:
    """Whether ``path`` is a folder with a run summary (ours: marker; older runs: summary.json only)."""
    p = Path(path)
    return p.is_dir() and (RunFolder(p).is_run_folder or (p / F.SUMMARY_FILE).is_file())
