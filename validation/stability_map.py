"""Measured stability map of the time step against damping, friction cap, stiffness and impact
speed, classified by the runner's own detectors; plus accuracy (flux, energy) against dt.

    nice python validation/stability_map.py            # runs what is missing, then the figure
    nice python validation/stability_map.py --plot     # figure + table from the results only

Resumable: each run's outcome is appended to validation/results/stability_map.jsonl (one JSON
object a line, keyed by its id) and skipped next time. Run folders go to runs/stability_map/
(not committed). One LAMMPS at a time, in-process, short runs of small systems:

* disks: N = 300, W = 15, D = 5 (r_c = 1), fill packing 0.45; settle in chunks of 0.5 time
  units for at most 6 time units (settle_strict = 0, so an unsettled pile flows and the runner
  judges it), then 2 time units of flow with the recycler;
* triangles: N = 60, W = 24, D = 9 (sigma = 1), settle chunks of 2 time units, at most 10.

The dt of each run is a multiple of the pre-run check's limit dt_max (ratio 0.5 ... 2.5), so
the map reads directly as the check's margin. Classes (the runner's detectors): stable (ran to
the end; pile settled or still settling), elastic (undamped grains that can never settle, with
their energy conserved: the integration is stable), boiling (never settles: KE per grain stays >= 10
rest_ke without decaying), overlap (guard_overlap), energy (guard_energy / guard_heating), NaN
(guard_nan, NaN coordinates), lost (lost atoms, guard_escape), other.

Accuracy: the exit flux over 10 time units of flow against dt (gamma = 100, the paper's
disks) with the wall time, and the drift of the mechanical energy of elastic grains
(gamma_n = gamma_s = 0, hole plugged) over 5 time units against dt.

Units: the paper's reduced units (disks: r_c = m = epsilon = 1; triangles: sigma = 1).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
import time
import warnings
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
RESULTS = HERE / "results" / "stability_map.jsonl"
FIGURE = ROOT / "docs" / "stability_map.png"
TABLE = ROOT / "docs" / "stability_map.md"
RUNS = ROOT / "runs" / "stability_map"

from silo_lmp.deck.stability import analyze  # noqa: E402
from silo_lmp.runner import RunError, run_scene  # noqa: E402
from silo_lmp.scene import (  # noqa: E402
    Container, Fill, Flow, Grains, Protocol, Scene, SiloLayout,
)

#: dt / dt_max ratios of the map
RATIOS = (0.5, 0.8, 1.25, 1.6, 2.5)
#: weakly damped disks between the elastic switch and gamma = 10 (the check's dt_max jumps there)
WEAK_GAMMAS = (0.3, 0.5, 1.0, 2.0, 5.0)
#: time units of settling (at most) and of flow, disks and triangles
DISK_SETTLE, DISK_CHUNK, DISK_FLOW = 6.0, 0.5, 2.0
TRI_SETTLE, TRI_CHUNK, TRI_FLOW = 20.0, 2.0, 2.0
#: accuracy runs: time units of flow for the flux, of undamped motion for the energy
FLUX_FLOW, ENERGY_TIME = 10.0, 5.0

CLASSES = ("stable", "elastic", "boiling", "overlap", "energy", "nan", "lost", "other")
DETECTOR_CLASS = {"guard_overlap": "overlap", "guard_energy": "energy", "guard_heating": "energy",
                  "guard_nan": "nan", "nan_coords": "nan", "nan_thermo": "nan", "lost_atoms": "lost",
                  "guard_escape": "lost", "rigid_missing": "lost", "boiling": "boiling", "moving": "boiling", "elastic": "elastic",
                  "not_at_rest": "boiling"}


#: side-wall height for elastic grains (the fill top is at 36): undamped grains form a hot granular
#: gas whose fastest grains rise far above the fill, over the default walls 3 d above it
#: (guard_escape: physics, not a stability limit), so their box is closed high above
ELASTIC_HEIGHT = 250.0


def disk_scene(dt=1e-3, n=300, width=15.0, hole=5.0, gravity=None, flow="recycle", height=None, **grains) -> Scene:
    if height is None and grains.get("gamma_n", 1.0) == 0.0:
        height = ELASTIC_HEIGHT
    return Scene(name="map", dt=dt, gravity=gravity, grains=Grains(n=n, **grains),
                 container=Container(width=width, hole=hole, height=height),
                 protocol=Protocol(fill=Fill(packing=0.45), flow=Flow(mode=flow))).normalised()


def tri_scene(dt=1e-3, **grains) -> Scene:
    return Scene(name="map", dt=dt, grains=Grains(model="triangle", n=60, **grains),
                 container=Container(width=24.0, hole=9.0),
                 protocol=Protocol(fill=Fill(packing=0.45))).normalised()


def with_dt(scene: Scene, dt: float) -> Scene:
    return dataclasses.replace(scene, dt=dt).normalised()


def dt_max(scene: Scene) -> float:
    return analyze(SiloLayout(scene)).dt_max


# -- the sweeps ---------------------------------------------------------------------------------

def map_cases():
    """(id, family, label, scene at dt = ratio dt_max, ratio, settle time, chunk, flow time)."""
    out = []
    for gamma in (0.0, 10.0, 100.0, 1000.0, 1e4):
        base = disk_scene(gamma_n=gamma, gamma_s=gamma)
        ratios = RATIOS if gamma < 1e4 else (0.5, 0.8, 1.25)
        for r in ratios:
            out.append((f"gamma{gamma:g}_r{r:g}", "gamma", f"gamma_n = gamma_s = {gamma:g}", base, r))
    # weak damping between the elastic switch (restitution 0.9 at gamma ~ 0.36) and gamma = 10: the
    # check's dt_max jumps there from the elastic impact mode to the damped pile mode
    for gamma in WEAK_GAMMAS:  # closed high like elastic grains: they bounce far above the fill
        base = disk_scene(gamma_n=gamma, gamma_s=gamma, height=ELASTIC_HEIGHT)
        for r in (0.5, 0.8, 1.25, 1.6):
            out.append((f"gamma{gamma:g}_r{r:g}", "gamma", f"gamma_n = gamma_s = {gamma:g}", base, r))
    fixed = []  # transverse damping and its cap at fixed dt (the cap's strength decides)
    for gs in (100.0, 1000.0):
        for mu in (0.5, 2.0, 10.0, 100.0):
            base = disk_scene(gamma_n=100.0, gamma_s=gs, mu=mu)
            for dt in (5e-4, 1e-3, 2e-3):
                fixed.append((f"gs{gs:g}_mu{mu:g}_dt{dt:g}", "transverse", f"gamma_s = {gs:g}, mu = {mu:g}",
                              with_dt(base, dt), dt / dt_max(base)))
    for eps in (100.0,):
        base = disk_scene(epsilon=eps)
        for r in (0.5, 0.8, 1.25, 1.6):
            out.append((f"eps{eps:g}_r{r:g}", "epsilon", f"epsilon = {eps:g}", base, r))
    for g in (100.0,):
        base = disk_scene(gravity=g)
        for r in (0.8, 1.25, 1.6):
            out.append((f"g{g:g}_r{r:g}", "impact", f"g = {g:g} (impacts 3x faster)", base, r))
    base = disk_scene(gamma_n=0.0, gamma_s=0.0, gravity=100.0)
    for r in (0.8, 1.25):
        out.append((f"elastic_g100_r{r:g}", "impact", "elastic, g = 100", base, r))
    for gamma in (2.0, 100.0, 1000.0):
        base = tri_scene(gamma_n=gamma)
        for r in (0.8, 1.25, 1.6, 2.5):
            out.append((f"tri_gamma{gamma:g}_r{r:g}", "triangles", f"triangles gamma_n = {gamma:g}", base, r))
    return [(i, fam, lab, with_dt(sc, r * dt_max(sc)), r) for i, fam, lab, sc, r in out] + fixed


def run_case(scene: Scene, out: Path, settle_time: float, chunk_time: float, flow_time: float) -> dict:
    dt = scene.dt
    chunk = max(1, round(chunk_time / dt))
    variables = {"settle_chunk": chunk, "settle_max_chunks": max(1, round(settle_time / chunk_time)),
                 "settle_strict": 0, "flow_steps": max(1, round(flow_time / dt))}
    t0 = time.process_time()
    res: dict = {"dt": dt}
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            summ = run_scene(scene, out, engine="python", echo=False, check_dt=False, variables=variables).summary
            res.update(cls="stable", detector=None, settle_state=summ.settle_state, flow=summ.flow.state, message="")
            n_exit = _exits(out)
            res["exits"] = n_exit
        except RunError as exc:
            res.update(cls=DETECTOR_CLASS.get(exc.detector, "other"), detector=exc.detector, message=str(exc)[:300])
    res["cpu_s"] = round(time.process_time() - t0, 2)
    return res


def _exits(out: Path) -> int:
    f = out / "exits.log"
    if not f.is_file():
        return 0
    return sum(1 for line in f.read_text().splitlines() if line and not line.startswith("#"))


def accuracy_cases():
    """Flux against dt (paper disks, gamma = 100, and gamma = 10) and elastic energy drift."""
    out = []
    for gamma in (100.0, 10.0):
        for dt in (2.5e-4, 5e-4, 1e-3, 2e-3) if gamma == 100.0 else (1e-3, 2e-3, 4e-3, 6e-3):
            out.append((f"flux_gamma{gamma:g}_dt{dt:g}", "flux", gamma, dt))
    for dt in (2.5e-4, 5e-4, 1e-3, 1.5e-3):
        out.append((f"energy_dt{dt:g}", "energy", 0.0, dt))
        out.append((f"energy_elastic_walls_dt{dt:g}", "energy", "elastic", dt))
    return out


def run_flux(gamma: float, dt: float, out: Path) -> dict:
    sc = disk_scene(dt=dt, gamma_n=gamma, gamma_s=gamma)
    t0, w0 = time.process_time(), time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            summ = run_scene(sc, out, engine="python", echo=False, check_dt=False,
                             variables={"settle_chunk": round(DISK_CHUNK / dt), "settle_max_chunks": 12,
                                        "settle_strict": 0, "flow_steps": round(FLUX_FLOW / dt)}).summary
        except RunError as exc:
            return {"dt": dt, "cls": DETECTOR_CLASS.get(exc.detector, "other"), "message": str(exc)[:300]}
    steps = [int(line.split()[0]) for line in (out / "exits.log").read_text().splitlines()
             if line and not line.startswith("#")]
    opened = summ.steps.hole_opened
    # skip the first time unit after opening (start-up transient)
    t = [(s - opened) * dt for s in steps if (s - opened) * dt >= 1.0]
    flux = len(t) / (FLUX_FLOW - 1.0)
    return {"dt": dt, "cls": "stable", "flux": flux, "flux_err": math.sqrt(max(len(t), 1)) / (FLUX_FLOW - 1.0),
            "cpu_s": round(time.process_time() - t0, 2), "wall_s": round(time.perf_counter() - w0, 2),
            "steps": round(FLUX_FLOW / dt)}


def run_energy(dt: float, out: Path, walls: str = "granular") -> dict:
    """Elastic grains, hole plugged: relative mechanical-energy change after ENERGY_TIME (side walls
    of disks, or specular elastic walls)."""
    from silo_lmp.deck import write_deck
    from silo_lmp.lmp import new_lammps

    from silo_lmp.scene import Walls

    base = disk_scene(dt=dt, gamma_n=0.0, gamma_s=0.0, flow="none")
    sc = dataclasses.replace(base, container=dataclasses.replace(base.container, walls=Walls(type=walls))).normalised()
    out.mkdir(parents=True, exist_ok=True)
    deck = write_deck(sc, out / "deck")
    chunk = round(0.5 / dt)
    args = ["-log", "none", "-screen", "none", "-var", "deck_dir", str(deck.parent), "-var", "settle_chunk",
            str(chunk), "-var", "settle_max_chunks", str(round(ENERGY_TIME / 0.5)), "-var", "settle_strict", "0"]
    cwd = os.getcwd()
    os.chdir(out)
    t0 = time.process_time()
    try:
        lmp = new_lammps(args)
        try:
            lmp.file(str(deck))
            gain = lmp.extract_variable("e_gain")
            e_start = lmp.extract_variable("e_start")
        except Exception as exc:  # a guard stopped it
            return {"dt": dt, "cls": "energy", "message": str(exc)[:200]}
        finally:
            lmp.close()
    finally:
        os.chdir(cwd)
    return {"dt": dt, "cls": "stable", "energy_gain": gain, "e_start": e_start, "walls": walls,
            "cpu_s": round(time.process_time() - t0, 2)}


# -- bookkeeping --------------------------------------------------------------------------------

def load_results() -> dict:
    res = {}
    if RESULTS.is_file():
        for line in RESULTS.read_text().splitlines():
            if line.strip():
                r = json.loads(line)
                if r.get("detector") in DETECTOR_CLASS:  # classes follow the current table
                    r["cls"] = DETECTOR_CLASS[r["detector"]]
                res[r["id"]] = r
    return res


def append(record: dict) -> None:
    RESULTS.parent.mkdir(parents=True, exist_ok=True)
    with RESULTS.open("a") as f:
        f.write(json.dumps(record) + "\n")
        f.flush()
        os.fsync(f.fileno())


def run_all(only: str | None) -> None:
    done = load_results()
    for cid, fam, label, sc, r in map_cases():
        if cid in done or (only and only not in cid):
            continue
        tri = sc.grains.model == "triangle"
        res = run_case(sc, RUNS / cid, TRI_SETTLE if tri else DISK_SETTLE, TRI_CHUNK if tri else DISK_CHUNK,
                       TRI_FLOW if tri else DISK_FLOW)
        rec = {"id": cid, "family": fam, "label": label, "ratio": r, "dt_max": dt_max(sc), **res}
        append(rec)
        print(f"{cid}: dt = {sc.dt:.3g} ({r:g} dt_max) -> {res['cls']} [{res['cpu_s']} s] {res.get('message', '')[:120]}",
              flush=True)
    for cid, kind, gamma, dt in accuracy_cases():
        if cid in done or (only and only not in cid):
            continue
        res = (run_flux(gamma, dt, RUNS / cid) if kind == "flux"
               else run_energy(dt, RUNS / cid, walls="elastic" if gamma == "elastic" else "granular"))
        rec = {"id": cid, "family": kind, "gamma": gamma, **res}
        append(rec)
        print(f"{cid}: {res}", flush=True)


# -- figure and table ---------------------------------------------------------------------------

MARKERS = {"stable": ("o", "tab:green"), "elastic": ("o", "yellowgreen"), "boiling": ("s", "tab:orange"), "overlap": ("X", "tab:red"),
           "energy": ("^", "tab:purple"), "nan": ("D", "black"), "lost": ("v", "tab:brown"),
           "other": ("P", "grey")}


def current_ratios(results: dict) -> None:
    """dt / dt_max of the current check for every map result (the check may have changed since the
    run: the run's dt is what was measured)."""
    now = {cid: sc for cid, _, _, sc, _ in map_cases()}
    for cid, r in results.items():
        if "ratio" in r and cid in now:
            r["dt_max"] = dt_max(now[cid])
            r["ratio"] = r["dt"] / r["dt_max"]


def _log_dt_axis(ax) -> None:
    """A log dt axis with plain scientific tick labels."""
    import matplotlib.ticker

    ax.set_xscale("log")
    ax.xaxis.set_major_formatter(matplotlib.ticker.LogFormatterSciNotation())
    ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())


