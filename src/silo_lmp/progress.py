"""Progress displays for long work: a live bar on a terminal, a few plain lines elsewhere.

One display per phase of work (settling a pile, the flow, reading a dump, a
campaign of runs). The same code drives all of them, so ``silo-lmp run``,
``silo-lmp analyze`` and campaigns look alike. Bars are drawn by tqdm (already
a dependency of MDAnalysis; imported only when a bar is shown).

Modes (``Progress(mode=...)``)
    ``"bar"``    a tqdm bar per phase, redrawn in place; it stays on screen when the
                 phase ends, with its final numbers
    ``"plain"``  text lines, no control characters (CI logs, files, ``--quiet``): a
                 line at 25, 50 and 75 % of a phase with a known total, one at least
                 every ``HEARTBEAT_S`` of wall time otherwise, and one at its end
    ``"off"``    nothing (e.g. ``--verbose``, where LAMMPS's own output is the progress)
    ``"auto"``   ``"bar"`` if the stream is a terminal, else ``"plain"``

Usage::

    from silo_lmp.progress import Progress

    prog = Progress("auto")                      # writes to sys.stderr
    with prog.phase("flow", total=20000, unit="step") as ph:
        for step in ...:
            ph.update(step, exits=120, flux="35.2/t")   # absolute position + fields
    prog.note("something worth a line")          # printed above any live bar

    camp = prog.campaign(total=12)               # done / running / failed / left, ETA
    camp.started("D6")
    run_progress = camp.child("D6")              # a Progress for that run's own phases
    camp.finished("D6")                          # or camp.failed("D8", "guard fired")
    camp.close()

``Phase.update(n, **fields)`` takes the absolute position (steps done, frames
read); fields are shown after the bar as ``name value`` pairs in the order
given (values are printed as given: format them). ``Phase.restart(total)``
starts another pass over the same work (an analysis reading a dump again): the
bar starts from zero, the final line counts all passes. ``Phase.close(**fields)``
ends a phase; leaving the ``with`` block does it, and says "failed" when an
exception leaves it. Positions and totals are counts of ``unit``; rates are
per second of wall time; ETA is (total - n) / rate of the current pass.

The campaign view's ETA is the wall time so far times the runs not yet ended
over the runs ended (the rate at which runs have ended so far), so it holds for
sequential and parallel campaigns alike; a caller that knows better (steps left
over the measured steps/s) gives its own with ``set_eta(seconds)``.
"""

from __future__ import annotations

import sys
import time
from typing import IO

MODES = ("auto", "bar", "plain", "off")
#: plain mode: report at these fractions of a known total (besides the end)
PLAIN_FRACTIONS = (0.25, 0.5, 0.75)
#: plain mode: longest silence (seconds of wall time) before a line is printed anyway
HEARTBEAT_S = 60.0
#: bar mode: shortest interval between redraws (seconds); tqdm's own throttle
BAR_MIN_INTERVAL_S = 0.2


def resolve_mode(mode: str, stream: IO | None = None) -> str:
    """``mode`` with "auto" replaced by "bar" (``stream`` is a terminal) or "plain"."""
    if mode not in MODES:
        raise ValueError(f"progress mode must be one of {', '.join(MODES)}, got {mode!r}")
    if mode != "auto":
        return mode
    stream = sys.stderr if stream is None else stream
    try:
        return "bar" if stream.isatty() else "plain"
    except (AttributeError, ValueError):  # closed or file-like objects without isatty
        return "plain"


def format_duration(seconds: float) -> str:
    """``1:02:03``, ``2:03`` or ``4.2 s`` (wall time)."""
    if seconds != seconds or seconds in (float("inf"), float("-inf")):
        return "?"
    if seconds < 60:
        return f"{seconds:.1f} s"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


def format_rate(rate: float) -> str:
    """``12,345``, ``12.3`` or ``0.0123`` (a rate per second)."""
    return f"{rate:,.0f}" if rate >= 100 else f"{rate:.3g}"


def _fields_text(fields: dict) -> str:
    """``name value, ...`` (underscores in names shown as spaces; an empty name shows the value alone)."""
    return ", ".join(f"{k.replace('_', ' ')} {v}" if k else str(v) for k, v in fields.items() if v is not None)


