"""The short text a person reads at the end of ``silo-lmp run``, made from summary.json's numbers.

Every number comes from the run's summary (``RunSummary``; with ``--analyze``, also
the analysis's ``analysis.json``), formatted only: the text and the files never disagree.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..analysis.lines import series_text
from ..run_folder import RunSummary
from ..run_folder import files as F

#: where an analysis's flux came from, in words
SOURCES = {"log": "exit log", "dump": "dump"}
#: run-folder entries listed in the recap, in this order (others follow alphabetically)
FILE_ORDER = (F.SUMMARY_FILE, F.LOG_FILE, F.EXIT_LOG, F.DUMP_FILE, F.WALL_FORCES_FILE, F.SCENE_FILE)


def analysis_flux(analysis_json: str | Path) -> dict | None:
    """The flux an analysis measured: {"mean", "error" (``SeriesError.to_dict()`` of its headline
    error), "sem", "n_blocks" (the paper's block SEM), "source"} (grains per unit time),
    {"error": text} when it could not, None when the file does not exist."""
    path = Path(analysis_json)
    if not path.is_file():
        return None
    a = json.loads(path.read_text())
    source = a.get("flux_source")
    fl = a.get(f"flux_{source}", {}) if source else {}
    if "flux" in fl:
        f = fl["flux"]
        return {"mean": f["mean"], "flux_error": fl.get("flux_error"), "sem": f["sem"], "n_blocks": f["n_blocks"],
                "source": source}
    return {"error": fl.get("error", "no flux in the analysis")}


def _files(out: Path, summary: RunSummary) -> str:
    names = sorted(set(summary.files) | {F.SUMMARY_FILE},
                   key=lambda n: (FILE_ORDER.index(n) if n in FILE_ORDER else len(FILE_ORDER), n))
    dirs = sorted(p.name + "/" for p in out.iterdir() if p.is_dir()) if out.is_dir() else []
    return ", ".join(names + dirs)


#: timer sections in the end summary's time lines, in this order (others LAMMPS printed follow)
TIME_SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")


def _pct(p: float) -> str:
    return f"{p:.0f} %" if p >= 10 else f"{p:.1f} %"


def time_lines(summary: RunSummary) -> list[str]:
    """The end summary's ``time`` lines: per phase, LAMMPS's timer breakdown (share of the run loop),
    the loop time, neighbour builds per 1000 steps and dangerous builds, from summary.json's timing."""
    t = summary.timing
    if t is None:
        return []
    lines = []
    for name, ph in t.phases.items():
        if not ph.steps:
            continue   # a phase of run 0 / run 1 checks only
        head = f"  {'time' if not lines else '':<9} {name + ':':<7}"
        if not ph.breakdown_steps:
            lines.append(f"{head} {ph.loop_s:.3g} s run loop over {ph.steps} steps (no breakdown printed)")
            continue
        order = [n for n in TIME_SECTIONS if n in ph.sections_pct] + \
                [n for n in ph.sections_pct if n not in TIME_SECTIONS]
        text = f"{head} " + ", ".join(f"{n} {_pct(ph.sections_pct[n])}" for n in order)
        text += f" of {ph.loop_s:.3g} s run loop"
        rate = ph.builds_per_1000_steps
        if rate is not None:
            text += f"; {rate:.3g} neighbour builds / 1000 steps"
            text += (f", {ph.dangerous_builds} dangerous" if ph.dangerous_builds is not None
                     else ", dangerous builds not checked")
        lines.append(text)
        if ph.sampled:
            lines.append(f"{'':<19}(breakdown of {ph.breakdown_steps} of its {ph.steps} steps: LAMMPS prints it "
                         "after the last segment of each flow chunk only)")
    if lines and t.parts > 1:
        lines.append(f"{'':<19}(summed over the {t.parts} parts of the resumed run's log: each killed part up to "
                     "its last checkpoint, then the continuation)")
    return lines


def recap(summary: RunSummary, out: str | Path, flux: dict | None = None, next_command: str | None = None) -> str:
    """The end-of-run text (several lines, no trailing newline).

    ``summary``: the run's summary; ``out``: the run folder as the user gave it; ``flux``:
    ``analysis_flux(...)`` when the run was analysed; ``next_command``: what to do next.
    """
    out = Path(out)
    s = summary
    steps = s.steps
    how = f"{s.engine} engine, {s.np} rank{'s' if s.np != 1 else ''}"
    flow = s.flow
    if flow is not None and flow.state == "jammed":
        jam = f", {flow.time_to_jam:.4g} time units after the hole opened" if flow.time_to_jam is not None else ""
        lines = [f"silo-lmp run: {s.scene_name or out.name} JAMMED at step {flow.step}{jam} "
                 f"(ran {s.wall_time_s:.1f} s, {how})"]
    else:
        lines = [f"silo-lmp run: {s.scene_name or out.name} finished in {s.wall_time_s:.1f} s ({how})"]
    if s.settled is True:
        lines.append(f"  settled   at step {steps.settle}")
    elif s.settled is False:
        lines.append("  settled   NO: the pile was not at rest when the hole opened (see warnings)")
    if s.flow_steps is not None:
        text = f"  flow      steps {steps.hole_opened} to {steps.final} ({s.flow_steps} steps)"
        if s.exits is not None:
            text += f", {s.exits} exits"
        if flow is not None and flow.state != "flowing":
            text += f"; {flow.state} at step {flow.step}"
        lines.append(text)
    if flux is not None:
        if "error" in flux:
            lines.append(f"  flux      not measured: {flux['error']}")
        else:
            src = SOURCES.get(flux["source"], flux["source"])
            if flux.get("flux_error"):
                lines.append(f"  flux      {series_text(flux['mean'], flux['flux_error'])} grains per unit time, "
                             f"from the {src}")
                lines.append(f"            (the paper's block error: +- {flux['sem']:.2g}, sem of {flux['n_blocks']} "
                             "blocks)")
            else:
                lines.append(f"  flux      {flux['mean']:.4g} +- {flux['sem']:.2g} grains per unit time "
                             f"(sem of {flux['n_blocks']} blocks, from the {src})")
    lines += time_lines(s)
    lines.append(f"  files     {out}/: {_files(out, s)}")
    if s.warnings:
        lines.append(f"  warnings  {len(s.warnings)}:")
        lines += [f"    - {w}" for w in s.warnings]
    if next_command:
        lines.append(f"  next      {next_command}")
    return "\n".join(lines)
