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
from .spec import CampaignSpec, RunPolicy
from .sweeps import expand, is_free_variable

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


def build_plan(spec: CampaignSpec) -> Plan:
    """Every run of ``spec`` (and the piles to settle when ``run.settle_once``), in sweep order."""
    points = expand(spec.sweep)
    swept = list(spec.sweep.grid) + list(spec.sweep.zip)
    staged = []
    for p in points:
        values, changes = _values(spec, p)
        staged.append((run_name(values, swept, spec.sweep.name, spec.scene.name, spec.source), values, changes, p))
    check_unique([s[0] for s in staged], points, spec.sweep.name, spec.source)
    every = spec.run.restart_every   # the campaign's checkpoint interval, in every run's scene
    ckpt = {"protocol.flow.restart_every": every} if every is not None else {}
    named = [(n, v, _replace(spec.scene, {**c, **ckpt, "name": n}, p, spec.source)) for n, v, c, p in staged]
    piles: dict = {}
    pile_of: dict = {}
    if spec.run.settle_once:
        groups: dict = {}
        for n, _, scene in named:
            groups.setdefault(canonical_hash(pile_key_dict(scene)), []).append((n, scene))
        for key, members in groups.items():
            widest = max(members, key=lambda m: m[1].container.hole)[1]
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
    return Plan(tuple(runs), tuple(piles.values()))
