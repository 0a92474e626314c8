"""Run a campaign into a folder: plan, skip finished runs, submit the rest to Dask, keep the
index up to date, then run the set analysis.

Folder layout (docs/campaigns.md)::

    DIR/campaign.yaml     the normalised campaign (base scene with every default)
    DIR/index.json        runs, swept values, status, wall time, key results (atomic rewrites)
    DIR/runs/NAME/        one normal run folder per run (docs/CONTRACTS.md)
    DIR/piles/NAME/       settled piles (run.settle_once)
    DIR/state/            per-task files: task, result, LAMMPS screen output, running marker
    DIR/analysis/         the set analysis: tables, fits, figures, error budget

Rerunning the same command skips runs whose folder holds a complete summary of an identical
scene and options (``resume``), reruns failed or partial ones, and adds new sweep values.
A changed base scene is refused unless ``rerun_all``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path

import yaml

from ..scene.schema import differences, to_dict
from .errors import CampaignError
from .execute import execute
from .index import (ANALYSIS_DIR, CAMPAIGN_FILE, INDEX_FILE, PILES_DIR, RUNS_DIR, STATE_DIR, count,
                    new_index, write_index)
from .plan import Plan, build_plan
from .results import measure_run
from .resume import load_summary, pile_complete, run_complete
from .spec import CampaignSpec
from .eta import eta_seconds

#: seconds between two refreshes of the live view and of the running markers
POLL_S = 1.0


@dataclass
class CampaignResult:
    index: dict
    folder: Path
    analysis: dict | None

    @property
    def ok(self) -> bool:
        return all(r["status"] == "done" for r in self.index["runs"])


def prepare_folder(spec: CampaignSpec, out: Path, rerun_all: bool) -> None:
    """Create or check the campaign folder and write the normalised campaign file."""
    out.mkdir(parents=True, exist_ok=True)
    stored = out / CAMPAIGN_FILE
    if stored.is_file():
        old = yaml.safe_load(stored.read_text()) or {}
        diffs = [f"{k}: {a!r} -> {b!r}" for k, a, b in differences(old.get("scene") or {}, to_dict(spec.scene))]
        if diffs and not rerun_all:
            shown = "; ".join(diffs[:5]) + (f"; and {len(diffs) - 5} more" if len(diffs) > 5 else "")
            raise CampaignError("scene", spec.scene_file or "(inline)",
                                f"the base scene differs from the one of the campaign in {out} ({shown}): its runs "
                                "would not be comparable; rerun every run with --rerun-all, or use another --out",
                                spec.source)
    elif any(out.iterdir()):
        raise ValueError(f"--out {out}: folder is not empty and is not a campaign folder (no {CAMPAIGN_FILE}); "
                         "choose a new folder")
    tmp = stored.with_name(f".{stored.name}.tmp")
    tmp.write_text(spec.to_yaml())
    tmp.replace(stored)


def _task(spec, out: Path, kind: str, name: str, scene, options: dict, hash_: str, pile_folder=None) -> dict:
    owner = out / (PILES_DIR if kind == "pile" else RUNS_DIR)
    return {"kind": kind, "name": name, "campaign": spec.name, "folder": str(owner / name), "owner_dir": str(owner),
            "state_dir": str(out / STATE_DIR), "scene": to_dict(scene), "options": options, "hash": hash_,
            "pile_folder": str(pile_folder) if pile_folder else None}


def _entry(run, out: Path) -> dict:
    return {"name": run.name, "values": run.values, "hash": run.hash, "status": "pending",
            "folder": str(out / RUNS_DIR / run.name), "pile": run.pile.name if run.pile else None}


def _reuse(entry: dict, summary: dict) -> None:
    entry.update(status="done", reused=True, wall_time_s=summary.get("wall_time_s"),
                 attempt=(summary.get("campaign") or {}).get("attempt"))


def _record_result(entry: dict, res: dict) -> None:
    entry.update(status=res.get("status", "failed"), wall_time_s=res.get("wall_time_s"),
                 task_wall_s=res.get("task_wall_s"), attempt=res.get("attempt"), started=res.get("started"),
                 finished=res.get("finished"), host=res.get("host"), worker_pid=res.get("worker_pid"),
                 dask_worker=res.get("dask_worker"), reused=False)
    if entry["status"] == "failed":
        entry["error"] = res.get("error") or "failed"
    else:
        entry.pop("error", None)


def _measure_entry(spec: CampaignSpec, entry: dict) -> None:
    try:
        entry["result"] = measure_run(entry["name"], entry["folder"], spec.measure).key
    except (OSError, ValueError, KeyError) as exc:
        entry["result"] = {"flux_error": f"cannot measure: {exc}"}


def _eta(index: dict, plan: Plan, workers: int) -> float | None:
    done = [{**(r.get("result") or {}), "wall_time_s": r.get("wall_time_s")} for r in index["runs"]
            if r["status"] == "done" and not r.get("reused")]
    todo = []
    for r in index["runs"]:
        if r["status"] not in ("done", "failed"):
            p = plan.run(r["name"])
            b = p.options.flow
            todo.append(b.transient + b.min_blocks * b.block_steps if b else p.scene.protocol.flow.steps)
    return eta_seconds(done, todo, workers)


def compact_analysis(result: dict) -> dict:
    """What the index keeps of the set analysis: where it is, the fits, the set's error budget."""
    out = {"folder": result.get("folder")}
    if "beverloo" in result:
        out["beverloo"] = {k: {kk: v.get(kk) for kk in ("params", "errors", "error") if kk in v}
                           for k, v in result["beverloo"].items()}
    if "settle_once" in result:
        out["settle_once_saved_s"] = result["settle_once"]["estimated_saved_s"]
    eb = result.get("error_budget") or {}
    if "set_total_wall_s" in eb:
        out["predicted_set_wall_s"] = eb["set_total_wall_s"]
    return out


