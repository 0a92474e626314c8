"""The paper's contact law as formulas: WCA repulsion (Eq. 3) and normal dashpot (Eq. 4).

Units: whatever consistent units the caller uses (the package's reduced units:
energies in epsilon, lengths in the scene's unit, masses in the disk mass, times
in length sqrt(m/epsilon)). Forces are epsilon/length, stiffnesses
epsilon/length^2, damping coefficients force per velocity (mass/time).

WCA, Eq. (3), for r < r_c = 2^(1/6) sigma, zero beyond:

    F(r) = 24 eps / r [ 2 (sigma/r)^12 - (sigma/r)^6 ]          (repulsive > 0)
    U(r) = 4 eps [ (sigma/r)^12 - (sigma/r)^6 ] + eps          (shifted to 0 at r_c)
    k(r) = -dF/dr = 24 eps / r^2 [ 26 (sigma/r)^12 - 7 (sigma/r)^6 ]

k(r_c) = 72 eps / r_c^2 (57.1 eps/sigma^2 for sigma = 1). A two-body contact,
linearised about a distance r, is the oscillator  m_r x'' = -k(r) x - gamma_n x'
with the reduced mass m_r = m_1 m_2 / (m_1 + m_2).
"""

from __future__ import annotations

import math
from typing import Callable

#: r_c / sigma = 2^(1/6): WCA cutoff, the paper's disk diameter (Eq. 3)
WCA_CUT = 2.0 ** (1.0 / 6.0)

#: bisection steps of ``solve_decreasing`` (halves the bracket each time: 200 reach
#: the double-precision resolution of any bracket)
BISECTION_STEPS = 200


def cutoff(sigma: float = 1.0) -> float:
    """r_c = 2^(1/6) sigma (length)."""
    return WCA_CUT * sigma


def wca_force(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """Magnitude of the Eq. (3) repulsion at centre distance r (epsilon/length); 0 beyond r_c."""
    if r <= 0:
        raise ValueError(f"r must be > 0, got {r}")
    if r >= WCA_CUT * sigma:
        return 0.0
    s6 = (sigma / r) ** 6
    return 24.0 * eps / r * (2.0 * s6 * s6 - s6)


def wca_energy(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """WCA pair energy at centre distance r, shifted to zero at r_c (epsilon); 0 beyond r_c."""
    if r <= 0:
        raise ValueError(f"r must be > 0, got {r}")
    if r >= WCA_CUT * sigma:
        return 0.0
    s6 = (sigma / r) ** 6
    return 4.0 * eps * (s6 * s6 - s6) + eps


def wca_stiffness(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """k(r) = -dF/dr of Eq. (3) at 0 < r < r_c (epsilon/length^2)."""
    if r <= 0 or r >= WCA_CUT * sigma:
        raise ValueError(f"r must be in (0, r_c = {WCA_CUT * sigma}), got {r}")
    s6 = (sigma / r) ** 6
    return 24.0 * eps / (r * r) * (26.0 * s6 * s6 - 7.0 * s6)


def contact_stiffness(eps: float = 1.0, sigma: float = 1.0) -> float:
    """k at first contact, r -> r_c: 72 eps / r_c^2 (epsilon/length^2)."""
    r_c = WCA_CUT * sigma
    return 72.0 * eps / (r_c * r_c)


def solve_decreasing(fn: Callable[[float], float], target: float, lo: float, hi: float) -> float:
    """r in [lo, hi] with fn(r) = target, for fn decreasing in r (bisection)."""
    for _ in range(BISECTION_STEPS):
        mid = 0.5 * (lo + hi)
        if fn(mid) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


#: closest distance searched by the inverse functions, in sigma (U(0.1 sigma) ~ 4e12 eps)
R_SEARCH_MIN = 0.1


def distance_at_force(force: float, eps: float = 1.0, sigma: float = 1.0,
                      r_lo: float = R_SEARCH_MIN) -> float:
    """Centre distance where the WCA repulsion equals ``force`` (length); r_lo in sigma."""
    return solve_decreasing(lambda r: wca_force(r, eps, sigma), force, r_lo * sigma, WCA_CUT * sigma)


def distance_at_energy(energy: float, eps: float = 1.0, sigma: float = 1.0,
                       r_lo: float = R_SEARCH_MIN) -> float:
    """Centre distance where the WCA energy equals ``energy`` (length): the closest approach
    of an undamped head-on contact that starts with that much relative kinetic energy."""
    return solve_decreasing(lambda r: wca_energy(r, eps, sigma), energy, r_lo * sigma, WCA_CUT * sigma)


def reduced_mass(m1: float, m2: float = math.inf) -> float:
    """m1 m2 / (m1 + m2) (mass); ``m2 = inf`` (an immobile partner, e.g. a wall disk) gives m1."""
    if math.isinf(m2):
        return m1
    return m1 * m2 / (m1 + m2)


def contact_frequency(k: float, m_r: float) -> float:
    """Undamped angular frequency sqrt(k / m_r) of a linearised contact (1/time)."""
    return math.sqrt(k / m_r)


def damping_rate(gamma: float, m_r: float) -> float:
    """gamma / m_r (1/time): the dashpot's rate in the relative coordinate."""
    return gamma / m_r


def critical_damping(k: float, m_r: float) -> float:
    """gamma_c = 2 sqrt(k m_r) (mass/time): above it a contact does not oscillate."""
    return 2.0 * math.sqrt(k * m_r)


def damping_ratio(gamma: float, k: float, m_r: float) -> float:
    """zeta = gamma / gamma_c (dimensionless); > 1 is an overdamped contact."""
    return gamma / critical_damping(k, m_r)


def linear_restitution(gamma: float, k: float, m_r: float) -> float:
    """Restitution of a linear spring-dashpot contact: exp(-pi zeta / sqrt(1 - zeta^2)),
    0 when overdamped (zeta >= 1). The WCA contact stiffens with overlap, so its true e
    rises with impact speed (docs/pair_gran_wca.md); this is the soft-contact limit."""
    z = damping_ratio(gamma, k, m_r)
    if z >= 1.0:
        return 0.0
    return math.exp(-math.pi * z / math.sqrt(1.0 - z * z))

