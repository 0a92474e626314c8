"""The campaign file: typed sections, read from YAML (or a dict) and validated.

Format (docs/campaigns.md)::

    name: fig2                       # optional; default: the file name without .yaml
    scene: ../scenes/x.yaml          # base scene: a scene file (relative to this file) or a mapping
    sweep:
      grid: {container.hole: [6, 8, 10], seed: [1, 2]}     # every combination
      zip: {container.width: [20, 50], grains.n: [1200, 3000]}  # element by element
      derived: {grains.n: "60 * container.width"}          # computed per run (campaign.derived)
      name: "D{container.hole:g}"                          # optional run-name format
    run: {ranks: 1, engine: auto, settle_once: false,
          flow: {target_error: 0.01, block_steps: 10000, min_blocks: 5, max_steps: 1000000}}
    measure: {block_steps: 10000, n_blocks: 10, transient_steps: 20000, sample_steps: 1000}
    analysis: {beverloo: {min_ratio: 6}, flux_vs_width: false, flux_vs_head: false,
               single_pass: {bin_time: 1.0}, error_budget: true}
    cluster: {kind: slurm, queue: debug, walltime: "01:00:00", memory: 2GB, jobs: 2}
    replicas: {count: 8, pile: own}  # every planned run repeated 8 times, seeds s + 1000 r (docs/campaigns.md)

Sweep keys are dotted scene keys; a key without a dot that is not a top-level scene key is a
free variable (it names runs and can be used by derived keys). Units: steps for every
``*_steps``; ``target_error`` is a relative standard error (0.01 = 1 %); ``bin_time`` in the
scene's time unit. Every error names the file, the key, the value and what is allowed.
"""

from __future__ import annotations

import dataclasses
import difflib
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from ..run_folder.flow_rules import ENGINES, STEADY_FLOW_MODES, resolve_engine
from ..runner.blocks import FlowBudget
from ..scene import scene_from_dict
from ..scene.io import parse_scene_yaml, read_scene_text
from ..scene.errors import SceneError
from ..scene.model import FLOW_MODES, RESTART_WORDS, Scene
from ..scene.schema import OMIT_IF_NONE, WORDS, from_dict, to_dict
from .errors import CampaignError

CLUSTER_KINDS = ("slurm", "pbs", "sge", "lsf")
TOP_KEYS = ("name", "scene", "sweep", "run", "measure", "analysis", "cluster", "replicas")
#: replicas.pile: each replica settles its own pile, or all replicas of a point open from one pile
REPLICA_PILES = ("own", "shared")
#: replica r of a run with seed s has seed s + REPLICA_SEED_STRIDE * r (replica 0 keeps the run's seed)
REPLICA_SEED_STRIDE = 1000
#: the free variable that holds a run's replica index in its values (and the run names' suffix)
REPLICA_KEY = "replica"
#: top-level scene keys (a sweep key without a dot is a scene key only if it is one of these)
SCENE_TOP_KEYS = tuple(f.name for f in dataclasses.fields(Scene))
#: how close (difflib ratio) an unused free variable's name must be to a scene key to be called a typo
TYPO_CUTOFF = 0.75


def is_free_variable(key: str) -> bool:
    """True for a sweep key that is not a scene key: no dot and not a top-level scene field.
    Free variables name runs and can be used in derived expressions (e.g. ``ratio``, ``replica``)."""
    return "." not in key and key not in SCENE_TOP_KEYS


def used_free_variables(derived: dict, where: str = "sweep.derived", source=None) -> set:
    """The free variables that a derived scene key uses (directly, or through derived free variables)."""
    from .derived import names_in

    uses = {k: names_in(e, f"{where}.{k}", source) if isinstance(e, str) else set() for k, e in derived.items()}
    used: set = set()
    todo = [k for k in derived if not is_free_variable(k)]
    while todo:
        for n in uses.get(todo.pop(), ()):
            if n not in used:
                used.add(n)
                if n in derived:
                    todo.append(n)
    return used
SWEEP_KEYS = ("grid", "zip", "derived", "name")


