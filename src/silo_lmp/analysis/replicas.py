"""Replica statistics: do the per-run errors cover the scatter of independent replicas?

One pure function, ``replica_stats(values, errors)``, for every replica check of the package: the
set analysis of a campaign with replicas (``reports.set_report.replica_table``, analysis/replicas.csv)
and the coverage benchmark (validation/coverage.py, validation/results/coverage.json). Input: the
values x_i of n independent replicas of one quantity and their reported 1-sigma errors e_i; pairs
with a non-finite value or error, or an error <= 0, are left out (``n_excluded`` counts them).

Result (``ReplicaStats``, read-only; docs/statistics.md, "Replicas"):

* mean, sd (ddof 1), sd_err = sd / sqrt(2 (n - 1)) (the sd's sampling error for normal data),
  sd_of_mean = sd / sqrt(n);
* mean_error, rms_error of the e_i;
* ratio = sd / mean_error (the errors hold within ``RATIO_HOLDS`` = 0.8-1.25) with two
  uncertainties: ``ratio_uncertainty`` = ratio / sqrt(2 (n - 1)) (the sd's sampling error only; the
  verdict's) and ``ratio_err``, which adds the mean error's own sampling error sd(e) / sqrt(n) in
  quadrature on the log;
* coverage = fraction of replicas with |x_i - mean| <= e_i, ``n_cover``; ``coverage_sd`` = the
  binomial sd sqrt(p (1 - p) / n) at p = 0.683; ``expected_coverage(n)`` = what exact errors give;
* chi2 = sum ((x_i - mean) / e_i)^2 for n - 1 dof, chi2_dof and p_value (upper tail);
* excess_var = sd^2 - mean(e^2) (a variance the per-run errors do not see; negative: the errors
  are larger than the scatter), excess_sd = sqrt(max(excess_var, 0));
* verdict (``replica_verdict``) in words.

Fewer than 2 usable replicas: only n, n_excluded, mean (NaN for none) and the verdict are set,
every other number is NaN.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
from scipy import stats as sps

#: the per-run errors hold when the ratio replica sd / mean per-run error is within these bounds
RATIO_HOLDS = (0.8, 1.25)
#: a ratio outside RATIO_HOLDS is significant when it is more than this many of its own uncertainties away
#: from the bound, or when the replicas' chi2 has p below P_REPLICA (too small errors) or above 1 - P_REPLICA
RATIO_SIGMAS = 2.0
P_REPLICA = 0.01
#: the 1-sigma probability of a normal
ONE_SIGMA = float(sps.norm.cdf(1) - sps.norm.cdf(-1))

_NAN = math.nan


def expected_coverage(n: int) -> float:
    """Probability that an exact 1-sigma interval of a normal replica covers the mean of n such
    replicas: x_i - mean has sd sigma sqrt(1 - 1/n), so P = 2 Phi(1 / sqrt(1 - 1/n)) - 1 (0.715 at n = 8,
    0.691 at n = 30; 0.683 for n -> infinity); NaN for n < 2."""
    return float(2 * sps.norm.cdf(1 / math.sqrt(1 - 1 / n)) - 1) if n > 1 else math.nan


def replica_verdict(ratio: float, unc: float, n: int, p: float = math.nan) -> str:
    """In words: do the per-run errors hold against the replica sd? They hold when the ratio sd /
    mean per-run error is within ``RATIO_HOLDS``; outside it, the verdict is firm when the ratio is
    more than ``RATIO_SIGMAS`` of its own uncertainty (ratio / sqrt(2(n-1))) from the bound or the
    replicas' chi2 p-value is below ``P_REPLICA`` (above 1 - P_REPLICA for too large errors), else
    "consistent within the ratio's own uncertainty"."""
    lo, hi = RATIO_HOLDS
    if not math.isfinite(ratio):
        return "no verdict: the per-run errors are missing"
    if lo <= ratio <= hi:
        return f"the per-run errors hold: replica sd / mean per-run error = {ratio:.2f}, within {lo:g}-{hi:g}"
    if ratio > hi and (ratio - hi > RATIO_SIGMAS * unc or (math.isfinite(p) and p < P_REPLICA)):
        return (f"the per-run errors are TOO SMALL: the replicas scatter {ratio:.2f} +- {unc:.2f} times the mean "
                f"per-run error (chi2 p = {p:.2g}); quote the replica sd")
    if ratio < lo and (lo - ratio > RATIO_SIGMAS * unc or (math.isfinite(p) and p > 1 - P_REPLICA)):
        return (f"the per-run errors are too large (conservative): the replicas scatter only {ratio:.2f} +- "
                f"{unc:.2f} times the mean per-run error")
    return (f"the per-run errors are consistent with the replica sd within the ratio's own uncertainty "
            f"({ratio:.2f} +- {unc:.2f} from {n} replicas), though outside {lo:g}-{hi:g}: more replicas would tell")


@dataclass(frozen=True)
class ReplicaStats:
    """The replica check of one quantity (module docstring); ``to_dict()`` for tables and JSON."""

    n: int
    n_excluded: int
    mean: float
    sd: float = _NAN
    sd_err: float = _NAN
    sd_of_mean: float = _NAN
    mean_error: float = _NAN
    rms_error: float = _NAN
    ratio: float = _NAN
    ratio_err: float = _NAN
    ratio_uncertainty: float = _NAN
    coverage: float = _NAN
    n_cover: int = 0
    coverage_sd: float = _NAN
    expected_coverage: float = _NAN
    chi2: float = _NAN
    dof: int = 0
    chi2_dof: float = _NAN
    p_value: float = _NAN
    excess_var: float = _NAN
    excess_sd: float = _NAN
    verdict: str = ""

    @property
    def holds(self) -> bool:
        """The ratio is within ``RATIO_HOLDS`` (False when it is NaN)."""
        return bool(RATIO_HOLDS[0] <= self.ratio <= RATIO_HOLDS[1])

    def to_dict(self) -> dict:
        return asdict(self)


def replica_stats(values, errors) -> ReplicaStats:
    """Replica check of per-run errors: ``values`` x_i of independent replicas, ``errors`` their reported
    1-sigma errors e_i (None counts as missing). Pure; module docstring for every number."""
    x = np.array([math.nan if v is None else v for v in values], float)
    e = np.array([math.nan if v is None else v for v in errors], float)
    if x.shape != e.shape or x.ndim != 1:
        raise ValueError(f"replica_stats: values and errors must be 1-D of one length, got {x.shape} and {e.shape}")
    ok = np.isfinite(x) & np.isfinite(e) & (e > 0)
    excluded = int(x.size - ok.sum())
    x, e = x[ok], e[ok]
    n = int(x.size)
    if n < 2:
        why = "fewer than 2 replicas with a value and an error: no spread"
        return ReplicaStats(n, excluded, float(x.mean()) if n else math.nan, verdict=why)
    mean, sd = float(x.mean()), float(x.std(ddof=1))
    me = float(e.mean())
    se = float(e.std(ddof=1))
    ratio = sd / me
    unc = ratio / math.sqrt(2 * (n - 1))
    ratio_err = ratio * math.sqrt(1 / (2 * (n - 1)) + (se / me) ** 2 / n)
    cover = np.abs(x - mean) <= e
    chi2 = float(np.sum(((x - mean) / e) ** 2))
    p = float(sps.chi2.sf(chi2, n - 1))
    ev = sd**2 - float(np.mean(e**2))
    verdict = replica_verdict(ratio, unc, n, p)
    if excluded:
        verdict += f" ({excluded} replica{'s' if excluded > 1 else ''} without a value or an error left out)"
    return ReplicaStats(n=n, n_excluded=excluded, mean=mean, sd=sd, sd_err=sd / math.sqrt(2 * (n - 1)),
                        sd_of_mean=sd / math.sqrt(n), mean_error=me, rms_error=float(np.sqrt(np.mean(e**2))),
                        ratio=ratio, ratio_err=ratio_err, ratio_uncertainty=unc, coverage=float(cover.mean()),
                        n_cover=int(cover.sum()), coverage_sd=math.sqrt(ONE_SIGMA * (1 - ONE_SIGMA) / n),
                        expected_coverage=expected_coverage(n), chi2=chi2, dof=n - 1, chi2_dof=chi2 / (n - 1),
                        p_value=p, excess_var=ev, excess_sd=math.sqrt(max(ev, 0.0)), verdict=verdict)
