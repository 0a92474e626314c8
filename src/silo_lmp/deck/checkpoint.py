"""Deck sections: checkpoints of the flow, so that a killed run can be resumed (``silo-lmp run --resume``).

``protocol.flow.restart_every`` (docs/scenes.md): a number of steps, ``auto`` (the default,
also when unset) or ``none``. Checkpoints are written by ``write_restart`` at the end of the
flow's chunks (one jam window each, deck/flow.py), never inside a chunk: there the recycler
has just relocated its due grains (``run ... every M "silo_recycle"`` ends with the command),
the deck's loop state is three numbers (the chunk, the exit count, the kicks) and the next
chunk starts with a full LAMMPS setup, in the uninterrupted run as in the resumed one. So the
interval is rounded up to whole chunks. ``auto``: about ``RESTART_WALL_S`` of wall time apart,
from the settle phase's speed (steps per second between two ``timer`` variables); the flow
costs about as much per step as settling (the same grains and pair style).

Two restart files are written in turn (``CHECKPOINT_FILES``): the one being written is never
the only good one, so a kill during a write leaves the other intact. After each write LAMMPS
appends a ``CHECKPOINT`` line to ``CHECKPOINT_INDEX`` (``print ... append``: opened, written
and closed at once, so the line is there once the file is complete) and to the log.
"""

from __future__ import annotations

from ..run_folder.files import CHECKPOINT_FILES, CHECKPOINT_INDEX
from ..run_folder.log_lines import CHECKPOINT
from ..scene.geometry import SiloLayout
from ..scene.model import RESTART_WALL_S
from .commands import Command, If, Setting


def restart_every(layout: SiloLayout):
    """The scene's checkpoint interval: "none", "auto" or a number of steps (None = auto);
    "none" when the scene has no flow."""
    s = layout.scene
    if s.protocol.flow.mode == "none":
        return "none"
    v = s.protocol.flow.restart_every
    return "auto" if v is None else v


def writes_checkpoints(layout: SiloLayout) -> bool:
    return restart_every(layout) != "none"


def settle_timer_start() -> list[Command]:
    """Wall clock and step at the start of settling (auto checkpoints only)."""
    return [Setting("variable", ("settle_t0", "timer"), comment="wall clock at the start of settling (auto checkpoints)"),
            Setting("variable", ("settle_s0", "equal", "$(step)"))]


def settle_timer_end() -> list[Command]:
    """The settle phase's speed in steps per wall-clock second (auto checkpoints only)."""
    return [Setting("variable", ("settle_t1", "timer")),
            Setting("variable", ("settle_rate", "equal", "$((step-v_settle_s0)/ternary(v_settle_t1-v_settle_t0>1e-3,v_settle_t1-v_settle_t0,1e-3))"),
                    comment="steps per second while settling: sets the interval of auto checkpoints")]


def setup(layout: SiloLayout, resume: bool = False) -> list[Command]:
    """``ckpt_chunks``: flow chunks between checkpoints (before the flow loop); a resumed flow keeps
    the interval of the run it continues (knob resume_ckpt_chunks)."""
    every = restart_every(layout)
    if every == "none":
        return []
    if resume:
        return [Setting("variable", ("ckpt_chunks", "equal", "${resume_ckpt_chunks}"),
                        comment="checkpoints as in the run this continues: every ${resume_ckpt_chunks} flow chunks")]
    if every == "auto":
        return wall_knob(False) + [Setting("variable", ("ckpt_chunks", "equal",
                                     f"$(ternary({RESTART_WALL_S:g}*v_settle_rate>v_jam_steps,round({RESTART_WALL_S:g}*v_settle_rate/v_jam_steps),1))"),
                        comment=f"checkpoints for resuming a killed run (protocol.flow.restart_every = auto): "
                                f"about every {RESTART_WALL_S:g} s of\nwall time at the settle phase's speed, in "
                                f"whole flow chunks; written in turn to {' and '.join(CHECKPOINT_FILES)},\n"
                                f"each listed in {CHECKPOINT_INDEX} once complete")]
    return wall_knob(False) + [Setting("variable", ("ckpt_chunks", "equal", f"$(ceil({every}/v_jam_steps))"),
                    comment=f"checkpoints for resuming a killed run (protocol.flow.restart_every = {every} steps, "
                            f"in whole flow chunks);\nwritten in turn to {' and '.join(CHECKPOINT_FILES)}, each "
                            f"listed in {CHECKPOINT_INDEX} once complete")]


def at_chunk_end(layout: SiloLayout) -> list[Command]:
    """In the flow loop after chunk ${flow_i}: a checkpoint every ${ckpt_chunks} chunks (not after the last)."""
    if not writes_checkpoints(layout):
        return []
    a, b = (f.split(".") for f in CHECKPOINT_FILES)
    name = f"{a[0]}.$(floor(v_flow_i/v_ckpt_chunks)%2+1).{a[2]}"
    assert a[0] == b[0] and a[2] == b[2] and (a[1], b[1]) == ("1", "2")
    kicks = "${unjam_k}" if layout.scene.protocol.flow.unjam is not None else "0"
    line = CHECKPOINT.deck(file=name, step="$(step)", steps="${flow_steps}", start="${flow_start}",
                           jam="${jam_steps}", chunk="${flow_i}",
                           chunks="${ckpt_chunks}", exits="$(f_recycle)", kicks=kicks, wall=WALL_SO_FAR)
    return [If("$(v_flow_i%v_ckpt_chunks) == 0 && ${flow_i} < ${flow_chunks}",
               (f"write_restart {name}", "variable ckpt_wall timer", f"print '{line}' append {CHECKPOINT_INDEX}"))]


#: the run's wall time at a checkpoint, s: LAMMPS's timer (seconds since this LAMMPS started, taken once the
#: restart file is written) plus the parts before (knob resume_wall: 0 in a run from the start)
WALL_SO_FAR = "$(v_resume_wall+v_ckpt_wall:%.3f)"


def wall_knob(resume: bool) -> list[Command]:
    """``resume_wall``: the wall time of the parts a resumed run continues (0 in in.silo)."""
    if resume:
        return []   # a knob of the resume deck (set by silo-lmp run --resume)
    return [Setting("variable", ("resume_wall", "equal", 0),
                    comment="wall time of earlier parts (a resumed run continues them: deck/resume.silo)")]
