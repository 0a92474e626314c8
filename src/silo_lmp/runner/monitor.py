"""Follow a run from what LAMMPS reports: parse log.lammps as it grows, show progress, collect warnings.

Both engines write ``log.lammps`` (the in-process ``lammps`` module and the
``lmp`` / ``mpirun`` subprocess alike), so one ``LogFollower`` thread reads it
while LAMMPS runs and one ``LogParser`` turns its lines into events: thermo rows
(the deck's ``thermo_modify flush yes`` writes each row out at once) and the
deck's ``silo-lmp:`` lines (``silo_lmp.run_folder.log_lines``). Nothing is
computed twice: the display shows LAMMPS's own numbers, and the run summary
comes from the same parse (``RunMonitor.info``; ``parse_log`` for a whole log).

``RunMonitor`` drives one progress phase per stage of the deck:

* ``settle``: steps so far, KE per grain (thermo ``v_ke_grain``) against the rest
  threshold of the settle marker;
* ``flow``: steps of the flow's total (flow marker), exits so far (the recycler's
  cumulative count, thermo column ``f_<fix id>``), the running flux (exits per unit
  time over the last ``FLUX_WINDOW_FRACTION`` of the flow's steps; time in the
  scene's unit, r_c sqrt(m/epsilon) for disks), steps/s and ETA. A flow announced
  with 0 steps (the error-target runs of ``runner.blocks``, which run the flow after
  the deck in blocks) is one phase without a total, to the end of the run.

and keeps the warnings that matter for the end of the run (``warnings()``): the
pile not at rest, a guard close to firing, LAMMPS's own WARNING lines.
"""

from __future__ import annotations

import re
import threading
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from ..progress import Progress
from ..run_folder import log_lines as L
from ..run_folder.log_lines import MARK

#: the running flux is measured over this fraction of the flow's total steps (the latest ones)
FLUX_WINDOW_FRACTION = 0.1
#: warn when the closest pair came within this fraction above the overlap guard's distance
GUARD_NEAR_FRACTION = 0.1
#: warn when the KE per grain exceeded this fraction of the energy guard (10 m g H, deck.control);
#: a grain falling the whole box height has 1/10 of it, so half the guard is far outside normal flow
ENERGY_NEAR_FRACTION = 0.5
#: how often the follower looks for new text in the log (seconds of wall time)
POLL_S = 0.1

#: event kind -> the deck's log line (run_folder.log_lines: the deck prints exactly these)
MARKERS = {
    "settle_start": L.SETTLE_START, "settle_check": L.SETTLE_CHECK, "settled": L.SETTLED,
    "not_at_rest": L.NOT_AT_REST, "hole_opened": L.HOLE_OPENED, "flow_start": L.FLOW_START,
    "flow_done": L.FLOW_DONE, "jammed": L.JAMMED, "emptied": L.EMPTIED,
}
_HEADER_TOKEN = re.compile(r"^[A-Za-z_][\w\[\]]*$")
#: LAMMPS warnings the deck causes on purpose, not shown: the flow stage redefines thermo_style to
#: add the exit count and re-issues thermo_modify right after it (deck/control.thermo_output)
EXPECTED_WARNINGS = ("New thermo_style command, previous thermo_modify settings will be lost",)
_WARNING = re.compile(r"^WARNING:\s*(?P<text>.*?)\s*(?:\([^()]*\.(?:cpp|h):\d+\))?\s*$")


@dataclass(frozen=True)
class Thermo:
    """One thermo row: ``values`` by column name (as in the header: Step, Atoms, v_ke_grain, f_recycle)."""

    step: int
    values: dict


@dataclass(frozen=True)
class ProgressMarker:
    """A ``silo-lmp:`` line of the deck: ``kind`` (a key of MARKERS) and its numbers."""

    kind: str
    values: dict


@dataclass(frozen=True)
class LammpsWarning:
    text: str


