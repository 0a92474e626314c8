"""Deck sections: dumps and restart files, only when the scene asks for them."""

from __future__ import annotations

from ..scene.geometry import SiloGeometry
from .commands import Blank, Command, Compute, Setting

DUMP_ID = "silo"
#: dump column name -> LAMMPS dump custom attribute(s)
COLUMN_MAP = {
    "omegaz": ("omegaz",),
    "stress": ("c_sa[1]", "c_sa[2]", "c_sa[4]"),
}


def _dump(geom: SiloGeometry) -> list[Command]:
    d = geom.scene.outputs.dump
    attrs: list[str] = []
    for c in d.columns:
        attrs += COLUMN_MAP.get(c, (c,))
    cmds: list[Command] = [Blank(comment="dump of the grains (walls and plug excluded)")]
    if "stress" in d.columns:
        cmds.append(Compute("sa", "grains", "stress/atom", ("NULL",),
                            comment="per-atom stress*volume (virial, Sec. IV: Figs. 9-12): xx yy xy"))
    cmds += [
        Setting("dump", (DUMP_ID, "grains", "custom", d.every, d.file, *attrs)),
        Setting("dump_modify", (DUMP_ID, "sort", "id")),
    ]
    return cmds


def dumps_before_settle(geom: SiloGeometry) -> list[Command]:
    d = geom.scene.outputs.dump
    return _dump(geom) if d is not None and "settle" in d.phases else []


def dumps_before_flow(geom: SiloGeometry) -> list[Command]:
    """Start, keep or stop the dump when the flow begins; restart files during the flow."""
    s = geom.scene
    d = s.outputs.dump
    cmds: list[Command] = []
    if d is not None:
        in_settle, in_flow = "settle" in d.phases, "flow" in d.phases
        if in_flow and not in_settle:
            cmds += _dump(geom)
        elif in_settle and not in_flow:
            cmds.append(Setting("undump", (DUMP_ID,)))
    if s.outputs.restart is not None and s.protocol.flow.mode != "none":
        cmds.append(Setting("restart", (s.outputs.restart.every, s.outputs.restart.file),
                            comment="restart files during the flow"))
    return cmds
