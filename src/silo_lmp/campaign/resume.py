"""Is a run (or pile) folder finished work for this campaign? (Resume without recomputing.)

A run is finished when its folder holds a complete summary.json (settled, the flow it asked
for, the exit log its flow mode writes) whose recorded campaign hash equals the planned one
and equals the hash recomputed from the summary's own normalised scene and options; a pile
when its summary records the pile and the settled state is there.
"""

from __future__ import annotations

from pathlib import Path

from ..run_folder import RunFolder, RunSummary, SummaryError
from ..runner.settle_once import PILE_DATA
from .plan import PilePlan, RunPlan, run_hash


def load_summary(folder) -> RunSummary | None:
    """The run's typed summary, None if it has none (or an unreadable one)."""
    rf = RunFolder(folder)
    if not rf.has_summary:
        return None
    try:
        return rf.summary
    except SummaryError:
        return None


def run_complete(folder, run: RunPlan) -> bool:
    s = load_summary(folder)
    if not s:
        return False
    try:
        if s.campaign.get("hash") != run.hash or run_hash_of_summary(s) != run.hash:
            return False
        if not s.settled:
            return False
        if run.options.flow is not None:
            if s.flow_budget is None:
                return False
        elif s.flow_mode != "none" and s.steps.final - s.steps.hole_opened < s.flow_steps_asked:
            return False
        if s.writes_exit_log and not RunFolder(folder).exit_log.is_file():
            return False
        return True
    except (KeyError, TypeError):
        return False


def run_hash_of_summary(s: RunSummary) -> str | None:
    """The run hash recomputed from a summary's normalised scene and recorded options."""
    from ..scene import scene_from_dict

    try:
        return run_hash(scene_from_dict(s.scene), s.campaign["options"])
    except (KeyError, TypeError, ValueError):
        return None


def pile_complete(folder, pile: PilePlan) -> bool:
    s = load_summary(folder)
    if not s or s.pile is None or not s.settled:
        return False
    return s.campaign.get("hash") == pile.hash and (Path(folder) / PILE_DATA).is_file()
