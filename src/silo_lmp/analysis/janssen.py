"""Janssen's saturation of the pressure with depth in a pile at rest (beyond the paper, docs/friction.md).

In a column of width W whose side walls carry part of the load by friction, the vertical stress
obeys d sigma_yy / dh = rho g - 2 mu_w K sigma_yy / W (2D: two walls per width), so

    p(h) = p_inf (1 - exp(-h / lambda)),   lambda = W / (2 mu_w K),   p_inf = rho g lambda,

for every stress proportional to sigma_yy (the wall's normal stress sigma_xx = K sigma_yy
too). Without wall friction lambda -> infinity and p(h) -> rho g h (hydrostatic).
``fit_janssen`` fits the equivalent form p = s lambda (1 - exp(-h / lambda)) with the initial
slope s = p_inf / lambda, which stays well-conditioned as lambda grows past the depth range (the
hydrostatic limit; then only a lower bound on lambda is meaningful, ``JanssenFit.saturated``).

``side_wall_profile`` is the side-wall estimate of the pressure (the paper's "direct sidewall
measurement", Figs. 10-11): the horizontal force of the grains on the side-wall disks (from a run's
``walls.lammpstrj``, scene ``outputs.wall_forces``) summed over depth strips of height ``dy`` and
divided by the wall length of the strip's disks (their number times their spacing: the plain
division by dy aliased the strips against the disk spacing, +-12 % from strip to strip with
dy = 2 d and spacing 0.891 d), averaged over both walls: sigma_xx(h), force per length (2D);
NaN in a strip without a wall disk. Depth h is measured
from the free surface (``pressure_profile.free_surface_height`` of the grain centres).
Units: those of the run (reduced: force epsilon / r_c, lengths r_c).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .dumpfile import HEADER_LINES, scan_dump
from .pressure_profile import SURFACE_STRIP_DIAMETERS, free_surface_height, wall_disk_spacing
from .wall_forces import side_wall_masks

#: lambda beyond this multiple of the deepest fitted depth cannot be told from the hydrostatic
#: line p = s h within the fit's errors (the curvature over [0, h_max] is h_max / (2 lambda))
SATURATION_DEPTHS = 3.0


def read_last_frame(path) -> tuple[int, dict]:
    """(step, columns) of the last frame of a LAMMPS text dump (arrays by column name)."""
    idx = scan_dump(path)
    k = idx.n_frames - 1
    with open(path, "rb") as fh:
        fh.seek(int(idx.offsets[k]))
        lines = [fh.readline() for _ in range(HEADER_LINES + idx.n_atoms)][HEADER_LINES:]
    data = np.loadtxt(lines, ndmin=2)
    return int(idx.steps[k]), {c: data[:, i] for i, c in enumerate(idx.columns)}


@dataclass(frozen=True)
class SideWallProfile:
    """depth h (strip centres below the free surface), p (mean of both walls), p_left, p_right,
    y_surface; strips from ``h_min`` down to the base."""

    depth: np.ndarray
    p: np.ndarray
    p_left: np.ndarray
    p_right: np.ndarray
    y_surface: float


def side_wall_profile(grains: dict, walls: dict, geometry, dy: float = 2.0) -> SideWallProfile:
    """Side-wall pressure against depth from one frame: ``grains`` (columns x, y of the grain dump),
    ``walls`` (columns x, y, type, fx of ``walls.lammpstrj``), the run's ``RunGeometry``; strips of
    height ``dy`` (length) counted down from the free surface."""
    g = geometry
    inside = (grains["x"] >= g.x_lo) & (grains["x"] <= g.x_hi)
    ys = free_surface_height(grains["x"][inside], grains["y"][inside], g.x_lo, g.x_hi,
                             SURFACE_STRIP_DIAMETERS * g.grain_diameter)
    left, right = side_wall_masks(walls, g)
    n = int(math.ceil((ys - g.base_y) / dy))
    # depth strips [k dy, (k+1) dy) below the surface
    depth = dy * (np.arange(n) + 0.5)

    def per_strip(mask):
        k = np.floor((ys - walls["y"][mask]) / dy).astype(int)
        ok = (k >= 0) & (k < n)
        force = np.bincount(k[ok], np.abs(walls["fx"][mask])[ok], n)
        count = np.bincount(k[ok], minlength=n)[:n]
        spacing = wall_disk_spacing(walls["y"][mask], dy)
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(count > 0, force / (count * spacing), np.nan)

    pl, pr = per_strip(left), per_strip(right)
    return SideWallProfile(depth, 0.5 * (pl + pr), pl, pr, float(ys))


@dataclass(frozen=True)
class JanssenFit:
    """p(h) = p_inf (1 - exp(-h / lambda)) fitted over depths [h_min, h_max]: lam (lambda), p_inf,
    slope (p_inf / lambda, the hydrostatic slope rho g K at the top), their **headline** standard
    errors (the largest of formal, scaled by sqrt(chi2/dof) when a weighted fit has it > 1, and the
    jackknife over the depth points: ``beverloo.fit_uncertainty``; all of them in ``uncertainty``,
    name -> ParamError for "slope", "lam", "p_inf"), chi2 per degree of freedom, the number of
    points, p_value (NaN without ``sigma``), warnings (p < 0.01); ``saturated``: lambda below
    SATURATION_DEPTHS h_max (else the profile is indistinguishable from a straight line and lam
    is a lower bound). The formal errors come from the fit's covariance, scaled by the residual
    variance when ``sigma`` was not given. Neighbouring depth strips of one profile are
    correlated, so the jackknife is a lower bound there."""

    lam: float
    lam_err: float
    p_inf: float
    p_inf_err: float
    slope: float
    slope_err: float
    chi2_dof: float
    n: int
    h_min: float
    h_max: float
    uncertainty: dict = field(default_factory=dict)
    p_value: float = math.nan
    warnings: tuple = ()

    @property
    def saturated(self) -> bool:
        return self.lam < SATURATION_DEPTHS * self.h_max

    def to_dict(self) -> dict:
        d = asdict(self)
        d["warnings"] = list(self.warnings)
        return {**d, "saturated": self.saturated}


def janssen(h, p_inf, lam):
    """The Janssen profile p_inf (1 - exp(-h / lam))."""
    return p_inf * -np.expm1(-np.asarray(h, float) / lam)


def fit_janssen(h, p, sigma=None, h_min: float = 0.0, h_max: float | None = None) -> JanssenFit:
    """Least-squares fit of the Janssen profile to p(h) over h_min <= h <= h_max (scipy
    ``curve_fit`` on (slope, lambda); lambda > 0). ``sigma``: standard errors of p (absolute)."""
    from scipy.optimize import curve_fit

    h, p = np.asarray(h, float), np.asarray(p, float)
    sel = (h >= h_min) & (h <= (h.max() if h_max is None else h_max)) & np.isfinite(p)
    if sigma is not None:
        sel &= np.isfinite(np.asarray(sigma, float))
    sg = None if sigma is None else np.asarray(sigma, float)[sel]
    x, y = h[sel], p[sel]
    if x.size < 3:
        raise ValueError(f"fit_janssen: {x.size} points in [{h_min}, {h_max}], need at least 3")

    def model(hh, s, lam):
        return s * lam * -np.expm1(-hh / lam)

    def fit(xx, yy, ss):
        s0 = max(np.polyfit(xx, yy, 1)[0], 1e-12)
        best = None
        for lam0 in (0.3 * xx.max(), xx.max(), 3 * xx.max(), 10 * xx.max()):
            try:
                par, cov = curve_fit(model, xx, yy, p0=(s0, lam0), sigma=ss, absolute_sigma=ss is not None,
                                     bounds=([0.0, 1e-6 * xx.max()], [np.inf, 1e6 * xx.max()]))
            except RuntimeError:
                continue
            res = np.sum(((yy - model(xx, *par)) / (1.0 if ss is None else ss)) ** 2)
            if best is None or res < best[2]:
                best = (par, cov, res)
        return best

    best = fit(x, y, sg)
    if best is None:
        raise ValueError("fit_janssen: the fit did not converge")
    (s, lam), cov, res = best
    ds, dl = np.sqrt(np.diag(cov))
    p_inf = s * lam
    # p_inf = s lam: first-order error with the covariance of (s, lam)
    var_p = (lam * ds) ** 2 + (s * dl) ** 2 + 2 * s * lam * cov[0, 1]
    dof = max(1, x.size - 2)

    def refit(m):
        b = fit(x[m], y[m], None if sg is None else sg[m])
        return None if b is None else np.array([b[0][0], b[0][1], b[0][0] * b[0][1]])

    from .beverloo import fit_uncertainty

    formal = {"slope": float(ds), "lam": float(dl), "p_inf": float(math.sqrt(max(var_p, 0.0)))}
    unc, _, pval, warn, _ = fit_uncertainty(refit, x, ("slope", "lam", "p_inf"), formal, float(res), dof,
                                            sg is not None, 3 if sg is None else 2)
    return JanssenFit(lam=float(lam), lam_err=unc["lam"].headline, p_inf=float(p_inf), p_inf_err=unc["p_inf"].headline,
                      slope=float(s), slope_err=unc["slope"].headline, chi2_dof=float(res / dof), n=int(x.size),
                      h_min=float(x.min()), h_max=float(x.max()), uncertainty=unc, p_value=pval, warnings=warn)


def hydrostatic_slope(h, p, h_min: float = 0.0, h_max: float | None = None) -> tuple[float, float]:
    """(slope, standard error) of p = a h fitted through the origin (the hydrostatic line)."""
    h, p = np.asarray(h, float), np.asarray(p, float)
    sel = (h >= h_min) & (h <= (h.max() if h_max is None else h_max)) & np.isfinite(p)
    x, y = h[sel], p[sel]
    a = float(np.dot(x, y) / np.dot(x, x))
    r = y - a * x
    err = float(math.sqrt(np.dot(r, r) / max(1, x.size - 1) / np.dot(x, x)))
    return a, err
