"""The campaign index as a text table (``silo-lmp campaign status DIR``).

The index itself (``DIR/index.json``: every run, its swept values, status, wall time and key
results, rewritten atomically each time something changes) is read and written by
``run_folder.campaign`` (``CampaignFolder``, ``CampaignIndex``); ``reused`` is true for runs
found finished in their folder (not recomputed), with the run's ``attempt`` id (from its
summary) the same as when it was computed.
"""

from __future__ import annotations

from ..reports.set_lines import analysis_lines, unreliable_note
from ..run_folder.campaign import CampaignIndex


def _fmt(v, spec=".4g") -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return format(v, spec)
    return str(v)


def status_table(index: CampaignIndex) -> str:
    """The index as a text table (one line per run) with the counts and the driver's state."""
    keys: list[str] = []
    for r in index.runs:
        for k in r.values or {}:
            if k not in keys:
                keys.append(k)
    head = ["run"] + keys + ["status", "wall s", "flux", "err", "rel err", "method", "n_eff", "note"]
    rows = []
    for r in index.runs:
        v = r.values or {}
        res = r.result
        flux, err, rel, method, n_eff = ((res.flux, res.flux_err, res.rel_error, res.flux_err_method, res.flux_n_eff)
                                         if res else (None,) * 5)
        note = r.error or ("reused" if r.reused else "")
        if res is not None and res.flux_reliable is False:
            note = unreliable_note(n_eff) + " " + note
        if r.status == "failed":
            note = f"{note} [{r.folder}]"
        rows.append([r.name] + [_fmt(v.get(k)) for k in keys] + [
            r.status, _fmt(r.wall_time_s, ".1f"), _fmt(flux), _fmt(err, ".2g"),
            _fmt(rel, ".2%") if rel is not None else "-", _fmt(method), _fmt(n_eff, ".0f"), note.strip()])
    widths = [max(len(str(x)) for x in col) for col in zip(head, *rows)]
    lines = ["  ".join(str(x).ljust(w) for x, w in zip(row, widths)).rstrip() for row in [head] + rows]
    c = index.count()
    driver = index.driver
    alive = driver.alive() if driver else None
    state = (driver.state if driver else None) or "?"
    if state == "running" and alive is False:
        state = "interrupted (driver no longer running; rerun the same command to resume)"
    lines.append("")
    lines.append(f"campaign {index.campaign}: " + ", ".join(f"{n} {s}" for s, n in c.items() if n)
                 + f"; driver: {state}")
    for p in index.piles or ():
        if p.status == "failed":
            lines.append(f"pile {p.name} failed: {p.error} [{p.folder}]")
    lines += analysis_lines(index.analysis or {})
    return "\n".join(lines)