class LogParser:
    """Incremental parser of a silo-lmp deck's LAMMPS output (log.lammps or the screen).

    ``feed(line)`` returns the events of that line (usually none or one). Thermo
    blocks are recognised by their header line (``Step ...``) and end at the
    first line that is not a row of as many numbers.
    """

    def __init__(self) -> None:
        self.columns: list[str] | None = None

    def feed(self, line: str) -> list:
        text = line.rstrip("\n")
        if text.startswith(MARK):
            self.columns = None
            for kind, log_line in MARKERS.items():
                m = log_line.regex.match(text)
                if m:
                    try:
                        return [ProgressMarker(kind, {k: _number(v) for k, v in m.groupdict().items()})]
                    except ValueError:   # a field that is not a number: not our line
                        return []
            return []
        tokens = text.split()
        if self.columns is not None:
            if len(tokens) == len(self.columns) and _is_int(tokens[0]):
                try:
                    values = {c: float(t) for c, t in zip(self.columns, tokens)}
                except ValueError:
                    values = None
                if values is not None:
                    return [Thermo(int(tokens[0]), values)]
            self.columns = None
        if len(tokens) > 1 and tokens[0] == "Step" and all(_HEADER_TOKEN.match(t) for t in tokens):
            self.columns = tokens
            return []
        m = _WARNING.match(text)
        if m:
            return [LammpsWarning(m.group("text"))]
        return []


def _is_int(s: str) -> bool:
    return s.isdigit() or (s[:1] in "+-" and s[1:].isdigit())


def _number(s: str):
    return int(s) if _is_int(s) else float(s)


@dataclass(frozen=True)
class GuardLimits:
    """Thresholds of the deck's halt guards (deck/control.py), in the scene's units.

    min_distance: ``guard_overlap`` halts when the closest pair is nearer (length);
    max_ke_grain: ``guard_energy`` halts when the KE per grain is above (epsilon).
    """

    min_distance: float
    max_ke_grain: float


@dataclass
class RunState:
    """What the log has said so far (steps are LAMMPS steps; energies in epsilon)."""

    step: int | None = None
    rest_ke: float | None = None
    ke_grain: float | None = None
    settled: bool | None = None
    settle_step: int | None = None
    rest_ke_per_grain: float | None = None
    hole_opened_step: int | None = None
    atoms: int | None = None
    flow_start: int | None = None
    flow_steps: int | None = None
    flow_done_step: int | None = None
    exits: int | None = None
    dmin_min: float | None = None
    ke_grain_max: float | None = None
    nan_in_thermo: bool = False
    lammps_warnings: dict = field(default_factory=dict)  # text -> count

    @property
    def final_step(self) -> int | None:
        """The last step a marker reported (end of the flow, else the hole opening)."""
        steps = [s for s in (self.flow_done_step, self.hole_opened_step) if s is not None]
        return max(steps) if steps else None

    def apply(self, ev) -> None:
        if isinstance(ev, Thermo):
            self.step = ev.step
            v = ev.values
            if any(x != x or x in (float("inf"), float("-inf")) for x in v.values()):
                self.nan_in_thermo = True
            if "v_ke_grain" in v:
                self.ke_grain = v["v_ke_grain"]
                self.ke_grain_max = v["v_ke_grain"] if self.ke_grain_max is None else max(self.ke_grain_max,
                                                                                          v["v_ke_grain"])
            if "v_dmin" in v:
                self.dmin_min = v["v_dmin"] if self.dmin_min is None else min(self.dmin_min, v["v_dmin"])
            exits = [x for c, x in v.items() if c.startswith("f_")]
            if exits and exits[0] == exits[0]:
                self.exits = int(exits[0])
        elif isinstance(ev, ProgressMarker):
            k, v = ev.kind, ev.values
            if k == "settle_start":
                self.rest_ke = v["rest"]
            elif k == "settle_check":
                self.step, self.ke_grain = v["step"], v["ke"]
            elif k == "settled":
                self.settled, self.settle_step, self.rest_ke_per_grain = True, v["step"], v["ke"]
                self.step, self.ke_grain = v["step"], v["ke"]
            elif k == "not_at_rest":
                self.settled, self.rest_ke_per_grain, self.rest_ke = False, v["ke"], v["rest"]
                self.ke_grain = v["ke"]
            elif k == "hole_opened":
                self.hole_opened_step, self.atoms = v["step"], v["atoms"]
            elif k == "flow_start":
                self.flow_start, self.flow_steps = v["step"], v["steps"]
            elif k == "flow_done":
                self.flow_done_step = v["step"]
        elif isinstance(ev, LammpsWarning) and ev.text not in EXPECTED_WARNINGS:
            self.lammps_warnings[ev.text] = self.lammps_warnings.get(ev.text, 0) + 1