def run_campaign(spec: CampaignSpec, out, scheduler: str | None = None, workers: int | None = None,
                 rerun_all: bool = False, analysis: bool = True, progress: bool = True) -> CampaignResult:
    """Execute ``spec`` into folder ``out`` (see the module docstring); returns the final index.

    ``scheduler``: address of an existing Dask scheduler; else ``spec.cluster`` (dask-jobqueue)
    if set, else an embedded LocalCluster with ``workers`` workers (default cores // ranks).
    Failed runs do not stop the campaign: they are in the index with their message.
    """
    from distributed import wait

    out = Path(out).resolve()
    prepare_folder(spec, out, rerun_all)
    plan = build_plan(spec)
    index = new_index(spec.name, out, [_entry(r, out) for r in plan.runs],
                      [{"name": p.name, "hash": p.hash, "status": "pending", "folder": str(out / PILES_DIR / p.name),
                        "runs": list(p.runs)} for p in plan.piles])
    entries = {e["name"]: e for e in index["runs"]}
    piles = {p["name"]: p for p in index["piles"]}
    todo = []
    for r in plan.runs:
        e = entries[r.name]
        if not rerun_all and run_complete(e["folder"], r):
            _reuse(e, load_summary(e["folder"]))
            _measure_entry(spec, e)
        else:
            todo.append(r)
    needed = {r.pile.name for r in todo if r.pile is not None}
    for p in plan.piles:
        if p.name not in needed or (not rerun_all and pile_complete(piles[p.name]["folder"], p)):
            s = load_summary(piles[p.name]["folder"])
            piles[p.name].update(status="done" if s else "pending", reused=True,
                                 wall_time_s=(s or {}).get("wall_time_s"),
                                 settle_steps=((s or {}).get("steps") or {}).get("settle"))
    write_index(out, index)
    from ..progress import Progress

    display = Progress("auto" if progress else "off")
    reused = len(plan.runs) - len(todo)
    if reused:
        display.note(f"campaign {spec.name}: {reused} of {len(plan.runs)} runs already finished in {out} (not rerun)")
    view = display.campaign(len(todo), name=f"campaign {spec.name}") if todo else None
    n_workers = 1
    try:
        if todo:
            from .engine import campaign_client, local_workers

            n_tasks = len(todo) + sum(1 for p in plan.piles if piles[p.name]["status"] != "done")
            n_workers = local_workers(spec.run.ranks, n_tasks, workers)
            t_engine = time.perf_counter()
            with campaign_client(out, spec.run.ranks, n_tasks, scheduler, spec.cluster, workers) as client:
                index["engine"] = {"kind": "scheduler" if scheduler else (spec.cluster.kind if spec.cluster else "local"),
                                   "workers": n_workers if not (scheduler or spec.cluster) else None,
                                   "start_s": round(time.perf_counter() - t_engine, 3)}
                _submit_and_wait(spec, out, plan, todo, index, client, view, display, n_workers, wait)
                t_stop = time.perf_counter()
            index["engine"]["stop_s"] = round(time.perf_counter() - t_stop, 3)
        index["driver"]["state"] = "finished"
    except KeyboardInterrupt:
        index["driver"]["state"] = "interrupted"
        write_index(out, index)
        raise
    finally:
        if view is not None:
            view.close()
    write_index(out, index)
    result = None
    if analysis:
        from .set_analysis import analyze_set

        result = analyze_set(spec, out, index)
        index["analysis"] = compact_analysis(result)
        write_index(out, index)
    return CampaignResult(index, out, result)


