"""Read the timing summary LAMMPS writes after a run into its log file.

Times are wall-clock seconds as LAMMPS
measures them (MPI_Wtime) around the run loop, setup excluded.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

_LOOP = re.compile(r"^Loop time of (\S+) on (\d+) procs for (\d+) steps with (\d+) atoms", re.M)
_CPU = re.compile(r"^(\S+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads", re.M)
_SECTION = re.compile(r"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|(.*)$", re.M)
_NEIGHBORS = re.compile(r"^Total # of neighbors = (\d+)", re.M)
_BUILDS = re.compile(r"^Neighbor list builds = (\d+)", re.M)


@dataclass(frozen=True)
class RunTiming:
    """Timing of one LAMMPS run.

    loop_time: run loop wall time (s); steps; atoms; procs; threads;
    cpu_use: LAMMPS's "% CPU use" (below ~95 % on one rank means the process
    was descheduled: another job shared its core);
    sections: wall time per timer section ('Pair', 'Neigh', ...) (s);
    neighbors: pairs in the neighbour list at the end; builds: list rebuilds.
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


def all_runs(text: str) -> list[RunTiming]:
    """Parse the summary of every run in a LAMMPS log, in order (raises ValueError if none)."""
    loops = list(_LOOP.finditer(text))
    if not loops:
        raise ValueError("no 'Loop time of ...' line in the LAMMPS log: did the run finish?")
    ends = [m.start() for m in loops[1:]] + [len(text)]
    return [_one_run(m, text[m.start():end]) for m, end in zip(loops, ends)]


def last_run(text: str) -> RunTiming:
    """Parse the summary of the last run in a LAMMPS log (raises ValueError if none)."""
    return all_runs(text)[-1]


def _one_run(loop: re.Match, tail: str) -> RunTiming:
    cpu = _CPU.search(tail)
    sections = {}
    for m in _SECTION.finditer(tail):
        cols = [c.strip() for c in m.group(2).split("|")]
        # columns: min | avg | max | %varavg | %total ("Other" has only avg filled)
        sections[m.group(1)] = float(cols[1])
    neigh = _NEIGHBORS.search(tail)
    builds = _BUILDS.search(tail)
    return RunTiming(
        loop_time=float(loop.group(1)),
        procs=int(loop.group(2)),
        steps=int(loop.group(3)),
        atoms=int(loop.group(4)),
        threads=int(cpu.group(3)) if cpu else 1,
        cpu_use=float(cpu.group(1)) if cpu else float("nan"),
        sections=sections,
        neighbors=int(neigh.group(1)) if neigh else -1,
        builds=int(builds.group(1)) if builds else -1,
    )