def plot(results: dict) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker  # noqa: F401
    import numpy as np

    maps = [r for r in results.values() if "ratio" in r]
    fams = [("gamma", "disks: gamma_n = gamma_s (mu = 0.5)"), ("transverse", "disks: gamma_n = 100, gamma_s, mu"),
            ("epsilon", "disks: epsilon, g, impacts"), ("triangles", "triangles (rigid, 4 disks)")]
    fig, axes = plt.subplots(2, 3, figsize=(15, 9))
    ax = axes[0, 0]
    gam = np.logspace(-0.8, 4.3, 80)
    line = [dt_max(disk_scene(gamma_n=g, gamma_s=g)) for g in gam]
    ax.plot(gam, line, "k-", label="check: dt_max")
    for r in maps:
        if r["family"] != "gamma":
            continue
        g = float(r["label"].split("=")[-1])
        m, c = MARKERS[r["cls"]]
        ax.scatter(max(g, 0.2), r["dt"], marker=m, color=c, s=60, zorder=3)
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("gamma_n = gamma_s  (gamma = 0 drawn at 0.2; the step: elastic below 0.36)")
    ax.set_ylabel("dt")
    ax.set_title(fams[0][1])
    ax.legend(loc="lower left")
    for k, (fam, title) in enumerate(fams[1:]):
        ax = axes.flat[k + 1]
        rows = sorted({r["label"] for r in maps if r["family"] == fam or (fam == "epsilon" and r["family"] == "impact")})
        for j, lab in enumerate(rows):
            for r in maps:
                if r["label"] != lab:
                    continue
                m, c = MARKERS[r["cls"]]
                ax.scatter(r["ratio"], j, marker=m, color=c, s=70)
        ax.axvline(1.0, color="k", lw=1.5)
        ax.set_yticks(range(len(rows)))
        ax.set_yticklabels(rows, fontsize=8)
        ax.set_xscale("log")
        ax.set_xlabel("dt / dt_max of the check (line: the check's limit)")
        ax.set_title(title)
    # accuracy: flux and energy against dt
    ax = axes[1, 1]
    for gamma, col in ((100.0, "tab:blue"), (10.0, "tab:cyan")):
        pts = sorted((r["dt"], r["flux"], r["flux_err"]) for r in results.values()
                     if r["family"] == "flux" and r.get("gamma") == gamma and r["cls"] == "stable")
        if pts:
            dts, fl, er = map(np.array, zip(*pts))
            ax.errorbar(dts, fl, yerr=er, fmt="o-", color=col, label=f"flux, gamma = {gamma:g}")
            ax.axvline(dt_max(disk_scene(gamma_n=gamma, gamma_s=gamma)), color=col, ls=":")
            walls = [r["wall_s"] for d in dts for r in results.values()
                     if r["family"] == "flux" and r.get("gamma") == gamma and r.get("dt") == d]
            for d, f, w in zip(dts, fl, walls):
                ax.annotate(f"{w:.0f} s", (d, f), textcoords="offset points", xytext=(4, 6), fontsize=7, color=col)
    _log_dt_axis(ax)
    ax.set_xlabel("dt (dotted: the check's dt_max; labels: wall time of 10 time units, shared cores)")
    ax.set_ylabel("exit flux (grains / time unit)")
    ax.set_title("accuracy: flux against dt (W = 15, D = 5)")
    ax.legend(fontsize=8)
    ax = axes[1, 2]
    for walls, col in (("granular", "tab:blue"), ("elastic", "tab:red")):
        pts = sorted((r["dt"], r["energy_gain"]) for r in results.values()
                     if r["family"] == "energy" and "energy_gain" in r and r.get("walls", "granular") == walls)
        if pts:
            dts, eg = map(np.array, zip(*pts))
            ax.plot(dts, 100 * eg, "o-", color=col, label=f"elastic grains, {walls} side walls, 5 time units")
    ax.axvline(dt_max(disk_scene(gamma_n=0.0, gamma_s=0.0)), color="k", ls=":", label="check: dt_max")
    _log_dt_axis(ax)
    ax.set_xlabel("dt")
    ax.set_ylabel("mechanical energy change (%)")
    ax.set_title("accuracy: energy drift without damping")
    ax.legend(fontsize=8)
    handles = [plt.Line2D([], [], marker=m, color=c, ls="", label=k) for k, (m, c) in MARKERS.items()]
    fig.legend(handles=handles, loc="upper center", ncol=len(handles))
    fig.tight_layout(rect=(0, 0, 1, 0.95))
    FIGURE.parent.mkdir(parents=True, exist_ok=True)
    tmp = FIGURE.with_name(FIGURE.stem + ".tmp.png")
    fig.savefig(tmp, dpi=90)
    os.replace(tmp, FIGURE)


