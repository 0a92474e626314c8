"""Time-series statistics: the error of a time average, block averages, start of steady state.

Every error of a time average in silo-lmp comes from ``series_error`` (docs/statistics.md, the
methods page, has the formulas and references):

* **Blocking** (Flyvbjerg & Petersen, J. Chem. Phys. 91, 461 (1989)): pairs of neighbouring
  samples are averaged again and again; at level k the series has n_k samples (blocks of 2^k)
  and the naive standard error of its samples is SE_k. The plateau level is chosen automatically
  by Jonsson's M-test (Phys. Rev. E 98, 043304 (2018)): the first level j from which on no level's
  lag-1 autocorrelation is significant (M_j = sum_{k>=j} n_k rho_k^2 below the 99 % quantile of
  chi2). Written here (20 lines): no maintained package has it; pyblock's Lee-Needs-Drummond
  criterion B^3 > 2 N (SE_k / SE_0)^4 stops at the dip of the blocking curve of an anticorrelated
  series (the flux counted in fine bins is: exits are more regular than Poisson), before coarser,
  positively correlated levels (docs/statistics.md).
* **Integrated autocorrelation time** tau = 1 + 2 sum_t rho(t) (in samples; the statistical
  inefficiency of Chodera's convention, tau = (1 + phi) / (1 - phi) for an AR(1) series), with
  Sokal's automatic window (the smallest M with M >= 5 tau(M)), with ``emcee.autocorr``; its
  standard error of the mean is s sqrt(tau / N).
* The **headline error** is the larger of the two; g = (error / (s / sqrt(N)))^2 and the effective
  number of samples n_eff = N / g. Below ``MIN_EFFECTIVE_SAMPLES`` effective samples, or without
  a blocking plateau, the error is flagged unreliable (``SeriesError.reliable``).

Also:

* **Block average** (the paper's protocol, Sec. III D): the series is cut into ``n_blocks``
  contiguous blocks; we report the mean of the block means, their sample standard deviation
  (ddof = 1, the paper's "standard deviation over ten blocks") and std / sqrt(n_blocks). Kept as
  the paper's number; the headline error is ``series_error``'s.
* **Start of steady state** (Chodera, JCTC 12, 1799 (2016), "automated equilibration
  detection"): for each candidate start t0 compute the statistical inefficiency g of the series
  from t0 on (``statistical_inefficiency``: g = 1 + 2 sum_t (1 - t/N) C(t), the sum stopped at the
  first t with C(t) <= 0, as in pymbar's timeseries module; used here only for this scan, where a
  transient shows up as a long positive correlation) and keep the t0 that maximises
  (N - t0) / g(t0). The alternative ``method="mser"`` (MSER-5: White, Simulation 69, 323 (1997);
  Spratt 1998) averages the series in batches of 5 samples and picks the batch start d minimising
  var(b[d:]) / (n_b - d) over the first half of the batches; t0 = 5 d.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from .defaults import PAPER_BLOCK_STEPS, PAPER_N_BLOCKS  # noqa: F401  (the paper's blocks, Sec. III D)
#: MSER searches the start of steady state in the first half of the series only (White 1997)
MSER_MAX_FRACTION = 0.5
#: MSER-5 batch size (White's recommendation)
MSER_BATCH = 5
#: Chodera's equilibration scan also stops while at least this many samples remain
MIN_TAIL = 5


#: below this many effective samples an error is flagged unreliable (issue 20; the error of an
#: error from n_eff samples is about 1 / sqrt(2 n_eff), 22 % at 10)
MIN_EFFECTIVE_SAMPLES = 10
#: Sokal's window constant: the autocorrelation sum stops at the smallest M >= SOKAL_C tau(M)
#: (Sokal 1997; emcee's default)
SOKAL_C = 5.0
#: the autocorrelation time is itself well estimated when the series is longer than this many tau
#: (emcee's default tolerance; below it, a note, and blocking usually dominates)
IAT_TOLERANCE = 50
#: fewest samples for which ``series_error`` gives an error
MIN_SERIES = 4


@dataclass(frozen=True)
class SeriesError:
    """The error of the mean of a correlated time series (``series_error``; docs/statistics.md).

    mean: sample mean; error: headline standard error of the mean, the larger of
    ``error_blocking`` and ``error_autocorr`` (units of the data); method: which one
    ("blocking" or "autocorrelation"; "constant" for a series without spread, "none" when too
    short; a constant series has error 0 and is flagged unreliable); n: samples; n_eff: effective samples N / g; g: N / n_eff = (error / (s / sqrt(N)))^2
    (1 for independent samples; < 1 for an anticorrelated series); tau: integrated
    autocorrelation time (samples, 1 + 2 sum rho, Sokal's window); g_blocking: the blocking
    estimate's (SE_plateau / SE_0)^2; block_plateau: blocking level k of the plateau (blocks of
    2^k samples; None if Jonsson's test rejects every level); plateau_blocks: blocks at
    that level; std: sample standard deviation of the series (ddof = 1); reliable: n_eff >=
    MIN_EFFECTIVE_SAMPLES and a plateau was found; notes: why not, in words; sample_time: time
    per sample (time units, None if not a time series on a grid).
    """

    mean: float
    error: float
    method: str
    n: int
    n_eff: float
    g: float
    tau: float
    g_blocking: float
    error_blocking: float
    error_autocorr: float
    block_plateau: int | None
    plateau_blocks: int | None
    std: float
    reliable: bool
    notes: tuple = ()
    sample_time: float | None = None

    @property
    def rel_error(self) -> float:
        """error / |mean| (inf for a zero mean)."""
        return self.error / abs(self.mean) if self.mean else math.inf

    def to_dict(self) -> dict:
        d = asdict(self)
        d["notes"] = list(self.notes)
        return d


def _autocorr_time(x: np.ndarray) -> float:
    """Integrated autocorrelation time of ``x`` (samples), emcee's FFT estimator with Sokal's window."""
    from emcee.autocorr import integrated_time

    # tol = 0: never raise for short series (the caller judges and notes it, IAT_TOLERANCE)
    return float(integrated_time(x, c=SOKAL_C, tol=0, quiet=True)[0])


#: Jonsson's M-test: the blocked series counts as uncorrelated when M_j is below this quantile of
#: chi2 with as many degrees of freedom as levels tested (Jonsson 2018: 0.99)
BLOCKING_CONFIDENCE = 0.99
#: coarsest blocking level used: at least this many blocks (a lag-1 autocorrelation from fewer
#: is not approximately normal, and the chi2 test needs it)
MIN_BLOCKS_TESTED = 8
#: the blocking error is the largest SE over the plateau level and every coarser level that still
#: has at least this many blocks (the SE of a level from n blocks is itself uncertain by
#: 1/sqrt(2(n - 1)), 18 % at 16): a curve that still rises past the detected plateau has not
#: reached it (docs/statistics.md, "Reading the plateau")
MIN_PLATEAU_BLOCKS = 16


def _blocking(x: np.ndarray):
    """(SE at the plateau, plateau level or None, blocks there): Flyvbjerg-Petersen reblocking
    with Jonsson's automatic plateau (PRE 98, 043304 (2018); docs/statistics.md).

    Level k: the series averaged in pairs k times (an odd last sample dropped), n_k samples,
    variance s_k^2 (ddof = 1), lag-1 autocorrelation rho_k. M_j = sum_{k >= j} n_k rho_k^2 is
    chi2 with (levels - j) degrees of freedom if no level from j on is correlated; the plateau is
    the first j with M_j below its BLOCKING_CONFIDENCE quantile, the error s_j / sqrt(n_j).
    """
    from scipy.stats import chi2

    levels = []   # (n_k, SE_k, rho_k)
    y = x
    while y.size >= MIN_BLOCKS_TESTED:
        dy = y - y.mean()
        var = float(np.dot(dy, dy))
        rho = float(np.dot(dy[:-1], dy[1:]) / var) if var > 0 else 0.0
        levels.append((int(y.size), math.sqrt(var / (y.size - 1) / y.size), rho))
        h = y.size // 2
        y = 0.5 * (y[: 2 * h : 2] + y[1 : 2 * h : 2])
    terms = np.array([n * r * r for n, _, r in levels])
    m = np.cumsum(terms[::-1])[::-1]          # M_j = sum over k >= j
    dof = len(levels) - np.arange(len(levels))
    ok = np.flatnonzero(m < chi2.ppf(BLOCKING_CONFIDENCE, dof))
    if ok.size:
        j = int(ok[0])
        # the plateau's value, or a coarser level's with enough blocks if the curve still rises there
        k = max(range(j, len(levels)), key=lambda i: levels[i][1] if levels[i][0] >= MIN_PLATEAU_BLOCKS or i == j
                else -1.0)
        return levels[k][1], j, levels[k][0]
    # no level passes: the largest SE over the levels, a lower bound
    j = int(np.argmax([se for _, se, _ in levels]))
    return levels[j][1], None, levels[j][0]


def series_error(series, sample_time: float | None = None,
                 min_effective: float = MIN_EFFECTIVE_SAMPLES) -> SeriesError:
    """Mean and error of the mean of a (correlated) time series: blocking with Jonsson's
    plateau and the integrated autocorrelation time, the larger error (module docstring).

    series: equally spaced samples (finite; NaN is refused); sample_time: time per sample, kept in
    the record. Fewer than MIN_SERIES samples give a NaN error flagged unreliable.
    """
    x = np.asarray(series, dtype=float).ravel()
    if not np.all(np.isfinite(x)):
        raise ValueError("series_error: the series has NaN or infinite samples")
    n = int(x.size)
    nan = float("nan")
    if n < MIN_SERIES:
        return SeriesError(float(x.mean()) if n else nan, nan, "none", n, nan, nan, nan, nan, nan, nan, None, None,
                           nan, False, (f"{n} samples: fewer than {MIN_SERIES}",), sample_time)
    mean = float(x.mean())
    std = float(x.std(ddof=1))
    if std == 0.0:
        # no spread: nothing to estimate an error from (a clogged run's zero flux is not known exactly)
        return SeriesError(mean, 0.0, "constant", n, float(n), 1.0, 1.0, 1.0, 0.0, 0.0, 0, n, 0.0, False,
                           ("constant series: no spread to estimate an error from",), sample_time)
    naive = std / math.sqrt(n)
    e_b, level, nblk = _blocking(x) if n >= MIN_BLOCKS_TESTED else (naive, None, n)
    tau = _autocorr_time(x)
    e_a = math.sqrt(max(tau, 0.0)) * naive
    # Sokal's window (M >= c tau) is written for positive correlations: with tau < 1 it stops after
    # a lag or two and leaves out the rest of an anticorrelated tail, which overstates the error
    # (2x for the exits of the default scene, docs/statistics.md); blocking alone holds there
    use_autocorr = tau >= 1.0
    error, method = (e_a, "autocorrelation") if use_autocorr and e_a > e_b else (e_b, "blocking")
    g = (error / naive) ** 2
    n_eff = n / g if g > 0 else float(n)
    notes = []
    if not use_autocorr:
        notes.append(f"anticorrelated series (tau = {tau:.3g} < 1): the error is blocking's; the windowed "
                     "autocorrelation estimate does not apply")
    if level is None:
        notes.append("no blocking plateau (Jonsson's test rejects every level): the series is short for its "
                     "correlation time, the blocking error is a lower bound")
    if n < IAT_TOLERANCE * max(tau, 1.0):
        notes.append(f"series of {n} samples is shorter than {IAT_TOLERANCE} autocorrelation times ({tau:.3g})")
    if n_eff < min_effective:
        notes.append(f"{n_eff:.1f} effective samples, fewer than {min_effective:g}")
    reliable = bool(n_eff >= min_effective and level is not None)
    return SeriesError(mean, float(error), method, n, float(n_eff), float(g), float(tau), float((e_b / naive) ** 2),
                       float(e_b), float(e_a), level, nblk, std, reliable, tuple(notes), sample_time)


def _autocorr_times(x: np.ndarray) -> np.ndarray:
    """``_autocorr_time`` of every column of ``x`` (n, k) at once: emcee's estimator (FFT autocorrelation,
    Sokal's window with c = SOKAL_C) written for columns; equal to emcee's column by column (tested)."""
    n = x.shape[0]
    m = 1 << int(math.ceil(math.log2(max(n, 1))))
    f = np.fft.fft(x - x.mean(axis=0), n=2 * m, axis=0)
    acf = np.fft.ifft(f * np.conjugate(f), axis=0)[:n].real
    with np.errstate(invalid="ignore", divide="ignore"):
        acf = acf / acf[0]
    taus = 2.0 * np.cumsum(acf, axis=0) - 1.0
    inside = np.arange(n)[:, None] < SOKAL_C * taus
    win = np.where(inside.all(axis=0), n - 1, np.argmin(inside, axis=0))
    return taus[win, np.arange(x.shape[1])]


def _blocking_columns(x: np.ndarray):
    """``_blocking`` of every column of ``x`` (n, k) at once: (SE at the plateau, plateau found)."""
    from scipy.stats import chi2

    ses, rhos, ns = [], [], []
    y = x
    while y.shape[0] >= MIN_BLOCKS_TESTED:
        dy = y - y.mean(axis=0)
        var = np.einsum("ij,ij->j", dy, dy)
        with np.errstate(invalid="ignore", divide="ignore"):
            rho = np.where(var > 0, np.einsum("ij,ij->j", dy[:-1], dy[1:]) / var, 0.0)
        n = y.shape[0]
        ses.append(np.sqrt(var / (n - 1) / n))
        rhos.append(rho)
        ns.append(n)
        h = n // 2
        y = 0.5 * (y[: 2 * h : 2] + y[1 : 2 * h : 2])
    se, rho, nk = np.array(ses), np.array(rhos), np.array(ns)          # (levels, k), (levels,)
    terms = nk[:, None] * rho * rho
    mj = np.cumsum(terms[::-1], axis=0)[::-1]
    dof = len(nk) - np.arange(len(nk))
    ok = mj < chi2.ppf(BLOCKING_CONFIDENCE, dof)[:, None]
    found = ok.any(axis=0)
    j = np.argmax(ok, axis=0)
    # at or above the plateau level j: the largest SE among levels with enough blocks (or level j itself)
    lev = np.arange(len(nk))[:, None]
    eligible = (lev >= j) & ((nk[:, None] >= MIN_PLATEAU_BLOCKS) | (lev == j))
    plateau = np.where(eligible, se, -1.0).max(axis=0)
    return np.where(found, plateau, se.max(axis=0)), found


def series_errors(series, axis: int = 0):
    """Mean and error of the mean of many time series at once (e.g. every cell of a field map), by the
    rules of ``series_error`` (blocking with Jonsson's plateau and the integrated autocorrelation time,
    the larger error; anticorrelated series: blocking's), vectorised over the other axes.

    series: samples along ``axis``. Returns (mean, error) arrays of the remaining shape; fewer than
    MIN_SERIES samples give NaN errors, a constant series 0. Equal to ``series_error`` applied to each
    series (tested).
    """
    a = np.moveaxis(np.asarray(series, dtype=float), axis, 0)
    if not np.all(np.isfinite(a)):
        raise ValueError("series_errors: the series have NaN or infinite samples")
    shape = a.shape[1:]
    x = a.reshape(a.shape[0], -1)
    n = x.shape[0]
    mean = x.mean(axis=0) if n else np.full(x.shape[1], np.nan)
    if n < MIN_SERIES:
        return mean.reshape(shape), np.full(shape, np.nan)
    std = x.std(axis=0, ddof=1)
    live = std > 0
    err = np.zeros(x.shape[1])
    if live.any():
        xl = x[:, live]
        naive = std[live] / math.sqrt(n)
        e_b = _blocking_columns(xl)[0] if n >= MIN_BLOCKS_TESTED else naive
        tau = _autocorr_times(xl)
        e_a = np.sqrt(np.maximum(tau, 0.0)) * naive
        err[live] = np.where((tau >= 1.0) & (e_a > e_b), e_a, e_b)
    return mean.reshape(shape), err.reshape(shape)


@dataclass(frozen=True)
class BlockStats:
    """Mean, sample standard deviation and standard error over blocks (same units as the data)."""

    mean: float
    std: float
    sem: float
    n_blocks: int
    block_values: tuple

    def to_dict(self) -> dict:
        d = asdict(self)
        d["block_values"] = list(self.block_values)
        return d


def block_stats(values) -> BlockStats:
    """BlockStats of per-block values (std with ddof=1; NaN std/sem for a single block)."""
    v = np.asarray(values, dtype=float)
    if v.size == 0:
        raise ValueError("block_stats: no blocks")
    n = v.size
    std = float(np.std(v, ddof=1)) if n > 1 else float("nan")
    return BlockStats(float(np.mean(v)), std, std / np.sqrt(n) if n > 1 else float("nan"), n, tuple(v.tolist()))


def block_average(series, n_blocks: int = PAPER_N_BLOCKS) -> BlockStats:
    """Cut ``series`` into ``n_blocks`` equal contiguous blocks (dropping the remainder at the end)."""
    x = np.asarray(series, dtype=float)
    if n_blocks < 1:
        raise ValueError(f"n_blocks must be >= 1, got {n_blocks}")
    m = x.size // n_blocks
    if m == 0:
        raise ValueError(f"block_average: series of {x.size} samples is shorter than {n_blocks} blocks")
    return block_stats(x[: m * n_blocks].reshape(n_blocks, m).mean(axis=1))


def statistical_inefficiency(series, fast: bool = True) -> float:
    """Statistical inefficiency g >= 1 of a time series (see module docstring)."""
    x = np.asarray(series, dtype=float)
    n = x.size
    if n < 2:
        return 1.0
    dx = x - x.mean()
    var = float(np.dot(dx, dx) / n)
    if var == 0.0:
        return 1.0
    g = 1.0
    t = 1
    inc = 1
    while t < n - 1:
        c = float(np.dot(dx[: n - t], dx[t:]) / ((n - t) * var))
        if c <= 0.0:
            break
        g += 2.0 * c * (1.0 - t / n) * inc
        t += inc
        if fast and t > 10:
            inc = max(1, int(0.1 * t))
    return max(1.0, g)


@dataclass(frozen=True)
class Equilibration:
    """Start of steady state: index t0 into the series, g of x[t0:], effective samples (N - t0)/g."""

    t0: int
    g: float
    n_eff: float
    method: str


def detect_equilibration(series, method: str = "chodera", n_candidates: int = 100) -> Equilibration:
    """Index where the steady state starts (``method`` "chodera" or "mser", see module docstring).

    ``n_candidates`` limits the number of t0 values tried (evenly spaced) for long series.
    """
    x = np.asarray(series, dtype=float)
    n = x.size
    if n < 2 * MIN_TAIL:
        raise ValueError(f"detect_equilibration: series of {n} samples is too short (need >= {2 * MIN_TAIL})")
    if method == "chodera":
        cands = np.unique(np.linspace(0, n - MIN_TAIL, min(n_candidates, n - MIN_TAIL + 1)).astype(int))
        best = None
        for t0 in cands:
            g = statistical_inefficiency(x[t0:])
            neff = (n - t0) / g
            if best is None or neff > best[2]:
                best = (int(t0), g, neff)
        return Equilibration(best[0], best[1], best[2], "chodera")
    if method == "mser":
        nb = n // MSER_BATCH
        if nb < 2 * MIN_TAIL:
            raise ValueError(f"detect_equilibration: MSER-{MSER_BATCH} needs >= {2 * MIN_TAIL * MSER_BATCH} samples")
        b = x[: nb * MSER_BATCH].reshape(nb, MSER_BATCH).mean(axis=1)
        last = int(MSER_MAX_FRACTION * nb)
        scores = [np.var(b[d:]) / (nb - d) for d in range(last + 1)]
        t0 = int(np.argmin(scores)) * MSER_BATCH
        g = statistical_inefficiency(x[t0:])
        return Equilibration(t0, g, (n - t0) / g, "mser")
    raise ValueError(f"detect_equilibration: method must be 'chodera' or 'mser', got {method!r}")


#: fewest samples of a prefix in ``error_vs_length`` (blocking needs a few levels)
MIN_CURVE_SAMPLES = 16


@dataclass(frozen=True)
class ErrorCurve:
    """Standard error of the mean against run length (and wall time), every point from
    ``series_error`` of the series' first n samples (the same estimator as the headline error).

    length: number of samples used (from the start of the measured window); run_time: simulated
    time covered (time units); wall_time: wall-clock seconds of simulation that took (None if
    unknown); mean, sem: mean and ``series_error`` error of the first n samples; n_eff, reliable:
    its effective samples and flag per length; g: statistical inefficiency N / n_eff of the whole
    series (the last point; in samples of ``sample_time``); sample_time: time per sample.
    """

    length: np.ndarray
    run_time: np.ndarray
    wall_time: np.ndarray | None
    mean: np.ndarray
    sem: np.ndarray
    g: float
    n_eff: np.ndarray | None = None
    reliable: np.ndarray | None = None
    sample_time: float | None = None

    def plot(self, ax=None, x: str = "run_time", label=None):
        """Standard error against run length (``x="run_time"``) or wall time (``"wall_time"``); returns the Axes."""
        from ..plotting import plot_error_curve

        return plot_error_curve(self, ax=ax, x=x, label=label)

    def to_columns(self) -> dict:
        d = {"length": self.length, "run_time": self.run_time, "mean": self.mean, "sem": self.sem}
        if self.n_eff is not None:
            d["n_eff"] = self.n_eff
            d["reliable"] = self.reliable.astype(int)
        if self.wall_time is not None:
            d["wall_time"] = self.wall_time
        return d


def error_vs_length(series, sample_time: float, wall_per_time: float | None = None, n_points: int = 12,
                    min_samples: int = MIN_CURVE_SAMPLES) -> ErrorCurve:
    """``series_error`` of the running mean for log-spaced prefix lengths of ``series`` (the last
    is the whole series, so the curve ends on the headline error).

    sample_time: simulated time per sample; wall_per_time: wall-clock seconds per
    unit of simulated time (from the run's summary or log), or None.
    """
    x = np.asarray(series, dtype=float)
    n = x.size
    min_samples = max(int(min_samples), MIN_SERIES)
    if n < min_samples:
        raise ValueError(f"error_vs_length: need >= {min_samples} samples, got {n}")
    lengths = np.unique(np.geomspace(min_samples, n, n_points).astype(int))
    lengths[-1] = n
    errs = [series_error(x[:m], sample_time) for m in lengths]
    run_time = lengths * sample_time
    wall = run_time * wall_per_time if wall_per_time is not None else None
    return ErrorCurve(lengths, run_time, wall, np.array([e.mean for e in errs]), np.array([e.error for e in errs]),
                      errs[-1].g, np.array([e.n_eff for e in errs]), np.array([e.reliable for e in errs]),
                      float(sample_time))
