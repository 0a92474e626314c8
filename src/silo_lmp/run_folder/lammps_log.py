"""LAMMPS's own report at the end of each ``run`` in a log (log.lammps): loop time, timer breakdown,
neighbour-list builds; and their sums per phase of a silo-lmp run (fill, settle, flow).

After each ``run`` LAMMPS prints (``Finish::end``, "full" form)::

    Loop time of 1.2345 on 2 procs for 1000 steps with 3476 atoms

    Performance: ...
    99.6% CPU use with 2 MPI tasks x 1 OpenMP threads

    MPI task timing breakdown:
    Section |  min time  |  avg time  |  max time  |%varavg| %total
    ---------------------------------------------------------------
    Pair    | 0.81       | 0.83       | 0.85       |   1.0 | 67.21
    ...
    Other   |            | 0.0123     |            |       |  1.00
    ...
    Total # of neighbors = 9580
    Neighbor list builds = 12
    Dangerous builds = 0            (or "Dangerous builds not checked")

A ``run ... post no`` prints the first line only; a ``run N every M ... post no`` (the deck's
recycler runs, deck/recycle.py) prints it for every M-step segment and the full form for the
last one only, so a flow's breakdown is that of the last segment of each of its chunks: a sample
of the flow's steps (``PhaseTiming.breakdown_steps``), while its loop time counts every segment. Times are wall-clock seconds of the run
loop (MPI_Wtime, setup excluded), averaged over the ranks ("avg time"); %total = avg / loop time.
LAMMPS resets its timers and the build counts at the start of every run (or segment) and does
not count the build of the run's setup: a run's numbers are its own, so runs add up.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

from . import log_lines as L

_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)
_CPU = re.compile(r"^(\S+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads", re.M)
_BREAKDOWN = re.compile(r"^MPI task timing breakdown:", re.M)
_SECTION = re.compile(r"^(\w+)\s*\|(.*)$", re.M)
_NEIGHBORS = re.compile(r"^Total # of neighbors = (\d+)", re.M)
_BUILDS = re.compile(r"^Neighbor list builds = (\d+)", re.M)
_DANGEROUS = re.compile(r"^Dangerous builds = (\d+)", re.M)
_NOT_CHECKED = re.compile(r"^Dangerous builds not checked", re.M)

#: LAMMPS's timer sections in the order it prints them (Bond and Kspace only with such styles)
SECTIONS = ("Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other")
#: phases of a silo-lmp run, in order: before the settling marker (fill), settling (until the
#: hole opens), flow (from the hole opening; a resumed run's part continues the flow)
PHASES = ("fill", "settle", "flow")


@dataclass(frozen=True)
class RunTiming:
    """LAMMPS's report of one run (or one segment of a ``run ... every``).

    loop_time: run loop wall time (s); steps; atoms; procs; threads (1 if not printed);
    cpu_use: LAMMPS's "% CPU use" (nan if not printed; below ~95 % on one rank means the process
    was descheduled: another job shared its core);
    sections: avg wall time per timer section ('Pair', 'Neigh', ...) (s), empty when LAMMPS
    printed no breakdown (``post no``); percent: their %total column;
    neighbors: pairs in the neighbour list at the end; builds: list rebuilds in the loop
    (-1 for both when not printed); dangerous: dangerous builds (None: not checked or not printed).
    """

    loop_time: float
    steps: int
    atoms: int
    procs: int
    threads: int
    cpu_use: float
    sections: dict
    neighbors: int
    builds: int
    percent: dict = field(default_factory=dict)
    dangerous: int | None = None

    @property
    def has_breakdown(self) -> bool:
        """Whether LAMMPS printed the timer breakdown for this run."""
        return bool(self.sections)

    @property
    def steps_per_s(self) -> float:
        """Whole time steps per second of run loop."""
        return self.steps / self.loop_time

    @property
    def cpu_steps_per_s(self) -> float:
        """Steps per CPU second of the run loop (loop time x CPU use): insensitive to
        time spent descheduled on a shared machine, not to cache or memory contention.
        LAMMPS prints CPU use with one decimal: a loop of a few milliseconds can read 0.0 %;
        then the loop time alone is used (as if at 100 % CPU)."""
        use = self.cpu_use if self.cpu_use > 0 else 100.0
        return self.steps / (self.loop_time * use / 100.0)

    @property
    def pair_steps_per_s(self) -> float:
        """Steps per second of Pair-section time (the force kernel alone)."""
        return self.steps / self.sections["Pair"]


def runs_in(text: str) -> list[RunTiming]:
    """Every run's report in a LAMMPS log, in order (empty if there is none)."""
    return [r for _, r in _runs_at(text)]


