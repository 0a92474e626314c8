"""One run (or one pile) of a campaign, in the current process: the one place the campaign
calls the runner (``run_scene`` with the hooks its options need)."""

from __future__ import annotations

from pathlib import Path

from ..run_folder import RunFolder
from ..runner import run_scene
from ..runner.hooks import RunHooks
from ..runner.resume import ResumeError, last_checkpoint
from ..runner.settle_once import from_pile_hooks, settle_pile
from ..scene.model import Scene


#: the run's own progress display, written into the run's output file (DIR/state/NAME.out): plain lines
RUN_PROGRESS = "plain"


def run_one(scene: Scene, folder, options: dict, pile_folder=None, campaign: dict | None = None) -> RunFolder:
    """Run ``scene`` into ``folder`` with campaign run ``options`` (``RunPlan.options_dict``);
    ``pile_folder``: the settled pile to start from (settle once); ``campaign``: entries
    recorded as the summary's ``campaign`` entry (name, hash, options). Returns the finished ``RunFolder``
    (its typed summary is ``.summary``)."""
    hooks = RunHooks(summary={"campaign": campaign} if campaign else None)
    variables: dict = {}
    if pile_folder is not None:
        hooks = hooks.merged(from_pile_hooks(scene, pile_folder))
    if options.get("flow"):
        from ..runner.blocks import FlowBudget, budget_hooks, budget_variables

        hooks = hooks.merged(budget_hooks(scene, FlowBudget(**options["flow"])))
        variables = budget_variables()
    kw = dict(np=options["ranks"], engine=options["engine"], variables=variables, echo=False, hooks=hooks,
              progress=RUN_PROGRESS)
    if last_checkpoint(folder) is not None:
        # a run killed mid-flow (wall time, node lost; a fixed length or an error target): continue from its
        # last checkpoint; a folder that cannot be resumed (another scene or error target, a finished run, an
        # exit log that does not match) runs from zero
        try:
            return run_scene(scene, Path(folder), resume=True, **kw)
        except ResumeError:
            pass
    return run_scene(scene, Path(folder), **kw)


def run_pile(scene: Scene, folder, options: dict, campaign: dict | None = None) -> RunFolder:
    """Settle pile ``scene`` (``PilePlan.scene``) into ``folder``; returns its ``RunFolder``."""
    return settle_pile(scene, Path(folder), np=options["ranks"], engine=options["engine"],
                       summary={"campaign": campaign} if campaign else None, progress=RUN_PROGRESS)