@dataclass(frozen=True)
class RunPolicy:
    """Per-run options: MPI ranks per run, engine (auto: in-process for 1 rank, else
    ``mpirun -np ranks lmp``), an error-target flow budget, settle once per distinct pile."""

    ranks: int = 1
    engine: str = field(default="auto", metadata={"choices": ENGINES})
    flow: FlowBudget | None = None
    settle_once: bool = False
    #: checkpoints of every run's flow (sets each run's protocol.flow.restart_every: steps, auto or none;
    #: None: the scene's own); a rerun of a killed run resumes from its last checkpoint (docs/campaigns.md)
    restart_every: int | str | None = field(default=None, metadata={OMIT_IF_NONE: True, WORDS: RESTART_WORDS})

    @property
    def resolved_engine(self) -> str:
        return resolve_engine(self.engine, self.ranks)


@dataclass(frozen=True)
class Measure:
    """Flux measurement of each run from its exit log (steps): blocks of ``block_steps``
    (None: the paper's 1e4 when ten fit after the transient, else fitted to the run),
    at most ``n_blocks``; ``transient_steps`` discarded after the hole opens (None: detected
    on the fine series); ``sample_steps``: fine series bin."""

    block_steps: int | None = None
    n_blocks: int = 10
    transient_steps: int | None = None
    sample_steps: int = 1000


@dataclass(frozen=True)
class Beverloo:
    """Fit dN/dt = C (D - k d)^(3/2) over holes with D/d >= ``min_ratio`` (Figs. 2-6);
    ``bootstrap`` resamples; the error of k and C is also re-fitted on ``prefixes`` prefixes
    of every run's blocks (error against the campaign's wall time)."""

    min_ratio: float = 5.0
    bootstrap: int = 1000
    prefixes: int = 5


@dataclass(frozen=True)
class SinglePass:
    """Single-pass curves (Figs. 16-17): flux and exit v_y in bins of ``bin_time``."""

    bin_time: float = 1.0


@dataclass(frozen=True)
class Analysis:
    """The set analysis run when every run is done (in DIR/analysis)."""

    beverloo: Beverloo | None = None
    flux_vs_width: bool = False
    flux_vs_head: bool = False
    single_pass: SinglePass | None = None
    error_budget: bool = True
    figures: bool = True


@dataclass(frozen=True)
class Replicas:
    """Independent replicas of every planned run (docs/campaigns.md, "Replicas"): each run is
    repeated ``count`` times, replica r (0 .. count-1) with seed = the run's seed +
    ``REPLICA_SEED_STRIDE`` * r (distinct, reproducible, independent of the sweep's order) and the
    run name's suffix ``_r<r>``; ``pile``: ``own`` (each replica settles its own pile; with
    run.settle_once, one pile per replica) or ``shared`` (run.settle_once: the replicas of a point
    open from one pile settled with replica 0's seed, and share its quenched state)."""

    count: int = 2
    pile: str = field(default="own", metadata={"choices": REPLICA_PILES})

    def seed(self, base_seed: int, r: int) -> int:
        """The seed of replica ``r`` of a run whose seed is ``base_seed``."""
        return int(base_seed) + REPLICA_SEED_STRIDE * int(r)

    def suffix(self, r: int) -> str:
        """The run-name suffix of replica ``r`` (zero-padded to the width of count - 1)."""
        return f"_r{r:0{len(str(self.count - 1))}d}"


@dataclass(frozen=True)
class Cluster:
    """A batch cluster through dask-jobqueue: one job per Dask worker (one thread), each
    job with ``cores`` cores (None: the ranks per run) and ``memory``; ``jobs`` workers
    (None: one per run, at most MAX_DEFAULT_JOBS)."""

    kind: str = field(default="slurm", metadata={"choices": CLUSTER_KINDS})
    queue: str | None = None
    account: str | None = None
    walltime: str = "01:00:00"
    cores: int | None = None
    memory: str = "2GB"
    jobs: int | None = None
    job_extra: tuple[str, ...] = ()
    interface: str | None = None


#: accepted cluster.walltime: [days-]hours[:minutes[:seconds]] (converted for LSF by the engine)
WALLTIME = re.compile(r"^(\d+-)?\d+(:\d{1,2}){0,2}$")
#: default number of batch jobs when cluster.jobs is not given
MAX_DEFAULT_JOBS = 4


