"""Deck sections: run-length knobs, system set-up, interactions (Eqs. 3-6)."""

from __future__ import annotations

from ..scene.geometry import SiloLayout
from .commands import Blank, Command, Fix, Group, NeighExclude, PairCoeff, Setting, Variable
from .datafile import GRAIN_TYPE, PLUG_TYPE, WALL_TYPE
from .flow import jam_steps
from .knobs import DECK_DIR_KNOB, KNOBS

from ..run_folder.files import DATA_FILE, MOLECULE_FILE

#: neighbour skin in units of sigma (rendered as SKIN * grains.sigma)
SKIN = 0.3


def knobs(layout: SiloLayout) -> list[Command]:
    """index variables a user (or test) may override with ``lmp -var NAME VALUE``."""
    s = layout.scene
    st, fl = s.protocol.settle, s.protocol.flow
    values = {"settle_chunk": st.chunk, "settle_max_chunks": st.max_chunks, "settle_strict": 1,
              "flow_steps": fl.steps}
    if fl.mode != "none":
        values["jam_steps"] = jam_steps(layout)  # no exit for this many steps = jammed (deck/flow.py)
    return [
        Blank(comment="run-length knobs (override with: lmp -var NAME VALUE -in in.silo)"),
        Variable(DECK_DIR_KNOB, "index", "."),
        *[Variable(name, "index", values[name]) for name in KNOBS if name in values],
    ]


def system(layout: SiloLayout) -> list[Command]:
    s = layout.scene
    g = s.grains
    bx = "p" if layout.periodic_x else "f"
    # single pass parks exited grains in rows below the silo (docs/recycler.md):
    # the box follows them down (shrink-wrapped with a minimum)
    by = "p" if layout.periodic_y else ("m" if s.protocol.flow.mode == "single" else "f")
    cmds: list[Command] = [
        Blank(comment=f"system: 2D, reduced units (Sec. III D): epsilon = m = 1, sigma = {g.sigma:.6g}, "
              f"r_c = {g.r_c:.6g}\n(length unit: r_c for disks, sigma for triangles)"),
        Setting("units", ("lj",)),
        Setting("dimension", (2,)),
        Setting("atom_style", ("sphere",)),
        Setting("atom_modify", ("map", "array")),
        Setting("boundary", (bx, by, "p")),
        Setting("processors", ("*", 1, 1), comment="split along x only: grains sit at the bottom of a silo"),
    ]
    if g.model == "triangle":
        cmds.append(Fix("mol", "all", "property/atom", ("mol", "ghost", "yes"),
                        comment="molecule id = triangular grain id (ghosts need it for the exclusion)"))
        cmds.append(Setting("read_data", ("${deck_dir}/" + DATA_FILE, "fix", "mol", "NULL", "Molecules")))
    else:
        cmds.append(Setting("read_data", ("${deck_dir}/" + DATA_FILE,)))
    cmds += [
        Setting("set", ("type", "*", "mass", g.mass), comment="unit disk mass for grains and walls"),
        Group("grains", ("type", GRAIN_TYPE)),
        Group("walls", ("type", WALL_TYPE)),
        Group("plug", ("type", PLUG_TYPE)),
        Setting("timestep", (s.dt,)),
    ]
    return cmds


def interactions(layout: SiloLayout) -> list[Command]:
    s = layout.scene
    g = s.grains
    gamma_s = g.gamma_s if g.transverse else 0.0
    mu = g.mu if g.transverse else 0.0
    skin = SKIN * g.sigma
    friction = g.friction_kt is not None
    if friction:
        forces = ("Eq. (3) WCA repulsion, Eq. (4) normal damping, Eqs. (5)-(6) transverse damping\n"
                  "plus static friction (beyond the paper): tangential spring k_t, capped by mu")
    elif gamma_s > 0.0 and mu > 0.0:
        forces = "Eq. (3) WCA repulsion, Eq. (4) normal damping, Eqs. (5)-(6) transverse damping"
    else:
        forces = "Eq. (3) WCA repulsion and Eq. (4) normal damping only (no transverse force)"
    cmds: list[Command] = [
        Blank(comment=f"interactions: {forces};\nwall disks are identical to grain disks (Sec. III B)"),
        Setting("pair_style", ("gran/wca", "friction", g.friction_kt) if friction else ("gran/wca",)),
        PairCoeff("*", "*", (g.epsilon, g.sigma, g.gamma_n, gamma_s, mu)),
        Setting("neighbor", (skin, "bin")),
        Setting("neigh_modify", ("delay", 0, "every", 1, "check", "yes")),
        NeighExclude("type", (WALL_TYPE, WALL_TYPE), comment="walls never interact with each other"),
        NeighExclude("type", (WALL_TYPE, PLUG_TYPE)),
        NeighExclude("type", (PLUG_TYPE, PLUG_TYPE)),
    ]
    if g.model == "triangle":
        cmds.append(NeighExclude("molecule/intra", ("grains",),
                                 comment="disks of one rigid grain do not interact (Sec. III A)"))
        cut = g.diameter + g.r_c + skin
        cmds.append(Setting("comm_modify", ("vel", "yes", "cutoff", cut),
                            comment="ghosts carry velocities (Eq. 4); cutoff >= body extent + r_c + skin"))
    else:
        cmds.append(Setting("comm_modify", ("vel", "yes"), comment="ghosts carry velocities (Eqs. 4-6)"))
    return cmds
