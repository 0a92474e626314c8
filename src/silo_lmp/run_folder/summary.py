"""The run summary (``summary.json``): written by the runner, read by analysis, benchmarks, campaigns.

``RunSummary`` is the one typed form; ``to_dict``/``from_dict`` are its JSON form.
``SUMMARY_VERSION`` is written as ``"version"``; a summary without it is version 1
(silo-lmp before the typed summary: same keys, no version). Times in seconds of
wall clock (``wall_time_s``) or in steps (``RunSteps``).
"""

from __future__ import annotations

import json
import os
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .errors import GeometryError, SummaryError
from .flow_rules import EXIT_LOGGED_MODES, STEADY_FLOW_MODES
from .geometry import RunGeometry
from .jsonfile import atomic_write_text
from .lammps_log import RunTimings

#: format version of summary.json written by this silo-lmp
SUMMARY_VERSION = 2
#: versions this silo-lmp reads
READABLE_VERSIONS = (1, 2)
#: the ``extra`` entry a settled pile's summary carries (``runner.settle_once``)
PILE_KEY = "pile"
#: the summary's own top-level keys (anything else is an ``extra`` entry)
KNOWN_KEYS = ("version", "scene", "seeds", "versions", "engine", "np", "variables", "steps", "settled", "atoms",
              "rest_ke_per_grain", "settle_state", "flow", "wall_time_s", "stability", "geometry", "files", "exits",
              "warnings", "resumed", "timing", "wall_time_parts_s")


@dataclass(frozen=True)
class RunSteps:
    """Steps of the run's phases (None where the run did not reach them)."""

    settle: int | None = None          #: step at which the pile was at rest
    hole_opened: int | None = None     #: step at which the plug was removed
    final: int | None = None           #: last step of the run


@dataclass(frozen=True)
class Seeds:
    """Random seeds used by the deck: the fill, rough walls and the recycler."""

    fill: int
    rough_walls: int
    recycler: int


@dataclass(frozen=True)
class Stability:
    """The time-step check before the run (time units; guard_distance in the length unit).
    ``limit``: the mode and scene keys that set dt_max (docs/stability.md)."""

    dt: float
    dt_max: float
    omega_max: float
    guard_distance: float
    limit: str = ""


@dataclass(frozen=True)
class FlowState:
    """How the flow ended (runner/detectors.py): ``state`` 'flowing' (ran all its steps), 'jammed'
    (no exit for a whole jam window; a single pass that stops with grains left counts too) or
    'emptied' (single pass, every grain exited); ``step`` of that log line, ``last_exit_step`` from
    the exit log, ``time_to_jam`` from the hole opening to the last exit (time units)."""

    state: str = "flowing"
    step: int | None = None
    last_exit_step: int | None = None
    time_to_jam: float | None = None


