"""Figs. 10-11: pressure against depth at rest (virial "v" and side-wall "s" estimates)."""

from __future__ import annotations

import numpy as np

from ._axes import get_axes


def plot_pressure_depth(profiles, labels=None, ax=None, errors=None):
    """Pressure against depth h for each result of ``PressureProfile`` (its ``.results``) in ``profiles``.

    errors: optional list of (p_virial_err, p_wall_err) arrays per profile (spread over runs).
    """
    ax = get_axes(ax)
    for i, r in enumerate(profiles):
        lab = labels[i] if labels else f"run {i}"
        h = np.asarray(r["depth"])
        keep = h >= 0
        ev = errors[i][0] if errors else None
        ev = None if ev is not None and not np.isfinite(ev).any() else ev
        ax.errorbar(h[keep], np.asarray(r["p_total"])[keep], yerr=None if ev is None else np.asarray(ev)[keep],
                    fmt="o-", ms=3, color=f"C{i}", label=f"{lab} (v)")
        if r.get("p_wall") is not None:
            es = errors[i][1] if errors else None
            es = None if es is not None and not np.isfinite(es).any() else es
            ax.errorbar(h[keep], np.asarray(r["p_wall"])[keep], yerr=None if es is None else np.asarray(es)[keep],
                        fmt="s--", ms=3, mfc="none", color=f"C{i}", label=f"{lab} (s)")
    ax.set_xlabel("depth h below the surface")
    ax.set_ylabel("pressure (force / length)")
    ax.legend(fontsize="small")
    return ax