class Phase:
    """One phase on a ``Progress`` display (made by ``Progress.phase``)."""

    def __init__(self, progress: "Progress", name: str, total: int | None, unit: str):
        self._p = progress
        self.name = name
        self.total = total
        self.unit = unit
        self.n = 0
        self.passes = 1
        self.fields: dict = {}
        self._earlier = 0          # units done in earlier passes
        self._t0 = time.monotonic()
        self._pass_t0 = self._t0
        self._last_line = self._t0
        self._next_fraction = 0
        self._closed = False
        self._bar = None
        if progress.mode == "bar":
            from tqdm import tqdm

            # unit " steps": tqdm then prints "7000 steps [00:01, 6000.00 steps/s]"
            self._bar = tqdm(total=total, desc=progress.prefix + name, unit=f" {unit}s", file=progress.stream,
                             dynamic_ncols=True, leave=True, mininterval=BAR_MIN_INTERVAL_S,
                             position=progress.level or None)

    # -- reporting ---------------------------------------------------------------------------
    @property
    def elapsed(self) -> float:
        """Wall time since the phase started, seconds."""
        return time.monotonic() - self._t0

    @property
    def done(self) -> int:
        """Units done in all passes so far."""
        return self._earlier + self.n

    @property
    def rate(self) -> float | None:
        """Units per second of wall time over all passes so far (None before any progress)."""
        el = self.elapsed
        return self.done / el if self.done > 0 and el > 0 else None

    def _pass_rate(self) -> float | None:
        el = time.monotonic() - self._pass_t0
        return self.n / el if self.n > 0 and el > 0 else None

    def restart(self, total: int | None = None) -> None:
        """Start another pass of ``total`` units (position back to 0)."""
        if self._closed:
            return
        self._earlier += self.n
        self.n = 0
        self.passes += 1
        self.total = total
        self._pass_t0 = time.monotonic()
        self.fields["pass"] = self.passes
        if self._bar is not None:
            self._bar.reset(total=total)
            self._bar.set_postfix_str(_fields_text(self.fields), refresh=True)

    def set_total(self, total: int | None) -> None:
        self.total = total
        if self._bar is not None:
            self._bar.total = total
            self._bar.refresh()

    def update(self, n: int, **fields) -> None:
        """Move to absolute position ``n`` and show ``fields`` (kept until replaced)."""
        if self._closed:
            return
        self.fields.update(fields)
        n = max(int(n), 0)
        if self._bar is not None:
            self._bar.set_postfix_str(_fields_text(self.fields), refresh=False)
            self._bar.update(n - self._bar.n)
            self.n = n
            return
        self.n = n
        if self._p.mode != "plain":
            return
        now = time.monotonic()
        due = False
        if self.total:
            while self._next_fraction < len(PLAIN_FRACTIONS) and n >= PLAIN_FRACTIONS[self._next_fraction] * self.total:
                self._next_fraction += 1
                due = True
            due = due and n < self.total  # the end has its own line
        if now - self._last_line >= HEARTBEAT_S:
            due = True
        if due:
            self._line(self._status())
            self._last_line = now

    def pass_callback(self):
        """A ``callback(done, total)`` for work reported pass by pass (``GrainTrajectory.iter_frames``
        with ``progress=callback``): the first call sets the total, and a ``done`` that falls back
        starts a new pass (``restart``)."""
        def callback(done: int, total: int) -> None:
            if self.n > 0 and done <= self.n:
                self.restart(total)
            elif self.total != total and self.n == 0:
                self.set_total(total)
            self.update(done)

        return callback

    def close(self, failed: bool = False, ended: str | None = None, **fields) -> None:
        """End the phase (idempotent); ``ended``: how it ended when not plainly "done" (e.g. "jammed");
        ``fields`` update the final line."""
        if self._closed:
            return
        self.fields.update(fields)
        self._closed = True
        word = "failed" if failed else (ended or "done")
        if self._bar is not None:
            tail = f", {word.upper()}" if word != "done" else ""
            self._bar.set_postfix_str(_fields_text(self.fields) + tail, refresh=False)
            self._bar.close()
        elif self._p.mode == "plain":
            self._line(f"{word}, {self._status(final=True)}")

    def __enter__(self) -> "Phase":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close(failed=exc_type is not None)

    # -- plain text --------------------------------------------------------------------------
    def _status(self, final: bool = False) -> str:
        fields = dict(self.fields)
        if final and self.passes > 1:
            fields.pop("pass", None)
            pos = f"{self.done} {self.unit}s in {self.passes} passes"
        elif self.total:
            pos = f"{self.n}/{self.total} {self.unit}s"
            if not final:
                pos = f"{100 * self.n / self.total:.0f}% ({pos})"
        else:
            pos = f"{self.n} {self.unit}s"
        parts = [pos]
        if fields:
            parts.append(_fields_text(fields))
        rate = self.rate
        timing = format_duration(self.elapsed)
        if rate:
            timing += f", {format_rate(rate)} {self.unit}s/s"
            pass_rate = self._pass_rate()
            if self.total and not final and self.n < self.total and pass_rate:
                timing += f", ETA {format_duration((self.total - self.n) / pass_rate)}"
        return f"{', '.join(parts)} ({timing})"

    def _line(self, text: str) -> None:
        self._p.write(f"{self._p.prefix}{self.name}: {text}")


