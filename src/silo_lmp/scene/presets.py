"""Built-in scenes."""

from __future__ import annotations

from .model import Container, Dump, Flow, Grains, Outputs, Protocol, Scene

#: flow steps of the default scene: about a minute on one core (blocks of 1e4 steps, Sec. III D) of this machine
DEFAULT_FLOW_STEPS = 60000
#: dump interval of the default scene (steps): 60 flow frames for the kinetic-energy and
#: packing maps (Figs. 14-15) and the trajectory figures, ~10 MB
DEFAULT_DUMP_EVERY = 1000


def default_scene() -> Scene:
    """The paper's circular-grain silo (Sec. IV A): N = 3000 disks, W = 50 d, D = 10 d
    (d = r_c = 1, the paper's unit of length for disks, Sec. III D), granular walls, continuous feed; a short flow run (DEFAULT_FLOW_STEPS) dumped every
    DEFAULT_DUMP_EVERY steps (default columns: positions, velocities, spin)."""
    return Scene(
        name="default_disks_D10_W50_N3000",
        grains=Grains(model="disk", n=3000),
        container=Container(width=50.0, hole=10.0),
        protocol=Protocol(flow=Flow(mode="recycle", steps=DEFAULT_FLOW_STEPS)),
        outputs=Outputs(thermo=1000, dump=Dump(every=DEFAULT_DUMP_EVERY)),
    ).normalised()