def _submit_and_wait(spec, out, plan, todo, index, client, view, display, n_workers, wait) -> None:
    entries = {e["name"]: e for e in index["runs"]}
    piles = {p["name"]: p for p in index["piles"]}
    opts_pile = {"ranks": spec.run.ranks, "engine": spec.run.resolved_engine}
    pile_futs = {}
    futures = {}
    for p in plan.piles:
        if piles[p.name]["status"] == "done" or not any(r.pile is p for r in todo):
            continue
        t = _task(spec, out, "pile", p.name, p.scene, opts_pile, p.hash)
        f = client.submit(execute, t, key=f"pile-{p.name}-{time.time_ns()}", pure=False)
        pile_futs[p.name] = f
        futures[f] = ("pile", p.name)
        piles[p.name]["status"] = "queued"
    for r in todo:
        pile_arg, pile_folder = None, None
        if r.pile is not None:
            pile_folder = piles[r.pile.name]["folder"]
            pile_arg = pile_futs.get(r.pile.name) or {"status": "done", "name": r.pile.name}
        t = _task(spec, out, "run", r.name, r.scene, r.options_dict(), r.hash, pile_folder)
        f = client.submit(execute, t, pile_arg, key=f"run-{r.name}-{time.time_ns()}", pure=False)
        futures[f] = ("run", r.name)
        entries[r.name]["status"] = "queued"
    write_index(out, index)
    pending = set(futures)
    state = out / STATE_DIR
    while pending:
        try:
            done, pending = wait(pending, timeout=POLL_S, return_when="FIRST_COMPLETED")
        except TimeoutError:  # nothing finished within POLL_S
            done = set()
        changed = bool(done)
        for f in done:
            kind, name = futures[f]
            try:
                res = f.result()
            except Exception as exc:  # the worker died too often (KilledWorker), or cancelled
                res = {"status": "failed", "error": f"task lost: {type(exc).__name__}: {exc}"}
            if kind == "pile":
                p = piles[name]
                _record_result(p, res)
                p["settle_steps"] = (res.get("steps") or {}).get("settle")
                if p["status"] == "failed":
                    display.note(f"campaign {spec.name}: pile {name} failed: {res.get('error')} [{p['folder']}]")
            else:
                e = entries[name]
                if name not in view.running:
                    view.started(name)
                _record_result(e, res)
                if e["status"] == "done":
                    _measure_entry(spec, e)
                    view.finished(name)
                else:
                    display.note(f"campaign {spec.name}: run {name} failed: {e['error']} [{e['folder']}]")
                    view.failed(name)
        for e in entries.values():  # queued -> running once the run's process has started
            if e["status"] == "queued" and (state / f"{e['name']}.running").is_file():
                e["status"] = "running"
                view.started(e["name"])
                changed = True
        if changed:
            write_index(out, index)
            view.set_eta(_eta(index, plan, n_workers))



__all__ = ["CampaignResult", "INDEX_FILE", "prepare_folder", "run_campaign"]
