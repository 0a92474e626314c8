"""Time-step stability criterion and the run-time overlap guard (docs/scenes.md).

Velocity Verlet integrates a harmonic oscillator of angular frequency omega
stably only for dt < 2/omega. A contact of the paper's disks is a stiff WCA
spring (Eq. 3) plus a linear dashpot (Eq. 4): its linearised equation for the
pair separation is  m_r x'' = -k x - gamma_n x',  with m_r the reduced mass.
Its eigenvalues satisfy |lambda| <= sqrt(k/m_r) + gamma_n/m_r, so we require

    dt < dt_max = 2 / omega_max,   omega_max = sqrt(k(r_min)/m_r) + gamma_n/m_r

with m_r = m/2 (two disks: the smallest reduced mass of a disk-disk contact)
and k(r) = -dF/dr of Eq. (3) at the closest approach r_min expected in the
run: the smaller of (a) where the WCA force equals LOAD_SAFETY times the weight
of a grain column of the full fill height resting on one contact, and (b)
where the WCA energy equals the kinetic energy of a grain falling freely from
the top of the fill onto the base (undamped, a conservative bound).

Run-time guard: the deck halts if any pair comes closer than the distance
where the WCA energy is GUARD_ENERGY_FACTOR times that impact energy.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

from ..scene.errors import SceneError
from ..scene.geometry import BASE_Y, SiloGeometry

#: static-load safety factor: arching concentrates stress on some contacts
LOAD_SAFETY = 3.0
#: warn when dt is above this fraction of dt_max
WARN_FRACTION = 0.9
#: overlap guard: halt when the pair energy exceeds this multiple of the impact energy
GUARD_ENERGY_FACTOR = 10.0


def wca_force(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """Magnitude of the Eq. (3) force at separation r (r < r_c), epsilon/length."""
    sr6 = (sigma / r) ** 6
    return 24.0 * eps * sr6 * (2.0 * sr6 - 1.0) / r


def wca_stiffness(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """k(r) = -dF/dr of Eq. (3), epsilon/length^2."""
    s = sigma
    return 24.0 * eps * (26.0 * s**12 / r**14 - 7.0 * s**6 / r**8)


def wca_energy(r: float, eps: float = 1.0, sigma: float = 1.0) -> float:
    """WCA pair energy shifted to zero at r_c, epsilon."""
    sr6 = (sigma / r) ** 6
    return 4.0 * eps * (sr6 * sr6 - sr6) + eps


def _solve_decreasing(fn, target: float, lo: float, hi: float) -> float:
    """r in [lo, hi] with fn(r) = target for fn decreasing in r (bisection)."""
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if fn(mid) > target:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class Stability:
    """Stability numbers of a scene (reduced units)."""

    r_min_load: float
    r_min_impact: float
    r_min: float
    stiffness: float
    omega_spring: float
    damping_rate: float
    omega_max: float
    dt_max: float
    guard_distance: float
    impact_energy: float


def analyse(geom: SiloGeometry) -> Stability:
    """The criterion of the module docstring for the scene of ``geom``."""
    s = geom.scene
    g = s.grains
    eps, sig = g.epsilon, g.sigma
    m_r = 0.5 * g.mass
    height = geom.fill_region[3] - BASE_Y
    load = LOAD_SAFETY * (g.n * g.grain_mass * s.gravity * g.diameter / s.container.width)
    r_small = 0.3 * sig
    r_load = _solve_decreasing(lambda r: wca_force(r, eps, sig), load, r_small, g.r_c)
    e_imp = g.grain_mass * s.gravity * height  # m g h of one grain falling the fill height
    r_imp = _solve_decreasing(lambda r: wca_energy(r, eps, sig), e_imp, r_small, g.r_c)
    r_min = min(r_load, r_imp)
    k = wca_stiffness(r_min, eps, sig)
    w_k = math.sqrt(k / m_r)
    w_d = g.gamma_n / m_r
    w = w_k + w_d
    guard = s.protocol.guards.min_distance
    if guard is None:
        guard = _solve_decreasing(lambda r: wca_energy(r, eps, sig), GUARD_ENERGY_FACTOR * e_imp,
                                  0.1 * sig, g.r_c)
    return Stability(r_load, r_imp, r_min, k, w_k, w_d, w, 2.0 / w, guard, e_imp)


def check_timestep(geom: SiloGeometry, strict: bool = True) -> Stability:
    """Refuse (SceneError on ``dt``) if dt >= dt_max; warn if dt > WARN_FRACTION dt_max."""
    st = analyse(geom)
    dt = geom.scene.dt
    msg = (
        f"velocity-Verlet needs dt < 2/omega_max = {st.dt_max:.3g} (omega_max = "
        f"sqrt(k/m_r) + gamma_n/m_r = {st.omega_spring:.4g} + {st.damping_rate:.4g}, WCA stiffness "
        f"k = {st.stiffness:.4g} at the closest expected approach r = {st.r_min:.4g}, r_c = {geom.scene.grains.r_c:.4g})"
    )
    if dt >= st.dt_max:
        if strict:
            raise SceneError("dt", dt, msg)
        warnings.warn(f"dt = {dt:g} is unstable: {msg}", RuntimeWarning, stacklevel=2)
    elif dt > WARN_FRACTION * st.dt_max:
        warnings.warn(f"dt = {dt:g} is within {100 * (1 - WARN_FRACTION):.0f}% of the stability "
                      f"limit: {msg}", RuntimeWarning, stacklevel=2)
    return st