@dataclass(frozen=True)
class RunSummary:
    """What a run was (scene, seeds, versions, engine) and what it did (steps, checks, wall time)."""

    scene: dict                         #: the normalised scene (``scene_to_dict``)
    geometry: RunGeometry
    seeds: Seeds
    steps: RunSteps
    settled: bool | None                #: at rest before the hole opened (None: the deck never checked)
    atoms: int | None                   #: atoms when the hole opened (grains + walls + plug)
    wall_time_s: float                  #: wall-clock seconds of the LAMMPS run (all its parts if it was resumed)
    stability: Stability
    engine: str = "python"              #: "python" (in-process) or "lmp" (subprocess)
    np: int = 1                         #: MPI ranks
    variables: dict = field(default_factory=dict)   #: --var overrides of the deck's knobs
    versions: dict = field(default_factory=dict)    #: silo_lmp, python, lammps
    files: tuple[str, ...] = ()         #: files of the run folder when the summary was written
    rest_ke_per_grain: float | None = None   #: KE per grain at rest (epsilon)
    exits: int | None = None            #: the recycler's count at the end (lines of exits.log; None: no recycler)
    warnings: tuple[str, ...] = ()      #: what a person should know about the run (one sentence each)
    #: more top-level entries written by callers of the runner (``runner.hooks``): e.g. "campaign"
    #: (name, hash, options of a campaign run), "flow_budget" (error target), "settle_once", "pile"
    extra: dict = field(default_factory=dict)
    #: settled, settling, creeping or unknown (an unsettled pile that was let flow; runner/detectors.py)
    settle_state: str | None = None
    flow: FlowState = field(default_factory=FlowState)   #: how the flow ended
    #: the resumes of a killed run, in order: {step, checkpoint, flow_chunk, exits} of each checkpoint the
    #: flow was continued from (``silo-lmp run --resume``); empty for a run that ran through
    resumed: tuple = ()
    #: LAMMPS's timer breakdown per phase (fill, settle, flow) summed over the runs of log.lammps
    #: (``run_folder.lammps_log``; None: a summary written before it was recorded)
    timing: RunTimings | None = None
    #: the wall time of each part of the run, s: one part for a run that ran through; for a resumed run the
    #: killed parts up to the checkpoint each was continued from, then the last part (they sum to wall_time_s)
    wall_time_parts_s: tuple = ()

    # -- accessors (nobody digs in the scene dict) ------------------------------------------
    @property
    def flow_mode(self) -> str | None:
        """The scene's ``protocol.flow.mode`` (none, recycle, periodic, single; None if the scene has none)."""
        return ((self.scene.get("protocol") or {}).get("flow") or {}).get("mode")

    @property
    def flow_steps_asked(self) -> int | None:
        """The flow steps the scene asked for (``protocol.flow.steps``)."""
        return ((self.scene.get("protocol") or {}).get("flow") or {}).get("steps")

    @property
    def is_steady(self) -> bool:
        """Whether the flow mode has a steady flux (``STEADY_FLOW_MODES``)."""
        return self.flow_mode in STEADY_FLOW_MODES

    @property
    def writes_exit_log(self) -> bool:
        """Whether the flow mode's recycler writes an exit log (``EXIT_LOGGED_MODES``)."""
        return self.flow_mode in EXIT_LOGGED_MODES

    @property
    def dt(self) -> float:
        """Time per step (time units)."""
        return self.geometry.dt

    @property
    def hole_opened(self) -> int | None:
        """Step at which the plug was removed."""
        return self.steps.hole_opened

    @property
    def n_grains(self) -> int | None:
        """The scene's ``grains.n``."""
        return (self.scene.get("grains") or {}).get("n")

    @property
    def scene_name(self) -> str | None:
        """The scene's ``name``."""
        return self.scene.get("name")

    @property
    def dump_file_name(self) -> str | None:
        """The grain dump's file name (``outputs.dump.file``; None: the scene asked for no dump)."""
        dump = (self.scene.get("outputs") or {}).get("dump")
        return dump["file"] if isinstance(dump, dict) and dump.get("file") else None

    @property
    def campaign(self) -> dict:
        """What a campaign recorded of this run (name, hash, options, attempt; empty if none)."""
        return self.extra.get("campaign") or {}

    @property
    def flow_budget(self) -> dict | None:
        """An error-target run's ``flow_budget`` entry (target_error, stopped, block_steps, transient_steps,
        blocks, rel_error, ...; ``runner.blocks``), None for a fixed-length run."""
        return self.extra.get("flow_budget")

    @property
    def settle_once(self) -> dict | None:
        """A run opened from a settled pile: ``{pile, pile_hole, pile_settle_steps, pile_wall_time_s}``."""
        return self.extra.get("settle_once")

    @property
    def pile(self) -> dict | None:
        """A settled pile's own entry ``{data, hole}`` (``runner.settle_once``), None for other runs."""
        return self.extra.get(PILE_KEY)

    def steps_dict(self) -> dict:
        """The steps as their JSON object."""
        return asdict(self.steps)

    @property
    def flow_steps(self) -> int | None:
        """Steps from the hole opening to the end of the run."""
        if self.steps.final is None or self.steps.hole_opened is None:
            return None
        return self.steps.final - self.steps.hole_opened

    @property
    def wall_time_per_step(self) -> float | None:
        """Wall-clock seconds per MD step (None if the run made no steps)."""
        return self.wall_time_s / self.steps.final if self.steps.final else None

    @property
    def dumps_settle(self) -> bool:
        """Whether the scene dumped the settling phase (so the dump holds the pile at rest)."""
        dump = (self.scene.get("outputs") or {}).get("dump")
        return isinstance(dump, dict) and "settle" in (dump.get("phases") or ())

    def to_dict(self) -> dict:
        d = {"version": SUMMARY_VERSION, "scene": self.scene,
             "seeds": asdict(self.seeds), "versions": dict(self.versions), "engine": self.engine, "np": self.np,
             "variables": dict(self.variables), "steps": asdict(self.steps), "settled": self.settled,
             "atoms": self.atoms, "rest_ke_per_grain": self.rest_ke_per_grain,
             "settle_state": self.settle_state, "flow": asdict(self.flow),
             "wall_time_s": self.wall_time_s, "stability": asdict(self.stability),
             "geometry": self.geometry.to_dict(), "files": list(self.files), "exits": self.exits,
             "warnings": list(self.warnings), "resumed": [dict(r) for r in self.resumed],
             "timing": self.timing.to_dict() if self.timing is not None else None,
             "wall_time_parts_s": list(self.wall_time_parts_s)}
        clash = sorted(set(self.extra) & set(d))
        if clash:
            raise SummaryError(f"summary extra entries {clash} would replace the summary's own keys")
        d.update(self.extra)
        return d

    @classmethod
    def from_dict(cls, d: dict, source: str = "summary") -> "RunSummary":
        """Read the JSON form; errors name ``source`` and the key."""
        if not isinstance(d, dict):
            raise SummaryError(f"{source}: expected a JSON object, got {type(d).__name__}")
        version = d.get("version", 1)
        if version not in READABLE_VERSIONS:
            raise SummaryError(f"{source}: summary version {version!r}; this silo-lmp reads {READABLE_VERSIONS}")

        def part(key, typ):
            v = d.get(key)
            if not isinstance(v, dict):
                raise SummaryError(f"{source}: '{key}' must be an object, got {v!r}")
            try:
                return typ(**v)
            except TypeError as exc:
                raise SummaryError(f"{source}: '{key}': {exc}") from None

        for key in ("scene", "wall_time_s"):
            if key not in d:
                raise SummaryError(f"{source}: no '{key}' (is this a silo-lmp run summary?)")
        try:
            geometry = RunGeometry.from_dict(d.get("geometry"), source=f"{source}: geometry")
        except GeometryError as exc:
            raise SummaryError(str(exc)) from None
        return cls(scene=d["scene"], geometry=geometry, seeds=part("seeds", Seeds), steps=part("steps", RunSteps),
                   settled=d.get("settled"), atoms=d.get("atoms"), wall_time_s=float(d["wall_time_s"]),
                   stability=part("stability", Stability), engine=d.get("engine", "python"), np=d.get("np", 1),
                   variables=dict(d.get("variables") or {}), versions=dict(d.get("versions") or {}),
                   files=tuple(d.get("files") or ()), rest_ke_per_grain=d.get("rest_ke_per_grain"),
                   exits=d.get("exits"), warnings=tuple(d.get("warnings") or ()),
                   settle_state=d.get("settle_state"),
                   resumed=tuple(dict(r) for r in (d.get("resumed") or ()) if isinstance(r, dict)),
                   wall_time_parts_s=tuple(float(w) for w in (d.get("wall_time_parts_s") or ())
                                           if isinstance(w, (int, float)) and not isinstance(w, bool)),
                   flow=part("flow", FlowState) if isinstance(d.get("flow"), dict) else FlowState(),
                   timing=_timing(d.get("timing"), source),
                   extra={k: v for k, v in d.items() if k not in KNOWN_KEYS})

    def phase_timing(self, phase: str):
        """LAMMPS's timer breakdown of one phase ("fill", "settle", "flow"): a ``PhaseTiming``
        (sections_pct, seconds(section), builds_per_1000_steps, dangerous_builds, ...), None if the
        phase did not run or the summary has no timing."""
        return self.timing.phase(phase) if self.timing is not None else None

    def write(self, path: str | os.PathLike) -> Path:
        """Write as JSON atomically (temporary file in the same folder, then rename)."""
        return atomic_write_text(path, json.dumps(self.to_dict(), indent=2) + "\n")

    @classmethod
    def read(cls, path: str | os.PathLike) -> "RunSummary":
        """Read ``path`` (a summary.json); SummaryError names the file if it is absent or invalid."""
        p = Path(path)
        if not p.is_file():
            raise SummaryError(f"{p}: no such file (not a finished silo-lmp run?)")
        try:
            data = json.loads(p.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise SummaryError(f"{p}: not valid JSON ({exc})") from None
        return cls.from_dict(data, source=str(p))


def _timing(v, source: str) -> RunTimings | None:
    if v is None:
        return None
    if not isinstance(v, dict) or not isinstance(v.get("phases", {}), dict):
        raise SummaryError(f"{source}: 'timing' must be an object with 'phases', got {v!r}")
    try:
        return RunTimings.from_dict(v)
    except (TypeError, ValueError, AttributeError) as exc:
        raise SummaryError(f"{source}: 'timing': {exc}") from None