@dataclass(frozen=True)
class Sweep:
    """grid (product), zip (element-wise) and derived keys; ``name``: run-name format."""

    grid: dict = field(default_factory=dict)
    zip: dict = field(default_factory=dict)
    derived: dict = field(default_factory=dict)
    name: str | None = None

    def to_dict(self) -> dict:
        return {"grid": dict(self.grid), "zip": dict(self.zip), "derived": dict(self.derived), "name": self.name}


@dataclass(frozen=True)
class CampaignSpec:
    """A validated campaign. ``scene``: the base scene (normalised); ``scene_file``: where it
    came from (None: inline); ``source``: the campaign file (None: built from a dict)."""

    name: str
    scene: Scene
    sweep: Sweep = field(default_factory=Sweep)
    run: RunPolicy = field(default_factory=RunPolicy)
    measure: Measure = field(default_factory=Measure)
    analysis: Analysis = field(default_factory=Analysis)
    cluster: Cluster | None = None
    source: str | None = None
    scene_file: str | None = None
    replicas: Replicas | None = None

    def __post_init__(self) -> None:
        """Validate a campaign built in Python (or by ``dataclasses.replace``) exactly like a
        campaign file: the same checks and the same errors naming the key."""
        src = self.source or "campaign (built in Python)"
        _check_name(self.name, src)
        if not isinstance(self.scene, Scene):
            raise CampaignError("scene", type(self.scene).__name__, "a silo_lmp Scene (load_scene, Scene.replace)", src)
        for attr, cls in (("sweep", Sweep), ("run", RunPolicy), ("measure", Measure), ("analysis", Analysis)):
            if not isinstance(getattr(self, attr), cls):
                raise CampaignError(attr, getattr(self, attr), f"a {cls.__name__} (silo_lmp.campaign.spec)", src)
        if self.cluster is not None and not isinstance(self.cluster, Cluster):
            raise CampaignError("cluster", self.cluster, "a Cluster (silo_lmp.campaign.spec) or None", src)
        # the typed round trip checks field types (e.g. run.ranks = "2") as a file's values are checked
        _check_sweep(self.sweep.to_dict(), src)
        for attr, cls in (("run", RunPolicy), ("measure", Measure), ("analysis", Analysis)):
            _typed(cls, to_dict(getattr(self, attr)), attr, src)
        if self.cluster is not None:
            _typed(Cluster, to_dict(self.cluster), "cluster", src)
        if self.replicas is not None:
            if not isinstance(self.replicas, Replicas):
                raise CampaignError("replicas", self.replicas, "a Replicas (silo_lmp.campaign.spec) or None", src)
            _check_replicas(to_dict(self.replicas), self.run, self.sweep, src)
        _check_run(self.run, self.scene, self.sweep, src)
        _check_sections(self.measure, self.analysis, self.cluster, src)

    def to_dict(self) -> dict:
        """The normalised campaign (base scene with every default), as written to DIR/campaign.yaml."""
        return {"name": self.name, "scene": to_dict(self.scene), "sweep": self.sweep.to_dict(),
                "run": to_dict(self.run), "measure": to_dict(self.measure), "analysis": to_dict(self.analysis),
                "cluster": to_dict(self.cluster) if self.cluster is not None else None,
                "source": self.source, "scene_file": self.scene_file,
                **({"replicas": to_dict(self.replicas)} if self.replicas is not None else {})}

    def to_yaml(self) -> str:
        return yaml.safe_dump(self.to_dict(), sort_keys=False, default_flow_style=None)


def _check_name(name, source) -> None:
    if not isinstance(name, str) or not name or any(c.isspace() or c in "/\\" for c in name):
        raise CampaignError("name", name, "a non-empty name without spaces or slashes", source)


def _flags_to_sections(data, section: str, keys: tuple, source):
    """``beverloo: true`` means the section with its defaults; ``false`` means none."""
    if not isinstance(data, dict):
        return data
    out = dict(data)
    for k in keys:
        if out.get(k) is True:
            out[k] = {}
        elif out.get(k) is False:
            out[k] = None
    return out


def _typed(cls, data, path: str, source):
    try:
        return from_dict(cls, data, path)
    except SceneError as exc:
        raise CampaignError(exc.path, exc.value, exc.expected, source) from None


