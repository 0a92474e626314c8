"""The printed forms of an error and of a fit: one home for the text every printer shows.

Every printer (``silo-lmp run``'s recap, ``silo-lmp analyze``, ``silo-lmp campaign`` and
``campaign status``) formats the records through these functions, from the records' plain-dict
forms (``SeriesError.to_dict()``, ``FitResult.to_dict()``, as written to analysis.json and
index.json), so the text and the files never disagree (docs/statistics.md):

* an error: ``value +- error (method, n_eff = N)``, with ``UNRELIABLE (n_eff < 10)`` when the
  estimator flags it (``series_text``);
* a fit parameter: ``value +- headline (method of the headline)``, then ``chi2/dof`` and ``p``
  (``fit_text``); its parts (formal, scaled, jackknife, range) on a second line
  (``fit_parts_text``); and a WARNING line when p < ``P_WARN`` (``fit_warning``).
"""

from __future__ import annotations

import math

from .beverloo import P_WARN
from .statistics import MIN_EFFECTIVE_SAMPLES


def _g(v, spec: str) -> str:
    """``format(v, spec)``; "nan" for None (a NaN written to JSON) and non-finite values."""
    return "nan" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def unreliable_text(err: dict) -> str:
    """``UNRELIABLE (n_eff < 10)`` (or why) for a flagged error, else ""."""
    if err.get("reliable", True):
        return ""
    n_eff = err.get("n_eff")
    if n_eff is not None and math.isfinite(n_eff) and n_eff < MIN_EFFECTIVE_SAMPLES:
        return f"UNRELIABLE (n_eff < {MIN_EFFECTIVE_SAMPLES})"
    return "UNRELIABLE (" + ("; ".join(err.get("notes") or ()) or "no blocking plateau") + ")"


def series_text(value: float, err: dict, spec: str = ".4g") -> str:
    """``value +- error (method, n_eff = N)`` [+ `` UNRELIABLE (...)``] of a ``SeriesError.to_dict()``."""
    text = (f"{_g(value, spec)} +- {_g(err.get('error'), '.2g')} ({err.get('method')}, "
            f"n_eff = {_g(err.get('n_eff'), '.0f')})")
    flag = unreliable_text(err)
    return f"{text} {flag}" if flag else text


def fit_params_text(fit: dict, names=None) -> str:
    """``C = v +- e (method), k = v +- e (method)`` from a ``FitResult.to_dict()`` (headline errors)."""
    unc = fit.get("uncertainty") or {}
    out = []
    for n in names or fit["names"]:
        u = unc.get(n)
        e = u["headline"] if u else fit["errors"][n]
        m = u["method_of_headline"] if u else "formal"
        out.append(f"{n} = {_g(fit['params'][n], '.4g')} +- {_g(e, '.2g')} ({m})")
    return ", ".join(out)


def fit_quality_text(fit: dict) -> str:
    """``chi2/dof = x, p = y`` (p "n/a" for an unweighted fit)."""
    p = fit.get("p_value")
    if p is not None and math.isfinite(p):
        ptext = _g(p, ".2g")
    else:
        ptext = "n/a (no dof)" if not fit.get("dof") else "n/a (unweighted)"
    return f"chi2/dof = {_g(fit.get('chi2_dof'), '.3g')} ({fit.get('dof')} dof), p = {ptext}"


def fit_text(fit: dict, names=None) -> str:
    """The fit's first line: parameters with headline errors, chi2/dof and p."""
    return f"{fit_params_text(fit, names)}; {fit_quality_text(fit)}"


def fit_parts_text(fit: dict, names=None) -> str:
    """The fit's second line: each parameter's formal, scaled, jackknife and range errors."""
    unc = fit.get("uncertainty") or {}
    out = []
    for n in names or fit["names"]:
        u = unc.get(n)
        if not u:
            continue
        out.append(f"{n}: formal {_g(u['formal'], '.2g')}, scaled {_g(u['scaled'], '.2g')}, jackknife "
                   f"{_g(u['resampled'], '.2g') if u['resampled'] is not None else '-'}, range "
                   f"{_g(u['range'], '.2g') if u['range'] is not None else '-'}")
    return "errors " + "; ".join(out) if out else ""


def fit_warning(fit: dict) -> str:
    """The WARNING line of a fit whose p < P_WARN, else ""."""
    p = fit.get("p_value")
    if p is None or not math.isfinite(p) or p >= P_WARN:
        return ""
    return (f"WARNING: the model does not fit: chi2/dof = {_g(fit.get('chi2_dof'), '.3g')}, p = {_g(p, '.2g')}; "
            "the error includes the misfit")


def fit_lines(label: str, fit: dict, names=None, indent: str = "  ") -> list[str]:
    """Every printed line of one fit: ``label: fit_text``, the parts, the warning (if any)."""
    lines = [f"{label}: {fit_text(fit, names)}"]
    parts = fit_parts_text(fit, names)
    if parts:
        lines.append(indent + parts)
    w = fit_warning(fit)
    if w:
        lines.append(indent + w)
    return lines