def table(results: dict) -> str:
    rows = ["| case | dt_max (check) | dt / dt_max : outcome |", "| --- | --- | --- |"]
    by: dict = {}
    for r in results.values():
        if "ratio" in r:
            by.setdefault(r["label"], []).append(r)
    for lab, rs in by.items():
        rs.sort(key=lambda r: r["ratio"])
        cells = ", ".join(f"{r['ratio']:.2g}: {r['cls']}" for r in rs)
        rows.append(f"| {lab} | {rs[0]['dt_max']:.3g} | {cells} |")
    acc = ["", "| accuracy run | dt | result | CPU s |", "| --- | --- | --- | --- |"]
    for r in sorted((r for r in results.values() if r["family"] in ("flux", "energy")), key=lambda r: r["id"]):
        if r["family"] == "flux":
            what = (f"flux {r['flux']:.2f} +- {r['flux_err']:.2f}" if "flux" in r else r["cls"])
        else:
            what = (f"energy change {100 * r['energy_gain']:+.4f} % ({r.get('walls', 'granular')} walls)" if "energy_gain" in r else r["cls"])
        acc.append(f"| {r['id']} | {r['dt']:g} | {what} | {r.get('cpu_s', '')} |")
    return "\n".join(rows + acc) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--plot", action="store_true", help="only draw the figure and table from the results")
    ap.add_argument("--only", help="run only the cases whose id contains this")
    a = ap.parse_args(argv)
    if not a.plot:
        run_all(a.only)
    res = load_results()
    current_ratios(res)
    plot(res)
    text = table(res)
    tmp = TABLE.with_name(TABLE.name + ".tmp")
    tmp.write_text("# Stability map: measured outcomes (generated by validation/stability_map.py)\n\n" + text)
    os.replace(tmp, TABLE)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
