#!/usr/bin/env python
"""Benchmark pair gran/wca against LAMMPS's granular and gran/hooke on a flowing silo.

    python benchmarks/bench_pair.py                 # ~3000 disks, 3 styles, best of 3
    python benchmarks/bench_pair.py --help          # size, steps, repeats, ...

One invocation prepares a flowing 2D silo once with gran/wca (settle with the
hole plugged, open it, flow, write_data), then times the SAME saved state with
each pair style on one core (one MPI rank, one thread), in fresh LAMMPS
instances, with identical neighbour settings, integrators and atom counts.
The granular styles are tuned to the WCA force slope at the median contact
distance of the saved state and to the paper's damping (stiffness.py,
docs/benchmarks.md). Per style and repeat it times (1) a "kernel" run on the
frozen saved configuration (no integrator, so every style sees exactly the
same neighbour pairs) and (2) the flowing silo after a warm-up. It prints
steps/s (best, median, worst of the repeats), the ratios gran/wca : granular
and gran/wca : gran/hooke, and whether the issue's goals (>= 1.3x granular,
>= 1.0x gran/hooke, in flowing-silo steps/s) are met by the measured ratios.
Reduced LJ units throughout.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, replace
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core: no OpenMP threads in LAMMPS

from pair_variants import VARIANTS, GranWCADissipation, parse_candidate  # noqa: E402
from silo_state import WCA_CUT, SiloSpec, prepare  # noqa: E402
from stiffness import ContactMatch, match_contact  # noqa: E402
from timing import StyleRun, contact_distances, time_style  # noqa: E402
from verdict import stats, verdict  # noqa: E402

#: the issue's goals: (other style, minimum flowing-silo steps/s ratio gran/wca : other)
GOALS = (("granular", 1.3), ("gran/hooke", 1.0))
#: the style whose speed the goals are about
OURS = "gran/wca"
#: below this LAMMPS "% CPU use" a run was descheduled (shared core): flagged in the output
MIN_CPU_USE = 95.0
#: 1-minute load average above this on a 2-core machine means another job probably
#: shared our core at times: flagged in the output
BUSY_LOAD = 1.0
#: quantiles of the contact distance printed with the median (fractions)
CONTACT_QUANTILES = (0.25, 0.5, 0.75)
#: default untimed steps before each timed flow run: the linear contacts start from a
#: packing compressed by WCA and need ~2 tau (2000 steps) to relax it (a kinetic-energy burst)
WARMUP_STEPS = 2000
#: default timed steps of the flowing silo and of the frozen-state kernel run
FLOW_STEPS = 5000
KERNEL_STEPS = 2000
#: default repeats per style (best of N)
REPEATS = 3
#: metrics reported: key -> (description, rate of a StyleRun in steps/s, the run whose
#: "% CPU use" decides whether the repeat was undisturbed, or None for CPU-time rates,
#: which are not distorted by descheduling and always use every repeat)
METRICS = {
    "flow": ("flowing silo, whole steps/s", lambda r: r.flow.steps_per_s, lambda r: r.flow),
    "flow_cpu": ("flowing silo, whole steps per CPU second", lambda r: r.flow.cpu_steps_per_s, None),
    "flow_pair": ("flowing silo, steps per Pair-section second", lambda r: r.flow.pair_steps_per_s,
                  lambda r: r.flow),
    "kernel": ("frozen state, steps per Pair-section second", lambda r: r.kernel.pair_steps_per_s,
               lambda r: r.kernel),
    "kernel_cpu": ("frozen state, steps per CPU second", lambda r: r.kernel.cpu_steps_per_s, None),
}
#: the metrics the goals are judged on: the flowing silo (what the issue asks) and the
#: frozen-state kernel (like for like: the same pairs and contacts for every style)
GOAL_METRICS = ("flow", "kernel")


def quantile(sorted_values: list[float], q: float) -> float:
    """Linear-interpolated quantile q in [0, 1] of an already sorted list."""
    if not sorted_values:
        raise ValueError("no values: no contacts found in the saved state")
    pos = q * (len(sorted_values) - 1)
    lo = int(pos)
    hi = min(lo + 1, len(sorted_values) - 1)
    return sorted_values[lo] + (pos - lo) * (sorted_values[hi] - sorted_values[lo])


def rotated(seq, k: int) -> tuple:
    """seq rotated left by k (so each style takes every position across repeats)."""
    k %= len(seq)
    return tuple(seq[k:]) + tuple(seq[:k])


def git_commit() -> str:
    """Short commit hash of the working tree this script lives in, or 'unknown'."""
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
    p.add_argument("--steps", type=int, default=FLOW_STEPS, help="timed steps of the flowing silo per run")
    p.add_argument("--kernel-steps", type=int, default=KERNEL_STEPS,
                   help="timed force-only steps on the frozen saved state per run (0: skip)")
    p.add_argument("--warmup", type=int, default=WARMUP_STEPS,
                   help="untimed steps from the saved state before each timed flow run")
    p.add_argument("--repeats", type=int, default=REPEATS, help="timed runs per style (best of N)")
    p.add_argument("--dissipation", action="store_true",
                   help="also time gran/wca with its dissipation tally on (compute dissipation/atom)")
    p.add_argument("--candidate", metavar="PLUGIN.so=STYLE",
                   help="also time another build of the gran/wca force law, registered as STYLE")
    p.add_argument("--workdir", help="keep the data file and logs here (default: a temporary folder)")
    p.add_argument("--json", help="also write the results to this JSON file")
    a = p.parse_args(argv)
    for name in ("grains", "steps", "repeats"):
        if getattr(a, name) < 1:
            p.error(f"--{name} must be >= 1, got {getattr(a, name)}")
    for name in ("warmup", "kernel_steps", "settle_steps", "flow_steps"):
        if getattr(a, name) < 0:
            p.error(f"--{name.replace('_', '-')} must be >= 0, got {getattr(a, name)}")
    if a.candidate:
        try:
            a.candidate = parse_candidate(a.candidate)
        except ValueError as e:
            p.error(str(e))
        if not Path(a.candidate.plugin).is_file():
            p.error(f"--candidate plugin file not found: {a.candidate.plugin}")
    return a


def print_header(spec: SiloSpec, lammps_version: str) -> None:
    print(f"bench_pair: silo-lmp {git_commit()}, LAMMPS {lammps_version}, Python "
          f"{platform.python_version()}, {os.cpu_count()} cores, host {platform.node()}")
    print(f"load average at start (1/5/15 min): {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"scene: {spec.n_grains} grains, W = {spec.width:g}, D = {spec.hole:g}, g = {spec.gravity:g}, "
          f"dt = {spec.dt:g}, eps = sigma = m = 1, gamma_n = {spec.gamma_n:g}, gamma_s = {spec.gamma_s:g}, "
          f"mu = {spec.mu:g}; periodic in y (grains falling out re-enter at the top)")
    print(f"neighbour: skin {spec.skin:g} bin, every 1 delay 0 check yes, exclude wall-wall; "
          f"1 MPI rank, OMP_NUM_THREADS={os.environ['OMP_NUM_THREADS']}")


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


def print_run(rep: int, r: StyleRun) -> None:
    t = r.flow
    k = f"{r.kernel.pair_steps_per_s:>9.1f}" if r.kernel else f"{'-':>9}"
    cpus = [t.cpu_use] + ([r.kernel.cpu_use] if r.kernel else [])
    flag = "  <- descheduled" if min(cpus) < MIN_CPU_USE else ""
    print(f"{rep:>6} {r.style:<10} {t.steps_per_s:>9.1f} {t.pair_steps_per_s:>9.1f} {k} {min(cpus):>6.1f} "
          f"{t.neighbors:>9d} {r.contacts:>8d} {t.builds:>6d} {r.ke_grain:>8.3g} {r.below:>5d} {r.load_before:>5.2f}{flag}")


def undisturbed(runs: list[StyleRun], which) -> list[StyleRun]:
    """The repeats whose run ``which(r)`` kept >= MIN_CPU_USE % CPU, or all if none did
    (a descheduled run's wall time measures the other jobs, not the pair style)."""
    if which is None:
        return runs
    kept = [r for r in runs if which(r).cpu_use >= MIN_CPU_USE]
    return kept or runs


def report(runs: list[StyleRun], names: list[str], repeats: int) -> dict:
    """Print the repeat statistics and the ratios; return them for the JSON file."""
    metrics = {k: v for k, v in METRICS.items() if not k.startswith("kernel") or all(r.kernel for r in runs)}
    table = {m: {n: stats([fn(r) for r in undisturbed([r for r in runs if r.style == n], which)])
                 for n in names}
             for m, (_, fn, which) in metrics.items()}
    print(f"\nsteps/s, best / median / worst of the repeats (spread = (best - worst) / best; wall-clock "
          f"rates leave out repeats below {MIN_CPU_USE:g} % CPU when a style has undisturbed ones; n = repeats used)")
    for m, (desc, _, _) in metrics.items():
        print(f"  {desc}:")
        for n in names:
            s = table[m][n]
            print(f"    {n:<10} {s.best:9.1f} / {s.median:9.1f} / {s.worst:9.1f}   spread {100 * s.spread:4.1f} %"
                  f"   n = {s.n}")
    out = {"stats": {m: {n: asdict(s) for n, s in row.items()} for m, row in table.items()}, "goals": []}
    print("\nratios ours : other from best-of-N (range = worst ours / best other .. best ours / worst other)")
    mine = [OURS] + [n for n in names if n not in (OURS, "granular", "gran/hooke")]
    for ours in mine:
        for other, threshold in GOALS:
            for m in metrics:
                v = verdict(table[m][ours], table[m][other], threshold)
                goal = f"goal >= {threshold:g}: {v.text}" if m in GOAL_METRICS else "(explanatory)"
                print(f"  {ours} : {other:<10} {m:<10} {v.ratio:6.3f}  ({v.pessimistic:.3f}..{v.optimistic:.3f})"
                      f"   {goal}")
                out["goals"].append({"ours": ours, "other": other, "metric": m, **asdict(v)})
    # variants of our kernel against it (the dissipation tally's cost, a candidate's gain): no goal
    out["versus_ours"] = []
    for n in names:
        if n in (OURS, "granular", "gran/hooke"):
            continue
        for m in metrics:
            v = verdict(table[m][n], table[m][OURS], 1.0)
            print(f"  {n} : {OURS:<10} {m:<10} {v.ratio:6.3f}  ({v.pessimistic:.3f}..{v.optimistic:.3f})")
            out["versus_ours"].append({"variant": n, "metric": m, **asdict(v)})
    return out


def main(argv=None) -> int:
    a = parse_args(argv)
    try:
        spec = replace(SiloSpec(), n_grains=a.grains, width=a.width, hole=a.hole, skin=a.skin,
                       settle_steps=a.settle_steps, flow_steps=a.flow_steps)
    except ValueError as e:
        print(f"bench_pair.py: error: bad scene options: {e}", file=sys.stderr)
        return 2
    import lammps

    print_header(spec, lammps.__version__)
    variants = VARIANTS + ((GranWCADissipation(),) if a.dissipation else ()) + ((a.candidate,) if a.candidate else ())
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
        for v in variants:
            print(f"  {v.name:<10}: " + " ; ".join(v.commands(spec, match)))

        print(f"\nper run: {a.kernel_steps} kernel steps (frozen state), then {a.warmup} warm-up and "
              f"{a.steps} timed steps of the flowing silo; {a.repeats} repeats, order rotated each repeat")
        print(f"{'repeat':>6} {'style':<10} {'steps/s':>9} {'pair st/s':>9} {'kernel':>9} {'%CPU':>6} "
              f"{'neighbors':>9} {'contacts':>8} {'builds':>6} {'KE/grain':>8} {'below':>5} {'load':>5}")
        runs = []
        for rep in range(a.repeats):
            for v in rotated(variants, rep):
                log = str(work / f"log.{v.name.replace('/', '_')}.{rep}")
                r = time_style(v, spec, match, data_file, a.kernel_steps, a.warmup, a.steps, log)
                print_run(rep, r)
                runs.append(r)

    kernel_pairs = {r.style: r.kernel.neighbors for r in runs if r.kernel}
    if kernel_pairs:
        same = len(set(kernel_pairs.values())) == 1
        print("\nfrozen-state neighbour-list pairs: "
              + ", ".join(f"{n} {p}" for n, p in kernel_pairs.items())
              + ("  (identical: the kernels compare like for like)" if same
                 else "  (DIFFERENT: neighbour settings are not equivalent, the comparison is unfair)"))
    result = report(runs, [v.name for v in variants], a.repeats)
    load_end = os.getloadavg()
    busy = max(r.load_before for r in runs)
    low_cpu = sum(1 for r in runs if r.flow.cpu_use < MIN_CPU_USE)
    print(f"\nload average at end (1/5/15 min): {' '.join(f'{x:.2f}' for x in load_end)}; highest 1-min "
          f"load before a run {busy:.2f}; runs below {MIN_CPU_USE:g} % CPU: {low_cpu}/{len(runs)}"
          + (f"\nnote: load > {BUSY_LOAD:g} on this {os.cpu_count()}-core machine: other jobs were running "
             "and the timings are noisier (best-of-N and the ranges above absorb part of it)"
             if busy > BUSY_LOAD else ""))

    if a.json:
        payload = {
            "spec": asdict(spec), "match": asdict(match), "steps": a.steps, "kernel_steps": a.kernel_steps,
            "warmup": a.warmup, "repeats": a.repeats, "prepare": prep, **result,
            "runs": [asdict(r) for r in runs], "load_end": load_end, "commit": git_commit(),
            "lammps": lammps.__version__,
        }
        Path(a.json).write_text(json.dumps(payload, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