def _check_sweep(data, source) -> Sweep:
    if data is None:
        return Sweep()
    if not isinstance(data, dict):
        raise CampaignError("sweep", data, f"a mapping with keys {', '.join(SWEEP_KEYS)}", source)
    for k in data:
        if k not in SWEEP_KEYS:
            raise CampaignError(f"sweep.{k}", data[k], f"unknown key; allowed keys here: {', '.join(SWEEP_KEYS)}",
                                source)
    parts = {}
    for part in ("grid", "zip", "derived"):
        m = data.get(part) or {}
        if not isinstance(m, dict):
            raise CampaignError(f"sweep.{part}", m, "a mapping of scene keys to "
                                + ("expressions" if part == "derived" else "lists of values"), source)
        for key, v in m.items():
            if not isinstance(key, str) or not key:
                raise CampaignError(f"sweep.{part}", key, "keys are dotted scene keys such as container.hole", source)
            if part == "derived":
                if not isinstance(v, (str, int, float)) or isinstance(v, bool):
                    raise CampaignError(f"sweep.derived.{key}", v, "an expression in quotes or a number", source)
            elif not isinstance(v, list) or not v:
                raise CampaignError(f"sweep.{part}.{key}", v, "a non-empty list of values", source)
        parts[part] = dict(m)
    if parts["zip"]:
        lens = {k: len(v) for k, v in parts["zip"].items()}
        if len(set(lens.values())) > 1:
            first = next(iter(lens))
            other = next(k for k in lens if lens[k] != lens[first])
            raise CampaignError(f"sweep.zip.{other}", parts["zip"][other],
                                f"{lens[other]} values, but sweep.zip.{first} has {lens[first]}: zipped lists "
                                "must have the same length", source)
    seen = {}
    for part in ("grid", "zip", "derived"):
        for key in parts[part]:
            if key in seen:
                raise CampaignError(f"sweep.{part}.{key}", parts[part][key],
                                    f"{key} is already set in sweep.{seen[key]}: give each key once", source)
            seen[key] = part
    used = used_free_variables(parts["derived"], source=source)
    for part in ("grid", "zip", "derived"):
        for key in parts[part]:
            close = difflib.get_close_matches(key, SCENE_TOP_KEYS, n=1, cutoff=TYPO_CUTOFF)
            if is_free_variable(key) and key not in used and close:
                raise CampaignError(f"sweep.{part}.{key}", parts[part][key],
                                    f"not a scene key (did you mean {close[0]}?): {key} is a free variable that no "
                                    "derived scene key uses, so it would change the run names only; sweep the scene "
                                    f"key {close[0]}, or use {key} in sweep.derived (e.g. {close[0]}: \"... {key} ...\")",
                                    source)
    name = data.get("name")
    if name is not None and (not isinstance(name, str) or not name.strip()):
        raise CampaignError("sweep.name", name, "a run-name format such as \"D{container.hole:g}\"", source)
    return Sweep(parts["grid"], parts["zip"], parts["derived"], name)


def _check_replicas(data, run: RunPolicy, sweep: Sweep, source) -> Replicas:
    """The ``replicas:`` section, validated (errors name replicas.count / replicas.pile)."""
    if not isinstance(data, dict):
        raise CampaignError("replicas", data, "a mapping {count: N, pile: own|shared}", source)
    if "count" not in data:
        raise CampaignError("replicas.count", None, "the number of replicas of every run, an integer >= 2", source)
    c = data["count"]
    if isinstance(c, bool) or not isinstance(c, int) or c < 2:
        raise CampaignError("replicas.count", c, "an integer >= 2 (the number of independent replicas of every run)",
                            source)
    rep = _typed(Replicas, data, "replicas", source)
    if rep.pile == "shared" and not run.settle_once:
        raise CampaignError("replicas.pile", rep.pile, "a shared pile needs run.settle_once: true (without it every "
                            "run settles its own pile: use pile: own)", source)
    for part in ("grid", "zip", "derived"):
        if REPLICA_KEY in getattr(sweep, part):
            raise CampaignError(f"sweep.{part}.{REPLICA_KEY}", getattr(sweep, part)[REPLICA_KEY],
                                f"'{REPLICA_KEY}' is the replica index set by replicas.count: rename this sweep key",
                                source)
    return rep


