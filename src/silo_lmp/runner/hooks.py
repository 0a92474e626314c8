"""Optional additions to a run, for callers that need more than the scene's deck.

``run_scene(..., hooks=RunHooks(...))``:

* ``prepared(deck_dir)``: called after the deck is written, before LAMMPS starts (e.g. to
  start from a settled pile: ``silo_lmp.runner.settle_once``);
* ``commands``: LAMMPS commands run after the deck, by either engine (the ``lmp`` engine
  runs a two-line wrapper input, ``RUN_INPUT``, that includes the deck first);
* ``after_deck(lmp)``: called with the in-process LAMMPS instance once the deck (and
  ``commands``) ran; may run more and returns extra summary entries or None (in-process
  engine only: e.g. the error-target flow, ``silo_lmp.runner.blocks``);
* ``summary``: fixed entries added to summary.json (``RunSummary.extra``);
* ``writes``: names of the files the hooks write at the top of the run folder (declared to
  the folder's ownership rules like the run's own outputs);
* ``resume_check(out, checkpoint)``: set when ``after_deck`` can continue a resumed flow
  (``run_scene(..., resume=True)`` runs the resume deck, then ``after_deck``): called before
  anything is cut, raises ``runner.resume.ResumeError`` if the folder cannot be continued by
  these hooks (e.g. an error target other than the killed run's).

The deck itself is never changed: a plain ``lmp -in in.silo`` still runs the scene.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path

#: wrapper input of the lmp engine when hooks add commands (in the run folder)
RUN_INPUT = "in.run"


@dataclass(frozen=True)
class RunHooks:
    prepared: Callable[[Path], None] | None = None
    commands: Sequence[str] = ()
    after_deck: Callable[[object], dict | None] | None = None
    summary: dict | None = None
    writes: tuple = ()
    resume_check: Callable[[Path, object], None] | None = None

    def merged(self, other: "RunHooks") -> "RunHooks":
        """Both sets of hooks (at most one ``prepared`` and one ``after_deck``)."""
        for k in ("prepared", "after_deck", "resume_check"):
            if getattr(self, k) is not None and getattr(other, k) is not None:
                raise ValueError(f"two {k} hooks cannot be combined")
        return RunHooks(self.prepared or other.prepared, tuple(self.commands) + tuple(other.commands),
                        self.after_deck or other.after_deck, {**(self.summary or {}), **(other.summary or {})},
                        tuple(self.writes) + tuple(other.writes), self.resume_check or other.resume_check)
