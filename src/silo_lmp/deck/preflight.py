"""Warnings before a run about flow that cannot happen or cannot stop (docs/stability.md).

``flow_warnings(layout)`` returns sentences naming the scene keys; the runner and
``silo-lmp deck`` print them. Lengths in the scene's unit (r_c for disks, sigma for
triangles).
"""

from __future__ import annotations

from ..scene.geometry import SiloLayout, settled_height

#: below this many grain diameters a hole jams often (Sec. II: "blockage is common for D < 4 d")
JAM_PRONE_DIAMETERS = 4.0
#: in periodic-y mode a settled pile thinner than this many grain diameters cannot stop the
#: grains that fall through the hole: they re-enter at the top and keep accelerating
PERIODIC_MIN_LAYERS = 2.0


def flow_warnings(layout: SiloLayout) -> list[str]:
    """Holes no wider than a grain (the scene refuses those no grain can pass), holes that jam
    often, and periodic-y boxes whose pile cannot stop the falling grains."""
    s = layout.scene
    g = s.grains
    mode = s.protocol.flow.mode
    out: list[str] = []
    if mode == "none":
        return out
    hole, d = s.container.hole, g.diameter
    if hole <= d:
        out.append(f"container.hole = {hole:g} <= the grain diameter d = {d:.3g}: grains pass one at a time "
                   "in a favourable orientation at best and the flow jams at once (the run reports the jam)")
    elif hole < JAM_PRONE_DIAMETERS * d:
        out.append(f"container.hole = {hole:g} is {hole / d:.2g} grain diameters: blockage is common below "
                   f"{JAM_PRONE_DIAMETERS:g} d (Sec. II); the run reports a jam if the flow stops")
    if mode == "periodic":
        layers = settled_height(s) / d
        if layers < PERIODIC_MIN_LAYERS:
            out.append(f"protocol.flow.mode = periodic with grains.n = {g.n}: the settled pile is only "
                       f"{layers:.2g} grain diameters deep, so grains that fall through the hole re-enter at the "
                       "top and keep accelerating (the energy guard will stop the run)")
    return out
