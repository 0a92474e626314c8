"""An independent reading of LAMMPS's end-of-run reports (plain line matching, no code shared with
run_folder.lammps_log), for the timing tests."""

from __future__ import annotations

import re

import pytest

SECTIONS = ("Pair", "Neigh", "Comm", "Output", "Modify", "Other")


def independent_sums(text: str) -> dict:
    """Sums over every 'Loop time' line and every breakdown row of ``text`` (a plain line scan)."""
    out = {"steps": 0, "loop": 0.0, "reports": 0, "sections": dict.fromkeys(SECTIONS, 0.0), "builds": 0,
           "dangerous": 0, "full_loop": 0.0, "full_steps": 0}
    last = None
    for line in text.splitlines():
        w = line.split()
        if line.startswith("Loop time of "):
            last = (float(w[3]), int(w[8]))
            out["loop"] += last[0]
            out["steps"] += last[1]
            out["reports"] += 1
        elif line.startswith("MPI task timing breakdown"):
            out["full_loop"] += last[0]
            out["full_steps"] += last[1]
        elif "|" in line and line.split("|")[0].strip() in SECTIONS:
            out["sections"][line.split("|")[0].strip()] += float(line.split("|")[2])
        elif line.startswith("Neighbor list builds = "):
            out["builds"] += int(w[-1])
        elif line.startswith("Dangerous builds = "):
            out["dangerous"] += int(w[-1])
    return out


def assert_matches(ph, ind: dict) -> None:
    """``ph`` (a PhaseTiming) holds the sums ``ind`` of independent_sums."""
    assert ph.runs == ind["reports"] and ph.steps == ind["steps"]
    assert ph.loop_s == pytest.approx(ind["loop"], abs=1e-5)
    assert ph.breakdown_steps == ind["full_steps"] and ph.breakdown_loop_s == pytest.approx(ind["full_loop"], abs=1e-5)
    for n in SECTIONS:
        assert ph.sections_s[n] == pytest.approx(ind["sections"][n], abs=1e-5)
        assert ph.sections_pct[n] == pytest.approx(100 * ind["sections"][n] / ind["full_loop"], abs=2e-3)
    assert ph.neighbor_builds == ind["builds"]
    assert ph.builds_per_1000_steps == pytest.approx(1000 * ind["builds"] / ind["full_steps"])


def between(text: str, start: re.Pattern, end: re.Pattern | None) -> str:
    a = start.search(text).start()
    b = end.search(text).start() if end is not None else len(text)
    return text[a:b]
