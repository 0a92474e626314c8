"""Head-on two-disk collisions with ``pair_style gran/wca``: restitution coefficient.

Reduced LJ units throughout: epsilon = sigma = disk mass = 1, time in
sigma*sqrt(m/epsilon), velocities in sigma/time.
"""

from __future__ import annotations

from dataclasses import dataclass

from .lmp import new_lammps

#: r_c / sigma = 2^(1/6): WCA cutoff and the paper's disk diameter (Eq. 3)
WCA_CUT = 2.0 ** (1.0 / 6.0)
#: initial surface gap between the disks (sigma); small so the contact starts at once
START_GAP = 0.02


@dataclass(frozen=True)
class Collision:
    """Outcome of one head-on collision.

    impact_speed: approach speed |v_1 - v_2| before contact (sigma/time).
    restitution: separation speed / impact speed; 0 when the disks never
        separate within the time limit (overdamped contact).
    separated: whether the centres reached r_c again before the time limit.
    contact_time: time spent with r < r_c (time units); the limit if not separated.
    min_distance: closest approach of the centres (sigma).
    """

    impact_speed: float
    restitution: float
    separated: bool
    contact_time: float
    min_distance: float


def head_on(
    impact_speed: float,
    gamma_n: float,
    epsilon: float = 1.0,
    dt: float = 1.0e-3,
    max_time: float = 20.0,
    chunk: int = 20,
) -> Collision:
    """Collide two unit-mass disks head-on in LAMMPS and measure the restitution.

    The disks approach along x with relative speed ``impact_speed``; only the
    normal force acts (no tangential velocity, so Eqs. 5-6 vanish). The run
    stops when the centres are back at r_c (separated) or after ``max_time``.
    """
    if impact_speed <= 0:
        raise ValueError(f"impact_speed must be > 0, got {impact_speed}")
    lmp = new_lammps()
    try:
        x0 = 0.5 * (WCA_CUT + START_GAP)
        half = 0.5 * impact_speed
        lmp.commands_list(
            [
                "dimension 2",
                "units lj",
                "atom_style sphere",
                "atom_modify map array",
                "boundary f f p",
                "comm_modify vel yes",
                "region box block -10 10 -10 10 -0.5 0.5",
                "create_box 1 box",
                f"create_atoms 1 single {-x0} 0 0",
                f"create_atoms 1 single {x0} 0 0",
                f"set atom 1 vx {half} diameter {WCA_CUT} mass 1.0",
                f"set atom 2 vx {-half} diameter {WCA_CUT} mass 1.0",
                "pair_style gran/wca",
                f"pair_coeff 1 1 {epsilon} 1.0 {gamma_n} 0.0 0.0",
                "fix nve all nve/sphere disc",
                "fix 2d all enforce2d",
                f"timestep {dt}",
                "variable r equal x[2]-x[1]",
                "variable vrel equal vx[2]-vx[1]",
                "run 0 post no",
            ]
        )
        t = 0.0
        rmin = lmp.extract_variable("r")
        touched = False
        t_in = None
        while t < max_time:
            lmp.command(f"run {chunk} pre no post no")
            t += chunk * dt
            r = lmp.extract_variable("r")
            rmin = min(rmin, r)
            if r < WCA_CUT and not touched:
                touched, t_in = True, t
            if touched and r >= WCA_CUT:
                v_out = lmp.extract_variable("vrel")
                return Collision(impact_speed, v_out / impact_speed, True, t - t_in, rmin)
        return Collision(impact_speed, 0.0, False, t - (t_in or 0.0), rmin)
    finally:
        lmp.close()
