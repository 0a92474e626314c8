"""Errors of the run-folder contract (all ValueError: the CLI reports them without a traceback)."""

from __future__ import annotations


class GeometryError(ValueError):
    """Silo geometry is missing, incomplete or inconsistent with the trajectory (units?).

    ``field``: the geometry field at fault, when one is (so the command line can name its flag).
    """

    def __init__(self, message: str, field: str | None = None):
        super().__init__(message)
        self.field = field


class SummaryError(ValueError):
    """A summary.json that is missing, not valid JSON, or not a silo-lmp run summary."""


class FolderInTheWay(ValueError):
    """A folder holds files that silo-lmp did not write (or that were edited since): nothing was touched."""


class ExitLogError(ValueError):
    """An exit log does not follow the ``# silo-lmp exit log v1`` format."""
