"""From a campaign to its runs: values, scene, options, hash, folder, and the piles to settle.

Every run's scene is ``base.replace(changes)`` (``Scene.replace``: the YAML validator),
so a sweep value is checked exactly like the same value in a scene file. The run's hash
(``run_hash``) covers its normalised scene and the options that change its result (ranks,
engine, flow budget, settle once and the pile it starts from): a run folder whose summary
has the same hash is finished work.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass

from ..runner.settle_once import pile_key_dict, pile_scene
from ..scene.errors import SceneError
from ..scene.model import Scene
from ..scene.schema import to_dict
from .derived import evaluate
from .errors import CampaignError
from .naming import check_unique, run_name
from .spec import REPLICA_KEY, REPLICA_SEED_STRIDE, CampaignSpec, RunPolicy
from .sweeps import SCENE_TOP_KEYS, expand, is_free_variable

#: characters of the sha256 hex digest kept in hashes (64 bits: no collision in any campaign)
HASH_CHARS = 16


def canonical_hash(data) -> str:
    """Hash of JSON-able ``data`` (sorted keys, floats as repr): the same on every machine."""
    text = json.dumps(data, sort_keys=True, separators=(",", ":"), default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_CHARS]


@dataclass(frozen=True)
class PilePlan:
    """A settled pile shared by runs that differ only in the hole (and flow options)."""

    name: str
    scene: Scene
    hash: str
    runs: tuple


@dataclass(frozen=True)
class RunPlan:
    name: str
    values: dict
    scene: Scene
    options: RunPolicy
    hash: str
    pile: PilePlan | None = None

    def options_dict(self) -> dict:
        """The options that change the result (hashed with the scene)."""
        o = self.options
        return {"ranks": o.ranks, "engine": o.resolved_engine,
                "flow": to_dict(o.flow) if o.flow is not None else None, "settle_once": o.settle_once,
                "pile": self.pile.hash if self.pile is not None else None}


@dataclass(frozen=True)
class Plan:
    runs: tuple
    piles: tuple

    def run(self, name: str) -> RunPlan:
        return next(r for r in self.runs if r.name == name)


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = prefix + k
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _replace(base: Scene, changes: dict, point: dict, source):
    try:
        return base.replace(changes, source=source)
    except SceneError as exc:
        raise CampaignError(exc.path, exc.value, f"{exc.expected} (run with {point})", source) from None


def run_hash(scene: Scene, options: dict) -> str:
    return canonical_hash({"scene": to_dict(scene), "options": options})


def _derived_names(base: Scene, changes: dict, point: dict, src, derived: set) -> dict:
    """The names derived expressions may use: every key of the scene with the swept changes (its
    defaults re-derived), the free variables, d and r_c. The swept changes alone may make a scene
    that only the derived keys make valid (N swept, container.height derived from N): then the
    names come from the base scene with the swept values set over it, and the run's final scene
    (swept + derived) is validated as usual."""
    try:
        s1 = _replace(base, changes, point, src)
    except CampaignError as exc:
        if exc.path in derived or not any(k in derived for k in _flatten(to_dict(base))):
            raise
        if any(k.startswith("grains.") and k not in ("grains.n",) for k in changes):
            raise   # d and r_c follow the grain model: they need the validated scene
        s1 = base
        names = _flatten(to_dict(base))
        names.update(changes)
    else:
        names = _flatten(to_dict(s1))
    names.update({k: v for k, v in point.items() if is_free_variable(k)})
    names.update({"d": s1.grains.diameter, "r_c": s1.grains.r_c})
    return names


def _values(spec: CampaignSpec, point: dict) -> tuple[dict, dict]:
    """Swept + derived values of one point, and the scene changes they make."""
    src = spec.source
    changes = {k: v for k, v in point.items() if not is_free_variable(k)}
    values = dict(point)
    if spec.sweep.derived:
        names = _derived_names(spec.scene, changes, point, src, set(spec.sweep.derived))
        for key, expr in spec.sweep.derived.items():
            v = expr if not isinstance(expr, str) else evaluate(expr, names, f"sweep.derived.{key}", src)
            values[key] = v
            names[key] = v
            if not is_free_variable(key):
                changes[key] = v
    return values, changes


def _replicate(spec: CampaignSpec, staged: list) -> list:
    """With ``replicas``: every staged run (name, values, changes, point) repeated ``count`` times,
    replica outermost (replica 0 of every point first: a partial campaign has whole replica sets);
    replica r gets values["replica"] = r, seed = the run's seed + REPLICA_SEED_STRIDE * r and the name
    suffix ``_r<r>`` (unless sweep.name uses {replica})."""
    rep = spec.replicas
    if rep is None:
        return staged
    out = []
    own_suffix = spec.sweep.name is None or "{" + REPLICA_KEY not in spec.sweep.name
    for r in range(rep.count):
        for n, v, c, p in staged:
            values = {**v, REPLICA_KEY: r}
            base_seed = c.get("seed", spec.scene.seed)
            changes = {**c, "seed": rep.seed(base_seed, r)}
            name = (n + rep.suffix(r) if own_suffix else
                    run_name(values, [], spec.sweep.name, spec.scene.name, spec.source))
            out.append((name, values, changes, {**p, REPLICA_KEY: r}))
    return out


def _pile_group(spec: CampaignSpec, values: dict, scene: Scene) -> str:
    """The key of the pile a run opens from: its scene without hole and flow (``pile_key_dict``); with
    ``replicas.pile: shared``, with the seed of replica 0 (one pile for the replicas of a point)."""
    d = pile_key_dict(scene)
    rep = spec.replicas
    if rep is not None and rep.pile == "shared":
        r = values.get(REPLICA_KEY, 0)
        d["seed"] = int(d["seed"]) - REPLICA_SEED_STRIDE * r
    return canonical_hash(d)


def build_plan(spec: CampaignSpec) -> Plan:
    """Every run of ``spec`` (and the piles to settle when ``run.settle_once``), in sweep order
    (with ``replicas``: the whole sweep once per replica, ``_replicate``)."""
    points = expand(spec.sweep)
    swept = list(spec.sweep.grid) + list(spec.sweep.zip)
    staged = []
    for p in points:
        values, changes = _values(spec, p)
        named_by = {**values, REPLICA_KEY: 0} if spec.replicas is not None else values   # {replica} in sweep.name
        staged.append((run_name(named_by, swept, spec.sweep.name, spec.scene.name, spec.source), values, changes, p))
    staged = _replicate(spec, staged)
    check_unique([s[0] for s in staged], [s[3] for s in staged], spec.sweep.name, spec.source)
    every = spec.run.restart_every   # the campaign's checkpoint interval, in every run's scene
    ckpt = {"protocol.flow.restart_every": every} if every is not None else {}
    named = [(n, v, _replace(spec.scene, {**c, **ckpt, "name": n}, p, spec.source)) for n, v, c, p in staged]
    if spec.replicas is not None:
        seen: dict = {}
        for n, _, scene in named:
            key = canonical_hash({k: v for k, v in to_dict(scene).items() if k != "name"})
            if key in seen:
                raise CampaignError("replicas.count", spec.replicas.count,
                                    f"runs {seen[key]} and {n} get the same scene (seed {scene.seed}): the replica "
                                    f"seeds (seed + {REPLICA_SEED_STRIDE} r) meet a swept seed; space the swept seeds "
                                    f"at least {REPLICA_SEED_STRIDE * spec.replicas.count} apart", spec.source)
            seen[key] = n
    piles: dict = {}
    pile_of: dict = {}
    if spec.run.settle_once:
        groups: dict = {}
        for n, v, scene in named:
            groups.setdefault(_pile_group(spec, v, scene), []).append((n, scene, v))
        for key, members in groups.items():
            first = [m for m in members if m[2].get(REPLICA_KEY, 0) == min(x[2].get(REPLICA_KEY, 0) for x in members)]
            widest = max(first, key=lambda m: m[1].container.hole)[1]
            pname = f"pile-{key[:8]}"
            ps = pile_scene(widest, widest.container.hole, name=pname)
            pile = PilePlan(pname, ps, canonical_hash({"scene": to_dict(ps), "ranks": spec.run.ranks,
                                                      "engine": spec.run.resolved_engine}),
                            tuple(m[0] for m in members))
            piles[key] = pile
            for m in members:
                pile_of[m[0]] = pile
    runs = []
    for n, v, scene in named:
        r = RunPlan(n, v, scene, spec.run, "", pile_of.get(n))
        runs.append(dataclasses.replace(r, hash=run_hash(scene, r.options_dict())))
    _check_distinct(spec, runs, [s[3] for s in staged])
    _check_transient(spec, runs)
    return Plan(tuple(runs), tuple(piles.values()))


def _check_distinct(spec: CampaignSpec, runs: list, points: list) -> None:
    """Two runs of the same scene and options would compute the same thing twice (a free variable that
    nothing uses, a repeated value): refused naming the sweep key."""
    seen: dict = {}
    for r, p in zip(runs, points):
        key = canonical_hash({"scene": {k: v for k, v in to_dict(r.scene).items() if k != "name"},
                              "options": r.options_dict()})
        if key not in seen:
            seen[key] = (r, p)
            continue
        first, q = seen[key]
        free = [k for k in p if is_free_variable(k) and p[k] != q.get(k)]
        part = lambda k: next(x for x in ("grid", "zip", "derived") if k in getattr(spec.sweep, x))  # noqa: E731
        if free:
            k = free[0]
            raise CampaignError(f"sweep.{part(k)}.{k}", getattr(spec.sweep, part(k))[k],
                                f"a free variable (not a scene key) that no derived scene key uses: runs {first.name} "
                                f"and {r.name} differ only in it and would be the same scene; sweep a scene key "
                                f"(top-level ones: {', '.join(SCENE_TOP_KEYS)}; others are dotted, e.g. container.hole), "
                                f"or use {k} in sweep.derived (e.g. seed: \"100 + {k}\")", spec.source)
        raise CampaignError("sweep", {k: v for k, v in p.items()}, f"runs {first.name} and {r.name} are the same scene "
                            "with the same options: give each combination of values once", spec.source)


def _check_transient(spec: CampaignSpec, runs: list) -> None:
    """measure.transient_steps must leave some flow to measure in every run that flows."""
    t = spec.measure.transient_steps
    if t is None:
        return
    for r in runs:
        if r.scene.protocol.flow.mode == "none":
            continue
        key, flow = (("run.flow.max_steps", spec.run.flow.max_steps) if spec.run.flow is not None
                     else ("protocol.flow.steps", r.scene.protocol.flow.steps))
        if t >= flow:
            raise CampaignError("measure.transient_steps", t, f"not shorter than {key} = {flow} (run {r.name}): no "
                                f"flow would be left to measure after the transient; lower measure.transient_steps "
                                f"or raise {key}", spec.source)
