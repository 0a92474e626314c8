"""Exceptions raised by the analysis package.

All derive from ValueError so the ``silo-lmp`` CLI reports them as clean
errors; each message names the file (and frame) and what was expected.
"""

from __future__ import annotations

from ..run_folder.errors import ExitLogError, GeometryError  # noqa: F401  errors of the run-folder contract


class DumpFormatError(ValueError):
    """A dump file is malformed: truncated or corrupt frame, changing atom count, bad header."""


class MissingColumnError(DumpFormatError):
    """A per-atom column needed by an analysis is not in the dump."""


class OptionError(ValueError):
    """An analysis option is out of range (``RunOptions`` / ``silo-lmp analyze`` flags)."""


class RunTooShortError(ValueError):
    """The measured span is too short for the requested statistics (recorded, not fatal, per run)."""