@dataclass(frozen=True)
class LogInfo:
    """What the deck's ``silo-lmp:`` lines and the thermo output of a LAMMPS log say."""

    settled: bool | None = None          #: None: no settling check in the log
    settle_steps: int | None = None
    rest_ke_per_grain: float | None = None
    hole_opened_step: int | None = None
    atoms: int | None = None
    final_step: int | None = None
    nan_in_thermo: bool = False
    exits: int | None = None             #: the recycler's count in the last thermo row (None: no recycler)


def _info(state: RunState) -> LogInfo:
    return LogInfo(settled=state.settled, settle_steps=state.settle_step, rest_ke_per_grain=state.rest_ke_per_grain,
                   hole_opened_step=state.hole_opened_step, atoms=state.atoms, final_step=state.final_step,
                   nan_in_thermo=state.nan_in_thermo, exits=state.exits)


def parse_log(text: str) -> LogInfo:
    """Steps and checks of a whole log, with the parser of the live display."""
    parser, state = LogParser(), RunState()
    for line in text.splitlines():
        for ev in parser.feed(line):
            state.apply(ev)
    return _info(state)


class RunMonitor:
    """Turns log lines into ``RunState`` and progress phases (module docstring).

    ``dt``: time per step (for the running flux); ``limits``: the guards' thresholds (warnings).

    ``feed`` may be called from another thread than the one that created the monitor,
    but only from one thread at a time.
    """

    def __init__(self, progress: Progress, dt: float | None = None, limits: GuardLimits | None = None):
        self.progress = progress
        self.dt = dt
        self.limits = limits
        self.state = RunState()
        self._parser = LogParser()
        self._phase = None
        self._phase_kind: str | None = None
        self._flow_end: str | None = None   # "jammed" / "emptied": how the flow phase ends, if not plainly
        self._origin = 0
        self._samples: deque = deque()
        self._lock = threading.Lock()

    # -- input ---------------------------------------------------------------------------------
    def feed(self, line: str) -> None:
        with self._lock:
            for ev in self._parser.feed(line):
                self.state.apply(ev)
                self._show(ev)

    def close(self, failed: bool = False) -> None:
        """End the open phase (failed: the run stopped with an error)."""
        with self._lock:
            self._end_phase(failed=failed)

    def info(self) -> LogInfo:
        """What the log said so far, as ``parse_log`` gives it."""
        with self._lock:
            return _info(self.state)

    # -- display -------------------------------------------------------------------------------
    def _show(self, ev) -> None:
        st = self.state
        if isinstance(ev, ProgressMarker):
            if ev.kind == "settle_start":
                self._start("settle", None)
            elif ev.kind in ("settled", "not_at_rest"):
                if self._phase_kind == "settle":
                    self._phase.update(st.step - self._origin if st.step is not None else self._phase.n,
                                       **self._settle_fields())
                self._end_phase(verdict="at rest" if ev.kind == "settled" else "NOT at rest")
            elif ev.kind == "flow_start":
                # a flow of 0 steps: the flow is run after the deck, in blocks of unknown number
                # (runner.blocks, an error target): one phase without a total until the run ends
                self._start("flow", st.flow_steps or None, origin=st.flow_start)
            elif ev.kind in ("jammed", "emptied"):
                self._flow_end = ev.kind
            elif ev.kind == "flow_done" and self._phase_kind == "flow" and self._phase.total:
                self._phase.update(st.flow_done_step - self._origin, **self._flow_fields())
                self._end_phase()
            return
        if not isinstance(ev, Thermo):
            return
        if self._phase_kind is None and st.settled is None:
            self._start("settle", None, origin=ev.step)   # a deck without the settle marker
        if self._phase_kind == "settle":
            self._phase.update(ev.step - self._origin, **self._settle_fields())
        elif self._phase_kind == "flow":
            self._samples.append((ev.step, st.exits))
            self._phase.update(ev.step - self._origin, **self._flow_fields())

    def _start(self, kind: str, total: int | None, origin: int | None = None) -> None:
        self._end_phase()
        self._phase_kind = kind
        self._origin = origin if origin is not None else (self.state.step or 0)
        self._samples.clear()
        self._phase = self.progress.phase(kind, total=total, unit="step")

    def _end_phase(self, failed: bool = False, verdict: str | None = None) -> None:
        if self._phase is None:
            return
        ended = self._flow_end if self._phase_kind == "flow" else None
        self._phase.close(failed=failed, ended=ended, **({"": verdict} if verdict else {}))
        self._phase, self._phase_kind = None, None

    def _settle_fields(self) -> dict:
        st = self.state
        if st.ke_grain is None:
            return {}
        rest = f" (rest < {st.rest_ke:.3g})" if st.rest_ke is not None else ""
        return {"KE/grain": f"{st.ke_grain:.3g}{rest}"}

    def running_flux(self) -> float | None:
        """Exits per unit time over the latest FLUX_WINDOW_FRACTION of the flow (None if unknown)."""
        st = self.state
        s = [(step, n) for step, n in self._samples if n is not None]
        if len(s) < 2 or self.dt is None:
            return None
        last_step, last_n = s[-1]
        first_step, first_n = s[0]
        window = FLUX_WINDOW_FRACTION * (st.flow_steps or (last_step - self._origin))
        for step, n in s:
            if step >= last_step - window:
                first_step, first_n = step, n
                break
        if last_step <= first_step:
            first_step, first_n = s[0]
        if last_step <= first_step:
            return None
        return (last_n - first_n) / ((last_step - first_step) * self.dt)

    def _flow_fields(self) -> dict:
        st = self.state
        out: dict = {}
        if st.exits is not None:
            out["exits"] = st.exits
            flux = self.running_flux()
            if flux is not None:
                out["flux"] = f"{flux:.3g}/t"
        return out

    # -- end of run ----------------------------------------------------------------------------
    def warnings(self) -> list[str]:
        """Warnings that matter, one sentence each (for the end of the run and summary.json)."""
        st, out = self.state, []
        if st.settled is False:
            out.append(f"the pile was NOT at rest when the hole opened (KE/grain {st.rest_ke_per_grain:.3g} >= "
                       f"{st.rest_ke:.3g}; settle_strict = 0): the flow started from a moving pile")
        lim = self.limits
        if lim is not None and st.dmin_min is not None and st.dmin_min < (1 + GUARD_NEAR_FRACTION) * lim.min_distance:
            out.append(f"the closest pair came to {st.dmin_min:.4g}, within {GUARD_NEAR_FRACTION:.0%} of the "
                       f"overlap guard ({lim.min_distance:.4g}): the time step or the contact stiffness is "
                       "close to what the guard allows")
        if lim is not None and st.ke_grain_max is not None and st.ke_grain_max > ENERGY_NEAR_FRACTION * lim.max_ke_grain:
            out.append(f"the kinetic energy per grain reached {st.ke_grain_max:.4g}, more than "
                       f"{ENERGY_NEAR_FRACTION:.0%} of the energy guard ({lim.max_ke_grain:.4g}): the "
                       "integration is close to unstable")
        for text, count in st.lammps_warnings.items():
            out.append(f"LAMMPS: {text}" + (f" ({count} times)" if count > 1 else ""))
        return out