def _check_run(run: RunPolicy, scene: Scene, sweep: Sweep, source) -> None:
    if run.ranks < 1:
        raise CampaignError("run.ranks", run.ranks, "a positive number of MPI ranks per run", source)
    if run.engine == "python" and run.ranks > 1:
        raise CampaignError("run.engine", run.engine, "the in-process engine runs on one rank: use lmp (or auto) "
                            f"with run.ranks = {run.ranks}", source)
    b = run.flow
    if b is not None:
        try:
            b.check()
        except ValueError as exc:
            key, _, why = str(exc).partition(" = ")
            raise CampaignError(f"run.flow.{key}", getattr(b, key), why.partition(": ")[2], source) from None
        if run.resolved_engine != "python" or run.ranks != 1:
            raise CampaignError("run.flow", to_dict(b), "an error target needs the in-process engine (run.ranks = 1, "
                                "run.engine auto or python); lmp decks keep a fixed length (protocol.flow.steps)",
                                source)
        modes = set(sweep.grid.get("protocol.flow.mode", []) + sweep.zip.get("protocol.flow.mode", [])) \
            or {scene.protocol.flow.mode}
        bad = sorted(m for m in modes if m not in STEADY_FLOW_MODES)
        if bad:
            raise CampaignError("protocol.flow.mode", bad[0], f"an error target needs a steady flux: flow mode one of "
                                f"{', '.join(STEADY_FLOW_MODES)} (allowed modes: {', '.join(FLOW_MODES)})", source)
    if run.settle_once:
        d = scene.outputs.dump
        if (d is not None and "settle" in d.phases):
            raise CampaignError("run.settle_once", True, "runs that settle once do not dump their settling: drop "
                                "'settle' from outputs.dump.phases or set run.settle_once: false", source)


def _check_sections(measure: Measure, analysis: Analysis, cluster: Cluster | None, source) -> None:
    if measure.block_steps is not None and measure.block_steps < 1:
        raise CampaignError("measure.block_steps", measure.block_steps, "a positive number of steps (or omit it)", source)
    if measure.n_blocks < 2:
        raise CampaignError("measure.n_blocks", measure.n_blocks, "at least 2 blocks", source)
    if measure.transient_steps is not None and measure.transient_steps < 0:
        raise CampaignError("measure.transient_steps", measure.transient_steps, ">= 0 steps (or omit it: detected)",
                            source)
    if measure.sample_steps < 1:
        raise CampaignError("measure.sample_steps", measure.sample_steps, "a positive number of steps", source)
    b = analysis.beverloo
    if b is not None:
        if b.min_ratio < 0:
            raise CampaignError("analysis.beverloo.min_ratio", b.min_ratio, ">= 0 (holes D/d >= min_ratio are fitted)",
                                source)
        if b.bootstrap < 0 or b.prefixes < 0:
            k = "bootstrap" if b.bootstrap < 0 else "prefixes"
            raise CampaignError(f"analysis.beverloo.{k}", getattr(b, k), ">= 0", source)
    if analysis.single_pass is not None and not analysis.single_pass.bin_time > 0:
        raise CampaignError("analysis.single_pass.bin_time", analysis.single_pass.bin_time, "> 0 (time units)", source)
    if cluster is not None:
        if not WALLTIME.match(str(cluster.walltime)):
            raise CampaignError("cluster.walltime", cluster.walltime, "a wall time such as \"01:30:00\" "
                                "(hours:minutes:seconds; Slurm also days-hours:minutes:seconds)", source)
        for k in ("cores", "jobs"):
            v = getattr(cluster, k)
            if v is not None and v < 1:
                raise CampaignError(f"cluster.{k}", v, "a positive integer (or omit it)", source)


