"""The set analysis's printed lines (``silo-lmp campaign``'s end, ``campaign status``), from the
plain-dict summaries the set analysis writes (analysis/summary.json, index.json's ``analysis``):
the Beverloo fits (``analysis.lines.fit_lines``) and the replica table (``reports.set_report``'s
``replicas``). The text is formatted only: it never disagrees with the files."""

from __future__ import annotations

from ..analysis.lines import _g, fit_lines, unreliable_text


def unreliable_note(n_eff) -> str:
    """The status table's note of a run whose flux error is flagged unreliable."""
    return unreliable_text({"reliable": False, "n_eff": n_eff, "notes": ["no blocking plateau"]})


def analysis_lines(analysis: dict) -> list[str]:
    """The set analysis's lines (``silo-lmp campaign``'s end and ``campaign status``): each Beverloo
    fit (``analysis.lines.fit_lines``: headline errors with their method, chi2/dof, p, the parts, a
    WARNING when p < 0.01; over replicas also the spread of k over replica sets) and the replica
    table (``replica_lines``)."""
    lines = []
    for label, f in (analysis.get("beverloo") or {}).items():
        if "params" in f:
            lines += fit_lines(f"Beverloo {label}", f, [n for n in ("C", "k") if n in f["params"]])
            rep = f.get("replicas")
            if rep and "mean_fit" in rep:
                lines += fit_lines(f"  over replica means ({rep['n_replicas']} replicas)", rep["mean_fit"],
                                   [n for n in ("C", "k") if n in rep["mean_fit"]["params"]], indent="    ")
            if rep and rep.get("k_sd") is not None:
                lines.append(f"  k over {rep['n_sets']} replica sets: sd {_g(rep['k_sd'], '.2g')} (sd of the mean "
                             f"{_g(rep['k_sd_of_mean'], '.2g')}) against the fit's headline error "
                             f"{_g(f['errors']['k'], '.2g')} ({f['uncertainty']['k']['method_of_headline']}) and "
                             f"formal {_g(f['uncertainty']['k']['formal'], '.2g')}")
        else:
            lines.append(f"Beverloo {label}: {f.get('error')}")
    lines += replica_lines(analysis.get("replicas"))
    return lines


def replica_lines(rep: dict | None) -> list[str]:
    """One line per replica group: mean, sd, sd of the mean, mean per-run error, their ratio, chi2, p, verdict."""
    if not rep or "groups" not in rep:
        return []
    lines = [f"replicas ({rep['pile']} pile{'s' if rep['pile'] == 'own' else ''}"
             + ("; replicas from a shared pile share its quenched state" if rep["pile"] == "shared" else "") + "):"]
    for g in rep["groups"]:
        if g.get("n", 0) < 2:
            lines.append(f"  {g['group']}: {g.get('n', 0)} finished replica(s): no spread")
            continue
        lines.append(f"  {g['group']}: flux mean {_g(g['mean'], '.4g')}, sd {_g(g['sd'], '.2g')} (sd of the mean "
                     f"{_g(g['sd_of_mean'], '.2g')}), mean per-run error {_g(g['mean_err'], '.2g')}, ratio sd/err "
                     f"{_g(g['ratio'], '.2f')} +- {_g(g['ratio_uncertainty'], '.2f')}, chi2 = {_g(g['chi2'], '.3g')} "
                     f"({g['n'] - 1} dof), p = {_g(g['p_value'], '.2g')} ({g['n']} replicas)")
        lines.append(f"    {g['verdict']}")
    return lines
