"""The paper's parameter values for each grain model (Hirshfeld et al. 1997, Sec. III).

Reduced LJ units: epsilon = sigma = disk mass = 1; lengths in sigma, time in
sigma*sqrt(m/epsilon).
"""

from __future__ import annotations

import math

#: r_c / sigma = 2^(1/6): WCA cutoff, disk diameter and (disks) grain diameter d (Eq. 3)
WCA_CUT = 2.0 ** (1.0 / 6.0)

#: Sec. III A, circular grains
DISK = {
    "gamma_n": 100.0,
    "gamma_s": 100.0,
    "mu": 0.5,
    "gravity": 10.0,
    "rotation": True,
    "transverse": True,
    "base_spacing": 0.5,  # sigma (Sec. III B)
    "side_spacing": 1.0,  # sigma
    "settle_damping": 0.0,  # gamma_n = 100 already damps fast
}

#: Sec. III A, triangular grains (normal damping only, shape resists sliding)
TRIANGLE = {
    "gamma_n": 2.0,
    "gamma_s": 0.0,
    "mu": 0.0,
    "gravity": 1.0,
    "rotation": True,  # rigid-body rotation, Eq. (7)
    "transverse": False,
    "spacing": 1.6,  # corner-to-corner, units of r_c
    "base_spacing": WCA_CUT,  # r_c on every wall (Sec. III B)
    "side_spacing": WCA_CUT,
    # weak damping (gamma_n = 2) makes settling slow; Sec. III D allows
    # temporary viscous damping: decay time m/gamma = 10 time units per disk,
    # terminal speed m g / gamma = 10 so the fall from the fill is not slowed much
    "settle_damping": 0.1,
}

#: time step, both models (Sec. III A)
DT = 1.0e-3

#: corner spacing of a triangle in r_c must exceed this: corner disks would overlap
TRIANGLE_SPACING_MIN = 1.0
#: and must not exceed this: the centre disk (at spacing/sqrt(3)) would no longer
#: touch the corners, leaving a hole a bulk disk can enter
TRIANGLE_SPACING_MAX = math.sqrt(3.0)


def model_defaults(model: str) -> dict:
    """Defaults for grain model ``'disk'`` or ``'triangle'``."""
    return DISK if model == "disk" else TRIANGLE