def all_runs(text: str) -> list[RunTiming]:
    """Every run's report in a LAMMPS log, in order (raises ValueError if there is none)."""
    runs = runs_in(text)
    if not runs:
        raise ValueError("no 'Loop time of ...' line in the LAMMPS log: did the run finish?")
    return runs


def last_run(text: str) -> RunTiming:
    """The report of the last run in a LAMMPS log (raises ValueError if none)."""
    return all_runs(text)[-1]


def _runs_at(text: str) -> list[tuple[int, RunTiming]]:
    """(offset of its 'Loop time' line, report) of every run in ``text``."""
    loops = list(_LOOP.finditer(text))
    ends = [m.start() for m in loops[1:]] + [len(text)]
    return [(m.start(), _one_run(m, text[m.end():end])) for m, end in zip(loops, ends)]


def _end_of_report(tail: str) -> str:
    """The part of the text after a 'Loop time' line that is LAMMPS's report of that run: up to
    its dangerous-builds (else list-builds) line; all of it when there is neither (``post no``)."""
    m = _DANGEROUS.search(tail) or _NOT_CHECKED.search(tail)
    if m:
        return tail[:m.end()]
    m = _BUILDS.search(tail)
    return tail[:m.end()] if m else tail


def _one_run(loop: re.Match, tail: str) -> RunTiming:
    tail = _end_of_report(tail)
    cpu = _CPU.search(tail)
    sections, percent = {}, {}
    bd = _BREAKDOWN.search(tail)
    if bd:
        # the MPI table runs to the first blank line (an OpenMP build prints a thread table after it)
        table = tail[bd.end():].lstrip("\n").split("\n\n", 1)[0]
        for m in _SECTION.finditer(table):
            cols = [c.strip() for c in m.group(2).split("|")]
            if m.group(1) not in SECTIONS or len(cols) != 5:
                continue   # the header line
            # columns: min | avg | max | %varavg | %total ("Other" has only avg and %total)
            sections[m.group(1)] = float(cols[1])
            percent[m.group(1)] = float(cols[4])
    neigh = _NEIGHBORS.search(tail)
    builds = _BUILDS.search(tail)
    dangerous = _DANGEROUS.search(tail)
    return RunTiming(
        loop_time=float(loop.group(1)),
        procs=int(loop.group(2)),
        steps=int(loop.group(3)),
        atoms=int(loop.group(4)),
        threads=int(cpu.group(3)) if cpu else 1,
        cpu_use=float(cpu.group(1)) if cpu else float("nan"),
        sections=sections,
        percent=percent,
        neighbors=int(neigh.group(1)) if neigh else -1,
        builds=int(builds.group(1)) if builds else -1,
        dangerous=int(dangerous.group(1)) if dangerous else None,
    )


@dataclass(frozen=True)
class PhaseTiming:
    """The sum of LAMMPS's reports over the runs of one phase (docs/CONTRACTS.md, summary.json "timing").

    runs: reports summed (runs and ``run ... every`` segments); steps, loop_s: their steps and loop
    wall time (s); procs: MPI ranks; breakdown_steps, breakdown_loop_s: steps and loop time of the
    runs that printed the timer breakdown (all of them unless some ran ``post no``); sections_s:
    avg time per section summed over those (s); sections_pct: 100 x sections_s / breakdown_loop_s
    (LAMMPS's %total, loop-time weighted over the runs); neighbor_builds, dangerous_builds: summed
    over those (None: not printed, or dangerous builds not checked); cpu_use: LAMMPS's % CPU use,
    loop-time weighted (None: never printed, or only 0.0 of runs too short to measure).
    """

    runs: int
    steps: int
    loop_s: float
    procs: int
    breakdown_steps: int
    breakdown_loop_s: float
    sections_s: dict
    sections_pct: dict
    neighbor_builds: int | None
    dangerous_builds: int | None
    cpu_use: float | None

    @property
    def builds_per_1000_steps(self) -> float | None:
        """Neighbour-list builds per 1000 steps of the runs with a breakdown."""
        if self.neighbor_builds is None or not self.breakdown_steps:
            return None
        return 1000.0 * self.neighbor_builds / self.breakdown_steps

    @property
    def steps_per_s(self) -> float | None:
        """Steps per second of run loop."""
        return self.steps / self.loop_s if self.loop_s > 0 else None

    @property
    def sampled(self) -> bool:
        """Whether the breakdown covers only part of the phase's steps (runs with ``post no``)."""
        return self.breakdown_steps < self.steps

    def seconds(self, section: str) -> float:
        """The phase's run-loop seconds in ``section``: its share of the breakdown times the whole
        loop time (equal to ``sections_s`` when every run printed its breakdown)."""
        return self.sections_pct.get(section, 0.0) / 100.0 * self.loop_s

    def to_dict(self) -> dict:
        d = {k: getattr(self, k) for k in self.__dataclass_fields__}
        d["builds_per_1000_steps"] = (round(self.builds_per_1000_steps, 4)
                                      if self.builds_per_1000_steps is not None else None)
        return d

    @classmethod
    def from_dict(cls, d: dict) -> "PhaseTiming":
        return cls(**{k: d.get(k) for k in cls.__dataclass_fields__})