def campaign_from_dict(data: dict, source: str | None = None, base_dir: str | os.PathLike | None = None,
                       default_name: str = "campaign") -> CampaignSpec:
    """Validated campaign from a plain dict (as read from YAML); ``base_dir``: folder that a
    relative ``scene:`` path is relative to (the campaign file's)."""
    if not isinstance(data, dict):
        raise CampaignError("campaign", data, f"a mapping with keys {', '.join(TOP_KEYS)}", source)
    for k in data:
        if k not in TOP_KEYS:
            raise CampaignError(str(k), data[k], f"unknown key; allowed keys here: {', '.join(TOP_KEYS)}", source)
    name = data.get("name", default_name)
    _check_name(name, source)
    if "scene" not in data:
        raise CampaignError("scene", None, "the base scene: a scene file (path) or a mapping of scene keys", source)
    raw = data["scene"]
    scene_file = None
    if isinstance(raw, str):
        p = Path(raw)
        if not p.is_absolute() and base_dir is not None:
            p = Path(base_dir) / p
        scene_file = str(p)
        scene = scene_from_dict(_scene_file_data(raw, p, source), source=scene_file)
    elif isinstance(raw, dict):
        scene = scene_from_dict(raw, source=source)
    else:
        raise CampaignError("scene", raw, "a scene file (path) or a mapping of scene keys", source)
    sweep = _check_sweep(data.get("sweep"), source)
    run = _typed(RunPolicy, data.get("run") or {}, "run", source)
    measure = _typed(Measure, data.get("measure") or {}, "measure", source)
    analysis = _typed(Analysis, _flags_to_sections(data.get("analysis") or {}, "analysis",
                                                   ("beverloo", "single_pass"), source), "analysis", source)
    cluster = None
    if data.get("cluster") is not None:
        cluster = _typed(Cluster, data["cluster"], "cluster", source)
    replicas = _check_replicas(data["replicas"], run, sweep, source) if data.get("replicas") is not None else None
    return CampaignSpec(name, scene, sweep, run, measure, analysis, cluster, source, scene_file, replicas)  # validates


def _scene_file_data(raw: str, p: Path, source) -> dict:
    """The keys of the scene file ``p`` a campaign names (``scene: raw``); CampaignError naming both
    files when it is missing, a folder, not a YAML text or not a scene."""
    where = " (a relative path is relative to the campaign file's folder)" if not Path(raw).is_absolute() else ""
    if p.is_dir():
        raise CampaignError("scene", raw, f"a scene file; {p} is a folder{where}", source)
    if not p.is_file():
        raise CampaignError("scene", raw, f"a scene file; {p} does not exist{where}", source)
    try:
        data = parse_scene_yaml(read_scene_text(p), str(p))
    except SceneError as exc:
        raise CampaignError("scene", raw, f"a YAML scene file; {exc}", source) from None
    if not isinstance(data, dict) or not data:
        raise CampaignError("scene", raw, f"a scene file; {p} holds {type(data).__name__ if data else 'no keys'}, "
                            "not a mapping of scene keys (name, grains, container, protocol, outputs, ...)", source)
    if "scene" in data and "grains" not in data and "container" not in data:
        raise CampaignError("scene", raw, f"a scene file; {p} looks like a campaign file (it has a scene: key): "
                            "give the base scene's file", source)
    return data


def load_campaign(path: str | os.PathLike) -> CampaignSpec:
    """Read and validate a campaign YAML file; errors name the file and the key."""
    path = Path(path)
    try:
        data = parse_scene_yaml(read_scene_text(path, "campaign"), str(path), "campaign")
    except SceneError as exc:
        raise CampaignError(exc.path, exc.value, exc.expected, exc.source) from None
    return campaign_from_dict(data or {}, source=str(path), base_dir=path.parent, default_name=path.stem)


def with_cluster(spec: CampaignSpec, kind: str | None = None, **overrides) -> CampaignSpec:
    """The campaign with its cluster section set or overridden from command-line flags (None: unchanged)."""
    over = {k: v for k, v in overrides.items() if v is not None}
    if kind is None and not over:
        return spec
    base = spec.cluster or Cluster()
    data = {**to_dict(base), **({"kind": kind} if kind else {}), **over}
    cluster = _typed(Cluster, {k: (list(v) if isinstance(v, tuple) else v) for k, v in data.items()}, "cluster",
                     "command line")
    _check_sections(spec.measure, spec.analysis, cluster, "command line")
    return dataclasses.replace(spec, cluster=cluster)