class LogFollower:
    """Reads a text file as another process or thread appends to it; passes each complete line on.

    ``start()`` begins (the file may not exist yet); ``stop()`` reads what is left (the
    writer has finished: closed file or ended process) and returns once every line has been
    passed to ``sink``. An exception raised by ``sink`` stops the following and is re-raised
    by ``stop()``.
    """

    def __init__(self, path: str | Path, sink, poll_s: float = POLL_S):
        self.path = Path(path)
        self.sink = sink
        self.poll_s = poll_s
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"follow {self.path.name}", daemon=True)
        self._error: BaseException | None = None

    def start(self) -> "LogFollower":
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stop.set()
        self._thread.join()
        if self._error is not None:
            raise self._error

    def _run(self) -> None:
        f = None
        pending = ""
        try:
            while True:
                stopping = self._stop.is_set()   # read before the last look: nothing is missed
                if f is None and self.path.exists():
                    f = open(self.path, encoding="utf-8", errors="replace", newline="")
                if f is not None:
                    chunk = f.read()
                    if chunk:
                        pending += chunk
                        *lines, pending = pending.split("\n")
                        for line in lines:
                            self.sink(line)
                        continue
                if stopping:
                    if pending:
                        self.sink(pending)
                    return
                self._stop.wait(self.poll_s)
        except BaseException as exc:  # noqa: BLE001 - handed to stop()
            self._error = exc
        finally:
            if f is not None:
                f.close()