class Progress:
    """A progress display on ``stream`` (default sys.stderr); see the module docstring.

    ``prefix`` is put before every phase name (e.g. a run's name inside a campaign);
    ``level`` is the nesting depth (bars of a child display are drawn below the parent's).
    """

    def __init__(self, mode: str = "auto", stream: IO | None = None, prefix: str = "", level: int = 0):
        self.stream = sys.stderr if stream is None else stream
        self.mode = resolve_mode(mode, self.stream)
        self.prefix = prefix
        self.level = level

    @property
    def enabled(self) -> bool:
        return self.mode != "off"

    def phase(self, name: str, total: int | None = None, unit: str = "step") -> Phase:
        """Start a phase; ``total`` None when its length is not known in advance."""
        return Phase(self, name, total, unit)

    def write(self, text: str) -> None:
        """Print a line (above any live bar); nothing in mode "off"."""
        if self.mode == "off":
            return
        if self.mode == "bar":
            from tqdm import tqdm

            tqdm.write(text, file=self.stream)
        else:
            print(text, file=self.stream, flush=True)

    note = write

    def child(self, prefix: str) -> "Progress":
        """A display for sub-work (one run of a campaign), same stream and mode, one level deeper."""
        return Progress(self.mode, self.stream, prefix=f"{self.prefix}{prefix} ", level=self.level + 1)

    def campaign(self, total: int, name: str = "campaign") -> "CampaignProgress":
        return CampaignProgress(self, total, name)


def as_progress(progress: "Progress | str | None", stream: IO | None = None) -> Progress:
    """A ``Progress`` from a mode name (None means "off"), or ``progress`` itself."""
    if isinstance(progress, Progress):
        return progress
    return Progress("off" if progress is None else progress, stream)


class CampaignProgress:
    """Done / running / failed / left of a set of runs, with an ETA (module docstring).

    Counts runs, not steps; in plain mode prints a line whenever a run ends.
    """

    def __init__(self, progress: Progress, total: int, name: str = "campaign"):
        self._p = progress
        self.total = int(total)
        self.running: list[str] = []
        self.done: list[str] = []
        self.failures: dict[str, str] = {}
        self._t0 = time.monotonic()
        self._eta: float | None = None
        self._phase = progress.phase(name, total=self.total, unit="run")
        self._show()

    @property
    def left(self) -> int:
        return self.total - len(self.done) - len(self.failures) - len(self.running)

    def set_eta(self, seconds: float | None) -> None:
        """Use the caller's estimate (seconds of wall time left; None: back to the runs' rate)."""
        self._eta = seconds
        self._show()

    def eta(self) -> float | None:
        """Seconds of wall time until all runs have ended (None before the first one ends)."""
        if self._eta is not None:
            return self._eta
        finished = len(self.done) + len(self.failures)
        if finished == 0:
            return None
        return (time.monotonic() - self._t0) * (self.total - finished) / finished

    def started(self, name: str) -> None:
        self.running.append(name)
        self._show()

    def finished(self, name: str) -> None:
        self._end(name)
        self.done.append(name)
        self._show(ended=f"{name} done")

    def failed(self, name: str, reason: str = "") -> None:
        self._end(name)
        self.failures[name] = reason
        self._show(ended=f"{name} FAILED" + (f": {reason}" if reason else ""))

    def child(self, name: str) -> Progress:
        """The display to pass to the run ``name`` (e.g. ``run_scene(..., progress=camp.child(name))``)."""
        return self._p.child(name)

    def close(self) -> None:
        self._phase.fields.update(self._fields())
        self._phase.n = len(self.done) + len(self.failures)
        self._phase.close(failed=bool(self.failures))

    def __enter__(self) -> "CampaignProgress":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        self.close()

    def _end(self, name: str) -> None:
        if name in self.running:
            self.running.remove(name)

    def _fields(self) -> dict:
        eta = self.eta()
        return {"done": len(self.done), "running": len(self.running), "failed": len(self.failures),
                "left": self.left, "ETA": format_duration(eta) if eta is not None and self.left + len(self.running)
                else None}

    def _show(self, ended: str | None = None) -> None:
        n = len(self.done) + len(self.failures)
        fields = self._fields()
        if self._p.mode == "plain":
            self._phase.n = n
            if ended is not None:
                self._p.write(f"{self._p.prefix}{self._phase.name}: {ended}; {_fields_text(fields)}")
            return
        self._phase.update(n, **fields)
