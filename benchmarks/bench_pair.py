#!/usr/bin/env python
"""Benchmark pair gran/wca against LAMMPS's granular and gran/hooke on a flowing silo.

    python benchmarks/bench_pair.py                 # ~3000 disks, 3 styles, best of 3
    python benchmarks/bench_pair.py --help          # size, steps, repeats, ...

One invocation prepares a flowing 2D silo once with gran/wca (settle with the
hole plugged, open it, flow, write_data), then times the SAME saved state with
each pair style on one core (one MPI rank, one thread), in fresh LAMMPS
instances, with identical neighbour settings, integrators and atom counts.
The granular styles are tuned to the WCA force slope at the median contact
distance of the saved state and to the paper's damping (see stiffness.py and
docs/benchmarks.md). It prints steps/s per style (best, median, worst of the
repeats), the ratios gran/wca : granular and gran/wca : gran/hooke, and
whether the issue's goal (>= 1.3x granular, >= 1.0x gran/hooke) is met by the
measured ratios. Reduced LJ units throughout.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: no OpenMP threads in LAMMPS

from lammps_log import RunTiming, last_run  # noqa: E402
from pair_variants import VARIANTS  # noqa: E402
from silo_state import WCA_CUT, SiloSpec, common_commands, pair_wca_commands, prepare  # noqa: E402
from stiffness import ContactMatch, match_contact  # noqa: E402

#: the issue's goals: (other style, minimum steps/s ratio gran/wca : other)
GOALS = (("granular", 1.3), ("gran/hooke", 1.0))
#: below this LAMMPS "% CPU use" a run was descheduled (shared core): flagged in the output
MIN_CPU_USE = 95.0
#: load average above this on the 2-core machine means another job probably shared our core
BUSY_LOAD = 1.0
#: default untimed steps before each timed run: the linear contacts start from a packing
#: compressed by WCA and need ~2 tau (2000 steps) to relax it (a kinetic-energy burst)
WARMUP_STEPS = 2000
#: quantiles of the contact distance printed with the median (fractions)
CONTACT_QUANTILES = (0.25, 0.5, 0.75)


def read_state_commands(data_file: str) -> list[str]:
    """Commands that load the saved silo state (box, atoms, velocities, spins)."""
    return [
        "dimension 2",
        "units lj",
        "atom_style sphere",
        "atom_modify map array",
        "boundary f p p",
        f"read_data {data_file}",
    ]


def contact_distances(spec: SiloSpec, data_file: str) -> list[float]:
    """Centre distances (sigma) of all pairs in contact (r < r_c) in the saved state."""
    from lammps import LMP_STYLE_LOCAL, LMP_TYPE_VECTOR
    from silo_lmp.lmp import new_lammps

    lmp = new_lammps()
    try:
        lmp.commands_list(read_state_commands(data_file) + pair_wca_commands(spec) + common_commands(spec))
        lmp.commands_list(["compute pl all pair/local dist", "run 0 post no"])
        dist = lmp.numpy.extract_compute("pl", LMP_STYLE_LOCAL, LMP_TYPE_VECTOR)
        r_c = spec.diameter
        return sorted(float(r) for r in dist if r < r_c)
    finally:
        lmp.close()


def quantile(sorted_values: list[float], q: float) -> float:
    """Linear-interpolated quantile q in [0, 1] of an already sorted list."""
    if not sorted_values:
        raise ValueError("no values: no contacts found in the saved state")
    pos = q * (len(sorted_values) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (pos - lo) * (sorted_values[hi] - sorted_values[lo])


def time_one(variant, spec: SiloSpec, match: ContactMatch, data_file: str, warmup: int, steps: int,
             log_file: str) -> dict:
    """Time ``steps`` steps of one pair style from the saved state (after ``warmup`` steps)."""
    from silo_lmp.lmp import new_lammps

    load_before = os.getloadavg()[0]
    lmp = new_lammps(["-log", log_file, "-screen", "none"])
    try:
        lmp.commands_list(read_state_commands(data_file))
        lmp.commands_list(variant.commands(spec, match))
        lmp.commands_list(common_commands(spec))
        lmp.commands_list(
            [
                "compute ke grains ke",
                "variable ke_grain equal c_ke/count(grains)",
                "region below_base block INF INF INF 0 INF INF",
                "variable below equal count(grains,below_base)",
                "thermo_style custom step atoms v_ke_grain v_below",
                f"thermo {max(steps, 1)}",
            ]
        )
        natoms_start = lmp.get_natoms()
        if warmup > 0:
            lmp.command(f"run {warmup}")
        lmp.command(f"run {steps}")
        natoms_end = lmp.get_natoms()
        ke_grain = lmp.extract_variable("ke_grain")
        below = int(lmp.extract_variable("below"))
    finally:
        lmp.close()
    if natoms_end != natoms_start:
        raise RuntimeError(f"{variant.name}: atom count changed {natoms_start} -> {natoms_end}")
    timing = last_run(Path(log_file).read_text())
    return {"style": variant.name, "timing": timing, "ke_grain": ke_grain, "below": below,
            "load_before": load_before, "load_after": os.getloadavg()[0]}


def rotated(seq, k: int):
    """seq rotated left by k (so each style takes every position across repeats)."""
    k %= len(seq)
    return tuple(seq[k:]) + tuple(seq[:k])


def summarize(runs: list[dict]) -> dict:
    """Per style: best/median/worst steps/s and Pair-section steps/s over its repeats."""
    out = {}
    for name in [v.name for v in VARIANTS]:
        mine = [r for r in runs if r["style"] == name]
        if not mine:
            continue
        sps = sorted(r["timing"].steps_per_s for r in mine)
        pair_sps = sorted(r["timing"].steps / r["timing"].sections.get("Pair", float("nan")) for r in mine)
        out[name] = {
            "best": sps[-1], "median": statistics.median(sps), "worst": sps[0],
            "spread": (sps[-1] - sps[0]) / sps[-1],
            "pair_best": pair_sps[-1], "pair_worst": pair_sps[0],
            "neighbors": statistics.median(r["timing"].neighbors for r in mine),
            "builds": statistics.median(r["timing"].builds for r in mine),
            "ke_grain": statistics.median(r["ke_grain"] for r in mine),
            "below": statistics.median(r["below"] for r in mine),
            "n": len(mine),
        }
    return out


def verdict(ours: dict, other: dict, threshold: float, key: str = "") -> tuple[float, float, float, str]:
    """(best-of-N ratio, pessimistic ratio, optimistic ratio, verdict text) for one goal."""
    best, worst = (f"{key}best", f"{key}worst")
    ratio = ours[best] / other[best]
    pessimistic = ours[worst] / other[best]
    optimistic = ours[best] / other[worst]
    if pessimistic >= threshold:
        text = "MET (even worst-of-N ours vs best-of-N theirs)"
    elif ratio >= threshold:
        text = "MET on best-of-N, but within the run-to-run spread"
    elif optimistic >= threshold:
        text = "NOT MET on best-of-N (the spread reaches the goal)"
    else:
        text = "NOT MET (even best-of-N ours vs worst-of-N theirs)"
    return ratio, pessimistic, optimistic, text


def git_commit() -> str:
    try:
        out = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                             cwd=Path(__file__).resolve().parent, check=True)
        return out.stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"


def parse_args(argv=None) -> argparse.Namespace:
    d = SiloSpec()
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--grains", type=int, default=d.n_grains, help="number of mobile disks")
    p.add_argument("--width", type=float, default=d.width, help="silo width W (sigma)")
    p.add_argument("--hole", type=float, default=d.hole, help="hole width D (sigma)")
    p.add_argument("--skin", type=float, default=d.skin, help="neighbour skin, same for all styles (sigma)")
    p.add_argument("--settle-steps", type=int, default=d.settle_steps, help="steps with the hole plugged")
    p.add_argument("--flow-steps", type=int, default=d.flow_steps, help="steps of flow before saving")
    p.add_argument("--steps", type=int, default=5000, help="timed steps per run")
    p.add_argument("--warmup", type=int, default=WARMUP_STEPS,
                   help="untimed steps from the saved state before each timed run")
    p.add_argument("--repeats", type=int, default=3, help="timed runs per style (best of N)")
    p.add_argument("--workdir", help="keep the data file and logs here (default: a temporary folder)")
    p.add_argument("--json", help="also write the results to this JSON file")
    a = p.parse_args(argv)
    for name in ("grains", "steps", "repeats"):
        if getattr(a, name) < 1:
            p.error(f"--{name} must be >= 1, got {getattr(a, name)}")
    for name in ("warmup", "settle_steps", "flow_steps"):
        if getattr(a, name) < 0:
            p.error(f"--{name.replace('_', '-')} must be >= 0, got {getattr(a, name)}")
    return a


def print_match(m: ContactMatch, quart: list[float], n_contacts: int) -> None:
    print(f"contacts in saved state: {n_contacts}; centre distance r quartiles "
          f"{quart[0]:.4f} / {quart[1]:.4f} / {quart[2]:.4f} sigma (r_c = {WCA_CUT:.4f})")
    print(f"typical contact (median): r* = {m.r_typ:.4f}, overlap r_c - r* = {m.overlap:.4f} sigma, "
          f"WCA force F(r*) = {m.force_typ:.1f} eps/sigma")
    print(f"equivalent stiffness: k_n = -dF/dr(r*) = {m.k_n:.1f} eps/sigma^2 "
          f"(secant F/overlap = {m.k_secant:.1f}; WCA slope at contact 72/r_c^2 = {m.k_contact:.1f})")
    print(f"damping: eta_n = gamma_n = {m.eta_n:g}, eta_t = gamma_s = {m.eta_t:g} (force/velocity); "
          f"m_eff = {m.m_eff:g} for every pair -> gran/hooke gamma_n = {m.gamma_n_per_mass:g}, "
          f"gamma_t = {m.gamma_t_per_mass:g} (1/tau); mu = {m.mu:g}; "
          f"granular x_gamma_t = {m.x_gamma_t:g}; damping ratio at k_n = {m.damping_ratio:.2f}")


def main(argv=None) -> int:
    a = parse_args(argv)
    spec = replace(SiloSpec(), n_grains=a.grains, width=a.width, hole=a.hole, skin=a.skin,
                   settle_steps=a.settle_steps, flow_steps=a.flow_steps)
    import lammps

    print(f"bench_pair: silo-lmp {git_commit()}, LAMMPS {lammps.__version__}, Python "
          f"{platform.python_version()}, {os.cpu_count()} cores, host {platform.node()}")
    print(f"load average at start (1/5/15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"scene: {spec.n_grains} grains, W = {spec.width:g}, D = {spec.hole:g}, g = {spec.gravity:g}, "
          f"dt = {spec.dt:g}, eps = sigma = m = 1, gamma_n = {spec.gamma_n:g}, gamma_s = {spec.gamma_s:g}, "
          f"mu = {spec.mu:g}; periodic in y (grains falling out re-enter at the top)")
    print(f"neighbour: skin {spec.skin:g} bin, every 1 delay 0 check yes, exclude wall-wall; "
          f"1 MPI rank, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")

    with tempfile.TemporaryDirectory(prefix="bench_pair_") as tmp:
        work = Path(a.workdir) if a.workdir else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        data_file = str(work / "silo_flowing.data")
        t0 = time.perf_counter()
        prep = prepare(spec, data_file, str(work / "log.prepare"))
        print(f"prepared with gran/wca in {time.perf_counter() - t0:.1f} s: {prep['natoms']} atoms, "
              f"settled surface y = {prep['surface']:.1f}, KE/grain settled {prep['ke_settled']:.2g} "
              f"-> flowing {prep['ke_flow']:.2g} eps")

        dist = contact_distances(spec, data_file)
        quart = [quantile(dist, q) for q in CONTACT_QUANTILES]
        match = match_contact(quart[1], spec.eps, spec.sigma, spec.gamma_n, spec.gamma_s, spec.mu)
        print_match(match, quart, len(dist))
        for v in VARIANTS:
            print(f"  {v.name:<10}: " + " ; ".join(v.commands(spec, match)))

        print(f"\ntiming {a.steps} steps after {a.warmup} warm-up steps, {a.repeats} repeats, "
              "order rotated each repeat")
        print(f"{'repeat':>6} {'style':<10} {'steps/s':>9} {'pair s':>7} {'neigh s':>7} {'%CPU':>6} "
              f"{'neighbors':>9} {'builds':>6} {'KE/grain':>8} {'below':>5} {'load':>5}")
        runs = []
        for rep in range(a.repeats):
            for v in rotated(VARIANTS, rep):
                log = str(work / f"log.{v.name.replace('/', '_')}.{rep}")
                r = time_one(v, spec, match, data_file, a.warmup, a.steps, log)
                t: RunTiming = r["timing"]
                flag = "  <- descheduled" if t.cpu_use < MIN_CPU_USE else ""
                print(f"{rep:>6} {v.name:<10} {t.steps_per_s:>9.1f} {t.sections['Pair']:>7.3f} "
                      f"{t.sections['Neigh']:>7.3f} {t.cpu_use:>6.1f} {t.neighbors:>9d} {t.builds:>6d} "
                      f"{r['ke_grain']:>8.3g} {r['below']:>5d} {r['load_before']:>5.2f}{flag}")
                runs.append(r)

    summary = summarize(runs)
    print(f"\nsteps/s over {a.repeats} repeats (best / median / worst, spread = (best-worst)/best); "
          "'pair' = steps / Pair-section time")
    for name, s in summary.items():
        print(f"  {name:<10} {s['best']:9.1f} / {s['median']:9.1f} / {s['worst']:9.1f}  "
              f"spread {100 * s['spread']:4.1f} %   pair {s['pair_best']:9.1f}")
    print("\nratios gran/wca : other (steps/s; >1 means gran/wca is faster)")
    results = []
    ours = summary["gran/wca"]
    for other, threshold in GOALS:
        ratio, lo, hi, text = verdict(ours, summary[other], threshold)
        pratio, plo, phi, ptext = verdict(ours, summary[other], threshold, key="pair_")
        print(f"  gran/wca : {other:<10} {ratio:5.2f}  (range {lo:.2f}..{hi:.2f})   goal >= {threshold:g}: "
              f"{text}")
        print(f"  {'':10} pair only {pratio:5.2f}  (range {plo:.2f}..{phi:.2f})   goal >= {threshold:g}: "
              f"{ptext}")
        results.append({"other": other, "goal": threshold, "ratio": ratio, "range": [lo, hi], "verdict": text,
                        "pair_ratio": pratio, "pair_range": [plo, phi], "pair_verdict": ptext})
    load_end = os.getloadavg()
    busy = max(r["load_before"] for r in runs)
    print(f"\nload average at end (1/5/15 min): {' '.join(f'{x:.2f}' for x in load_end)}; highest 1-min "
          f"load before a run {busy:.2f}"
          + (f" (> {BUSY_LOAD:g} on this machine: other jobs were running, timings are noisier)"
             if busy > BUSY_LOAD else ""))

    if a.json:
        payload = {
            "spec": asdict(spec), "match": asdict(match), "steps": a.steps, "warmup": a.warmup,
            "repeats": a.repeats, "prepare": prep, "summary": summary, "goals": results,
            "runs": [{**{k: v for k, v in r.items() if k != "timing"}, "timing": asdict(r["timing"])}
                     for r in runs],
            "load_end": load_end, "commit": git_commit(), "lammps": lammps.__version__,
        }
        Path(a.json).write_text(json.dumps(payload, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