def sum_runs(runs: list[RunTiming]) -> PhaseTiming:
    """The phase total of ``runs`` (PhaseTiming); ValueError for no runs."""
    if not runs:
        raise ValueError("no LAMMPS run to sum")
    full = [r for r in runs if r.has_breakdown]
    loop_full = sum(r.loop_time for r in full)
    names = [n for n in SECTIONS if any(n in r.sections for r in full)]
    names += sorted({n for r in full for n in r.sections} - set(names))
    sections = {n: sum(r.sections.get(n, 0.0) for r in full) for n in names}
    counted = [r for r in full if r.builds >= 0]
    checked = [r for r in full if r.dangerous is not None]
    used = [r for r in runs if r.cpu_use == r.cpu_use and r.cpu_use > 0]
    w = sum(r.loop_time for r in used)
    return PhaseTiming(
        runs=len(runs), steps=sum(r.steps for r in runs), loop_s=_round(sum(r.loop_time for r in runs)),
        procs=max(r.procs for r in runs),
        breakdown_steps=sum(r.steps for r in full), breakdown_loop_s=_round(loop_full),
        sections_s={n: _round(t) for n, t in sections.items()},
        sections_pct={n: round(100.0 * t / loop_full, 3) if loop_full > 0 else 0.0 for n, t in sections.items()},
        neighbor_builds=sum(r.builds for r in counted) if counted else None,
        dangerous_builds=sum(r.dangerous for r in checked) if checked and len(checked) == len(full) else None,
        cpu_use=round(sum(r.cpu_use * r.loop_time for r in used) / w, 2) if used and w > 0 else None,
    )


def _round(t: float) -> float:
    """Seconds summed from LAMMPS's printed times (5-6 significant digits each): 7 significant digits."""
    return float(f"{t:.7g}")


def runs_by_phase(text: str) -> tuple[dict[str, list[RunTiming]], int]:
    """({phase: its runs' reports}, parts) of a silo-lmp run's log: a run belongs to the phase of the
    last deck marker before it (PHASES: none yet = fill, ``SETTLE_START`` = settle, ``HOLE_OPENED``
    or ``RESUMED`` = flow); parts = 1 + the resumes (a resumed run's log holds the killed part up to its
    checkpoint, then the continuation: every part's runs are counted once)."""
    marks = sorted([(m.start(), "settle") for m in L.SETTLE_START.regex.finditer(text)]
                   + [(m.start(), "flow") for m in L.HOLE_OPENED.regex.finditer(text)]
                   + [(m.start(), "flow") for m in L.RESUMED.regex.finditer(text)])
    out: dict[str, list[RunTiming]] = {}
    i, phase = 0, PHASES[0]
    for at, run in _runs_at(text):
        while i < len(marks) and marks[i][0] < at:
            phase = marks[i][1]
            i += 1
        out.setdefault(phase, []).append(run)
    return out, 1 + len(L.RESUMED.find_all(text))


@dataclass(frozen=True)
class RunTimings:
    """summary.json's "timing": LAMMPS's reports summed per phase (``phases``: {phase: PhaseTiming},
    in PHASES order, only the phases that ran), over ``parts`` parts of the log (a resumed run: the
    killed part up to its checkpoint and each continuation; ``runs_by_phase``)."""

    phases: dict
    parts: int = 1

    @classmethod
    def from_log(cls, text: str) -> "RunTimings":
        """The timings of a silo-lmp run's log.lammps text."""
        runs, parts = runs_by_phase(text)
        return cls({p: sum_runs(runs[p]) for p in PHASES if p in runs}, parts)

    def phase(self, name: str) -> PhaseTiming | None:
        """One phase's timing (fill, settle, flow), None if it did not run."""
        return self.phases.get(name)

    @property
    def flow(self) -> PhaseTiming | None:
        return self.phases.get("flow")

    @property
    def settle(self) -> PhaseTiming | None:
        return self.phases.get("settle")

    def to_dict(self) -> dict:
        return {"parts": self.parts, "phases": {p: t.to_dict() for p, t in self.phases.items()}}

    @classmethod
    def from_dict(cls, d: dict) -> "RunTimings":
        return cls({p: PhaseTiming.from_dict(t) for p, t in (d.get("phases") or {}).items()}, int(d.get("parts", 1)))
