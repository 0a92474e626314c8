"""Beverloo fits over a set of runs (Figs. 2-6).

Model (2D Beverloo, Eq. 2): dN/dt = C (D - k d)^beta with beta = 3/2, fitted by
weighted nonlinear least squares (``scipy.optimize.curve_fit``; SciPy is a hard
dependency of MDAnalysis, so it is always installed with silo-lmp). Weights are
1/sigma^2 from the per-run standard errors; the parameter uncertainties are the
square roots of the covariance diagonal (``absolute_sigma=True`` when errors are
given, otherwise scaled by the residual variance), plus a bootstrap: parametric
(each flux redrawn from N(flux, sigma)) when errors are given, resampling runs
with replacement otherwise; fixed seed.

Holes with D/d below ``min_ratio`` (default 5, as in the paper) are excluded.
d is the grain diameter: r_c for disks, the circumscribed 2.85 r_c for triangles (docs/units.md).
Also: a free-exponent fit (C, k, beta), the exit-velocity fit
v_y = A (D - k d)^(1/2) with k fixed from the flux fit (linear in A, closed
form), the 3/2 law with k fixed (e.g. at the paper's value: how well it describes the data), and a
straight line for mean |v_x| (Fig. 4). The liquid's head law v = (c1 H + c2)^(1/2) (Fig. 8) is a
``FitResult`` too (``analysis.head``).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.optimize import curve_fit

from .defaults import MIN_RATIO, N_BOOTSTRAP  # noqa: F401  (defaults: D/d cut, bootstrap resamples)

#: relative tolerance of the D/d >= min_ratio cut (holes written with 6-7 significant digits)
RATIO_RTOL = 1e-6
#: Beverloo exponent in 2D
BEVERLOO_EXPONENT = 1.5
#: exit-velocity exponent (flux divided by the effective aperture)
VELOCITY_EXPONENT = 0.5
#: keep D - k d at least this fraction of d above zero during the fit
MARGIN = 1e-6


@dataclass(frozen=True)
class FitResult:
    """Fit parameters with 1-sigma uncertainties.

    params/errors: name -> value/standard error; cov: covariance matrix in
    ``names`` order; chi2 (weighted if errors were given), dof; included: mask
    of points used; d: grain diameter; bootstrap: name -> {"std", "lo", "hi"}
    (2.5 and 97.5 percentiles), empty if not run.
    """

    model: str
    names: tuple
    params: dict
    errors: dict
    cov: np.ndarray
    chi2: float
    dof: int
    included: np.ndarray
    d: float
    bootstrap: dict = field(default_factory=dict)

    def __getattr__(self, name):
        p = self.__dict__.get("params", {})
        if name in p:
            return p[name]
        raise AttributeError(name)

    def predict(self, D):
        D = np.asarray(D, dtype=float)
        p = self.params
        if self.model == "beverloo":
            return p["C"] * np.clip(D - p["k"] * self.d, 0, None) ** p.get("beta", BEVERLOO_EXPONENT)
        if self.model == "velocity":
            return p["A"] * np.clip(D - p["k"] * self.d, 0, None) ** VELOCITY_EXPONENT
        if self.model == "linear":
            return p["a"] + p["b"] * D
        if self.model == "torricelli":  # D is the head H here (analysis.head)
            return np.sqrt(np.clip(p["c1"] * D + p["c2"], 0, None))
        raise ValueError(self.model)

    def to_dict(self) -> dict:
        d = asdict(self)
        d["cov"] = np.asarray(self.cov).tolist()
        d["included"] = np.asarray(self.included).tolist()
        return d


def _select(D, y, err, d, min_ratio):
    D = np.asarray(D, dtype=float)
    y = np.asarray(y, dtype=float)
    if D.shape != y.shape or D.ndim != 1:
        raise ValueError("fit: D and values must be 1-D arrays of the same length")
    if err is not None:
        err = np.asarray(err, dtype=float)
        if err.shape != D.shape:
            raise ValueError("fit: errors must have the same length as D")
        if np.any(~np.isfinite(err)) or np.any(err <= 0):
            raise ValueError("fit: errors must be finite and > 0 (use None for an unweighted fit)")
    if not d > 0:
        raise ValueError(f"fit: grain diameter d must be > 0, got {d}")
    # relative slack: a hole of n d rounded in a file (e.g. 6 d to 1e-6) must not fall below the cut
    inc = (D / d >= min_ratio * (1.0 - RATIO_RTOL)) & np.isfinite(y)
    return D, y, err, inc


def _bev(beta_fixed):
    if beta_fixed is None:
        return lambda D, C, kd, beta: C * np.clip(D - kd, 1e-300, None) ** beta
    return lambda D, C, kd: C * np.clip(D - kd, 1e-300, None) ** beta_fixed


def _fit_once(D, y, err, d, beta):
    """Return (params array [C, k(, beta)], cov) for one data set."""
    b0 = BEVERLOO_EXPONENT if beta is None else beta
    pos = y > 0
    a, c = np.polyfit(D[pos], y[pos] ** (1.0 / b0), 1) if pos.sum() >= 2 else (1.0, 0.0)
    C0 = max(a, 1e-12) ** b0
    kd_max = D.min() - MARGIN * d
    kd0 = min(-c / a if a > 0 else 0.0, kd_max - 0.1 * d)
    f = _bev(beta)
    p0 = [C0, kd0] + ([b0] if beta is None else [])
    lo = [0.0, -np.inf] + ([0.05] if beta is None else [])
    hi = [np.inf, kd_max] + ([10.0] if beta is None else [])
    p, cov = curve_fit(f, D, y, p0=p0, sigma=err, absolute_sigma=err is not None, bounds=(lo, hi),
                       maxfev=20000)
    # convert kd -> k
    J = np.eye(len(p))
    J[1, 1] = 1.0 / d
    p = p.copy()
    p[1] /= d
    return p, J @ cov @ J.T


def fit_beverloo(D, flux, flux_err=None, d: float = 1.0, min_ratio: float = MIN_RATIO,
                 exponent: float | None = BEVERLOO_EXPONENT, n_bootstrap: int = N_BOOTSTRAP,
                 seed: int = 0) -> FitResult:
    """Fit dN/dt = C (D - k d)^exponent; ``exponent=None`` fits it too (free-exponent fit).

    D: hole widths (length); flux: grains/time; flux_err: standard errors (None:
    unweighted); d: grain diameter. Needs more included points than parameters.
    """
    D, y, err, inc = _select(D, flux, flux_err, d, min_ratio)
    npar = 2 if exponent is not None else 3
    need = npar if err is not None else npar + 1  # unweighted: the residuals must estimate the noise
    if inc.sum() < need:
        raise ValueError(f"fit_beverloo: {inc.sum()} holes with D/d >= {min_ratio}; need at least {need} "
                         f"({'weighted' if err is not None else 'unweighted'} fit of {npar} parameters)")
    Di, yi = D[inc], y[inc]
    ei = err[inc] if err is not None else None
    p, cov = _fit_once(Di, yi, ei, d, exponent)
    names = ("C", "k") if exponent is not None else ("C", "k", "beta")
    params = dict(zip(names, map(float, p)))
    if exponent is not None:
        params_model = {**params, "beta": exponent}
    else:
        params_model = params
    res = yi - params_model["C"] * np.clip(Di - params_model["k"] * d, 0, None) ** params_model["beta"]
    chi2 = float(np.sum((res / ei) ** 2) if ei is not None else np.sum(res**2))
    boot = {}
    if n_bootstrap:
        rng = np.random.default_rng(seed)
        samples = []
        for _ in range(n_bootstrap):
            if ei is not None:
                yb, Db, eb = yi + rng.normal(0.0, ei), Di, ei
            else:
                pick = rng.integers(0, Di.size, Di.size)
                if np.unique(Di[pick]).size < npar:
                    continue
                yb, Db, eb = yi[pick], Di[pick], None
            try:
                samples.append(_fit_once(Db, yb, eb, d, exponent)[0])
            except (RuntimeError, ValueError):
                continue
        if len(samples) >= 2:
            s = np.asarray(samples)
            for j, nm in enumerate(names):
                boot[nm] = {"std": float(s[:, j].std(ddof=1)), "lo": float(np.percentile(s[:, j], 2.5)),
                            "hi": float(np.percentile(s[:, j], 97.5)), "n": int(len(s))}
    return FitResult("beverloo", names, params_model,
                     dict(zip(names, map(float, np.sqrt(np.diag(cov))))), cov, chi2, int(inc.sum() - npar),
                     inc, float(d), boot)


def fit_fixed_k(D, flux, flux_err=None, k: float = 0.0, d: float = 1.0, min_ratio: float = MIN_RATIO,
                exponent: float = BEVERLOO_EXPONENT) -> FitResult:
    """Fit dN/dt = C (D - k d)^exponent with k fixed (e.g. the paper's k): linear least squares in C.

    Units as ``fit_beverloo``. chi2/dof (weighted when errors are given) says whether the fixed k
    describes the data; holes with D <= k d are left out.
    """
    D, y, err, inc = _select(D, flux, flux_err, d, min_ratio)
    inc &= D - k * d > 0
    if inc.sum() < 1:
        raise ValueError(f"fit_fixed_k: no holes with D/d >= {min_ratio} and D > k d")
    x = (D[inc] - k * d) ** exponent
    w = 1.0 / err[inc] ** 2 if err is not None else np.ones(inc.sum())
    C = float(np.sum(w * x * y[inc]) / np.sum(w * x * x))
    chi2 = float(np.sum(w * (y[inc] - C * x) ** 2))
    dof = int(inc.sum() - 1)
    var = 1.0 / np.sum(w * x * x) if err is not None else (chi2 / dof if dof > 0 else np.nan) / np.sum(x * x)
    return FitResult("beverloo", ("C",), {"C": C, "k": float(k), "beta": float(exponent)},
                     {"C": float(np.sqrt(var))}, np.array([[var]]), chi2, dof, inc, float(d))


def fit_exit_velocity(D, vy, vy_err=None, k: float = 0.0, d: float = 1.0, min_ratio: float = MIN_RATIO) -> FitResult:
    """Fit v_y = A (D - k d)^(1/2) with k fixed (from the flux fit); weighted linear least squares in A.

    vy: mean exit vertical velocity per run (length/time; negative = downward, A then < 0).
    """
    D, y, err, inc = _select(D, vy, vy_err, d, min_ratio)
    inc &= D - k * d > 0
    if inc.sum() < 1:
        raise ValueError(f"fit_exit_velocity: no holes with D/d >= {min_ratio} and D > k d")
    x = np.sqrt(D[inc] - k * d)
    w = 1.0 / err[inc] ** 2 if err is not None else np.ones(inc.sum())
    A = float(np.sum(w * x * y[inc]) / np.sum(w * x * x))
    res = y[inc] - A * x
    chi2 = float(np.sum(w * res**2))
    dof = int(inc.sum() - 1)
    if err is not None:
        var = 1.0 / np.sum(w * x * x)
    else:
        var = (chi2 / dof if dof > 0 else np.nan) / np.sum(x * x)
    return FitResult("velocity", ("A",), {"A": A, "k": float(k)}, {"A": float(np.sqrt(var))},
                     np.array([[var]]), chi2, dof, inc, float(d))


def fit_linear(D, y, err=None, d: float = 1.0, min_ratio: float = MIN_RATIO) -> FitResult:
    """Straight line y = a + b D over holes with D/d >= min_ratio (Fig. 4: mean |v_x| against D)."""
    D, y, err, inc = _select(D, y, err, d, min_ratio)
    if inc.sum() < 2:
        raise ValueError(f"fit_linear: need >= 2 holes with D/d >= {min_ratio}")
    w = 1.0 / err[inc] ** 2 if err is not None else np.ones(inc.sum())
    X = np.column_stack([np.ones(inc.sum()), D[inc]])
    WX = X * w[:, None]
    cov = np.linalg.inv(X.T @ WX)
    p = cov @ (WX.T @ y[inc])
    res = y[inc] - X @ p
    chi2 = float(np.sum(w * res**2))
    dof = int(inc.sum() - 2)
    if err is None:
        cov = cov * (chi2 / dof if dof > 0 else np.nan)
    return FitResult("linear", ("a", "b"), {"a": float(p[0]), "b": float(p[1])},
                     {"a": float(np.sqrt(cov[0, 0])), "b": float(np.sqrt(cov[1, 1]))}, cov, chi2, dof, inc, float(d))
