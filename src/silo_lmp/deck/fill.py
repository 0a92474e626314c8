"""Random non-overlapping initial placement of the grains (Sec. III D).

Random sequential addition in the fill region with a cell grid: each grain
(exclusion circle = grain diameter d, so any orientation of a triangle is
overlap-free) is tried at uniform random positions until it fits. Velocities
are Gaussian with the requested rms speed and zero net momentum; triangles get
uniform random orientations. numpy's PCG64 seeded from the scene seed makes the
result the same on every machine and independent of the MPI rank count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scene.errors import SceneError
from ..scene.geometry import SiloLayout

#: attempts per grain before the fill is declared impossible
MAX_TRIES_PER_GRAIN = 2000
#: grains are placed this fraction of d apart beyond contact, so no pair starts
#: inside the WCA range (r_c) or the damping range
CLEARANCE = 0.02


@dataclass(frozen=True)
class GrainState:
    """Initial state of the grains: centres (n, 2), velocities (n, 2), angles (n,) in rad."""

    centres: np.ndarray
    velocities: np.ndarray
    angles: np.ndarray


def random_fill(layout: SiloLayout) -> GrainState:
    """Place ``grains.n`` grains at random in ``layout.fill_region`` without overlap."""
    s = layout.scene
    n = s.grains.n
    rng = np.random.default_rng(s.seed)
    xlo, xhi, ylo, yhi = layout.fill_region
    dmin = s.grains.diameter * (1.0 + CLEARANCE)
    period = (xhi - xlo) if layout.periodic_x else None
    cell = dmin
    ncx = max(1, int((xhi - xlo) / cell))
    ncy = max(1, int((yhi - ylo) / cell))
    cw, ch = (xhi - xlo) / ncx, (yhi - ylo) / ncy
    grid: dict[tuple[int, int], list[int]] = {}
    pts = np.empty((n, 2))
    placed = 0
    tries = 0
    limit = MAX_TRIES_PER_GRAIN * n
    d2 = dmin * dmin
    while placed < n:
        tries += 1
        if tries > limit:
            raise SceneError(
                "grains.n", n,
                f"only {placed} grains fit at random in the fill region ({xhi - xlo:.4g} x "
                f"{yhi - ylo:.4g}); lower protocol.fill.packing or N",
            )
        x = xlo + (xhi - xlo) * rng.random()
        y = ylo + (yhi - ylo) * rng.random()
        ix, iy = min(int((x - xlo) / cw), ncx - 1), min(int((y - ylo) / ch), ncy - 1)
        ok = True
        for jx in (ix - 1, ix, ix + 1):
            if period is not None:
                jx %= ncx
            for jy in (iy - 1, iy, iy + 1):
                for k in grid.get((jx, jy), ()):
                    dx = x - pts[k, 0]
                    if period is not None:
                        dx -= period * round(dx / period)
                    dy = y - pts[k, 1]
                    if dx * dx + dy * dy < d2:
                        ok = False
                        break
                if not ok:
                    break
            if not ok:
                break
        if ok:
            pts[placed] = (x, y)
            grid.setdefault((ix, iy), []).append(placed)
            placed += 1
    vel = rng.normal(0.0, s.protocol.fill.speed / math.sqrt(2.0), size=(n, 2))
    if n > 1:
        vel -= vel.mean(axis=0)
    angles = rng.uniform(0.0, 2.0 * math.pi, size=n) if s.grains.model == "triangle" else np.zeros(n)
    return GrainState(pts, vel, angles)


def triangle_body(spacing_rc: float, r_c: float) -> np.ndarray:
    """Body-frame disk positions (4, 2) of a triangular grain, centre of mass at 0:
    three corners at radius spacing*r_c/sqrt(3) (angles 90, 210, 330 deg), then the centre."""
    rho = spacing_rc * r_c / math.sqrt(3.0)
    ang = np.radians([90.0, 210.0, 330.0])
    corners = np.stack([rho * np.cos(ang), rho * np.sin(ang)], axis=1)
    return np.vstack([corners, [[0.0, 0.0]]])
