"""The ``silo-lmp:`` lines a deck prints into the LAMMPS log, defined once.

The deck renders each line with LAMMPS expressions in its fields
(``SETTLED.deck(step="$(step)", ke="$(v_ke_grain:%.6e)")``); the runner finds the
printed lines with a regular expression built from the same template
(``SETTLED.find(log_text)`` -> ``{"step": "1200", "ke": "3.1e-06"}``).
"""

from __future__ import annotations

import re
import string
from dataclasses import dataclass
from functools import cached_property

#: every line printed by a silo-lmp deck starts with this
MARK = "silo-lmp:"
#: what a field matches in the printed log: integers for steps and atom counts, else any token
FIELD_PATTERNS = {"step": r"\d+", "atoms": r"\d+", "steps": r"\d+", "chunk": r"\d+", "chunks": r"\d+",
                  "kick": r"\d+", "grains": r"\d+", "exits": r"\d+", "kicks": r"\d+", "start": r"\d+",
                  "jam": r"\d+"}
ANY_TOKEN = r"\S+"


@dataclass(frozen=True)
class LogLine:
    """One marker line: ``MARK`` + a template with ``{field}`` placeholders."""

    template: str

    @property
    def fields(self) -> tuple[str, ...]:
        return tuple(f for _, f, _, _ in string.Formatter().parse(self.template) if f)

    def deck(self, **values) -> str:
        """The line as the deck prints it (values: LAMMPS expressions or literals)."""
        return f"{MARK} {self.template.format(**values)}"

    @cached_property
    def regex(self) -> re.Pattern:
        parts = [f"^{re.escape(MARK)} "]
        for literal, name, _, _ in string.Formatter().parse(self.template):
            parts.append(re.escape(literal))
            if name:
                parts.append(f"(?P<{name}>{FIELD_PATTERNS.get(name, ANY_TOKEN)})")
        return re.compile("".join(parts), re.M)

    def find(self, text: str) -> dict | None:
        """Fields of the first such line in ``text`` (strings), or None."""
        m = self.regex.search(text)
        return m.groupdict() if m else None

    def find_all(self, text: str) -> list[dict]:
        return [m.groupdict() for m in self.regex.finditer(text)]


#: before settling: the rest threshold (KE per grain, epsilon), the chunk length and the most chunks
SETTLE_START = LogLine("settling until KE/grain < {rest}, checked every {chunk} steps, at most {chunks} times")
SETTLE_CHECK = LogLine("settle step {step} KE/grain {ke}")
SETTLED = LogLine("settled at step {step} KE/grain {ke}")
NOT_AT_REST = LogLine("NOT at rest after settling: KE/grain {ke} >= {rest}")
HOLE_OPENED = LogLine("hole opened at step {step} with {atoms} atoms")
#: before the flow run: its length (steps) and first step (the progress display's total and origin)
FLOW_START = LogLine("flow of {steps} steps from step {step}")
FLOW_DONE = LogLine("flow done at step {step}")
#: a flow that stopped: no grain exited for a whole jam window (deck/flow.py)
JAMMED = LogLine("jammed at step {step}: no exit in the last {steps} steps ({exits} exits in all)")
#: a jam restarted by a kick (protocol.flow.unjam, deck/flow.py): kick number, step, window, exits so far and
#: how many grains were kicked
UNJAM_KICK = LogLine("kick {kick} at step {step} after no exit in {steps} steps ({exits} exits in all) to "
                     "{grains} grains near the hole")
#: a single pass after which every grain has exited (deck/flow.py)
EMPTIED = LogLine("silo empty at step {step}: all {n} grains have exited")
#: a checkpoint of the flow (protocol.flow.restart_every, deck/checkpoint.py), printed after write_restart
#: closed the file, into the log and appended to checkpoints.txt: the restart file, its step, the flow's length
#: and chunk length (the deck knobs flow_steps, jam_steps), its first step, the flow chunks done, the chunks
#: between checkpoints, the recycler's exit count, the unjam kicks so far and the run's wall time up to the
#: checkpoint (s; LAMMPS's timer, summed over the parts of a resumed run)
CHECKPOINT = LogLine("checkpoint {file} at step {step}: flow of {steps} steps from step {start} in chunks of "
                     "{jam} steps, chunk {chunk} done (a checkpoint every {chunks} chunks), {exits} exits, "
                     "{kicks} jams restarted, {wall} s of wall time")
#: the first line a resumed flow prints (deck/resume.py): where it continues from and the wall time of the
#: parts before (s, up to that checkpoint)
RESUMED = LogLine("resumed at step {step} from {file}: flow chunk {chunk} done, {exits} exits, "
                  "{wall} s of wall time before")
#: an error-target flow (runner/blocks.py): its start (the budget and the run's wall time then, s) and each check of the
#: target (flow steps, blocks, flux per time unit, relative error, effective samples, reliable, run's wall time)
BUDGET_START = LogLine("error-target flow from step {step}: target {target}, blocks of {block} steps after "
                       "{transient} steps, checked from {min} blocks, at most {max} steps; {wall} s of wall time before")
BUDGET_CHECK = LogLine("error-target check at step {step}: flow of {steps} steps, {blocks} blocks, flux {flux}, "
                       "relative error {rel}, {neff} effective samples, reliable {reliable}, {wall} s of wall time")
