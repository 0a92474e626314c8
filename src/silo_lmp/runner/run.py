"""Run a scene: write the run folder (docs/CONTRACTS.md), run LAMMPS, write summary.json.

Engines: ``python`` (in-process ``lammps`` module via ``silo_lmp.lmp.new_lammps``,
one rank) and ``lmp`` (the ``lmp`` console script as a subprocess, under
``mpirun -np N`` when N > 1). Both show LAMMPS's screen output as progress.
"""

from __future__ import annotations

import json
import os
import platform
import re
import shutil
import subprocess
import sys
import time
import warnings
from collections import deque
from pathlib import Path

from .. import __version__
from ..deck import DECK_FILE, write_deck
from ..deck.flow import EXIT_LOG, RECYCLE_SEED_OFFSET
from ..deck.motion import ROUGH_SEED_OFFSET
from ..deck.stability import check_timestep
from ..scene import SiloGeometry, dump_scene, scene_to_dict
from ..scene.model import Scene
from .errors import RunError, explain

ENGINES = ("auto", "python", "lmp")
LOG_FILE = "log.lammps"
SUMMARY_FILE = "summary.json"
DECK_DIR = "deck"
#: lines of LAMMPS output kept to explain a failure
TAIL_LINES = 400


def _bin(name: str) -> str:
    """An executable next to this Python (the venv's lmp / mpirun), else on PATH."""
    here = Path(sys.executable).parent / name
    if here.is_file():
        return str(here)
    found = shutil.which(name)
    if not found:
        raise FileNotFoundError(f"'{name}' not found next to {sys.executable} or on PATH")
    return found


#: what a previous run may have left in a run folder (cleared before a new run so that
#: nothing stale is analysed with the new scene): files and glob patterns, and folders
RUN_OUTPUT_FILES = (SUMMARY_FILE, LOG_FILE, EXIT_LOG, "scene.yaml", "*.lammpstrj", "restart.*")
RUN_OUTPUT_DIRS = (DECK_DIR, "analysis")


def clear_run_folder(out: Path) -> None:
    """Remove a previous run's outputs from ``out`` (a silo-lmp run folder or a new/empty one).

    Raises ValueError, naming the folder, if ``out`` holds other files and no ``scene.yaml``
    (it is not a run folder: nothing of the user's is deleted).
    """
    if not out.exists():
        return
    if not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    entries = list(out.iterdir())
    if entries and not (out / "scene.yaml").is_file():
        raise ValueError(f"--out {out}: folder is not empty and is not a silo-lmp run folder (no scene.yaml); "
                         "choose a new folder")
    for pattern in RUN_OUTPUT_FILES:
        for f in out.glob(pattern):
            if f.is_file():
                f.unlink()
    for d in RUN_OUTPUT_DIRS:
        if (out / d).is_dir():
            shutil.rmtree(out / d)


def prepare(scene: Scene, out: str | os.PathLike) -> Path:
    """Create the run folder: normalised scene.yaml and deck/ (in.silo + files)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    dump_scene(scene, out / "scene.yaml")
    return write_deck(scene, out / DECK_DIR)


def _var_args(variables: dict) -> list[str]:
    args = ["-var", "deck_dir", DECK_DIR]
    for k, v in (variables or {}).items():
        args += ["-var", str(k), str(v)]
    return args


def _run_python(out: Path, variables: dict, echo: bool) -> None:
    from ..lmp import new_lammps

    args = ["-log", LOG_FILE] + (["-screen", "none"] if not echo else []) + _var_args(variables)
    cwd = os.getcwd()
    os.chdir(out)
    try:
        lmp = new_lammps(args)
        try:
            lmp.file(f"{DECK_DIR}/{DECK_FILE}")
        except Exception as exc:  # LAMMPS raises a bare Exception with its ERROR text
            log = (out / LOG_FILE).read_text(errors="replace") if (out / LOG_FILE).is_file() else ""
            raise RunError(explain(str(exc) + "\n" + log)) from None
        finally:
            lmp.close()
    finally:
        os.chdir(cwd)


def _run_subprocess(out: Path, np: int, variables: dict, echo: bool) -> None:
    cmd = [_bin("lmp"), "-in", f"{DECK_DIR}/{DECK_FILE}", "-log", LOG_FILE] + _var_args(variables)
    if np > 1:
        cmd = [_bin("mpirun"), "-np", str(np)] + cmd
    tail: deque[str] = deque(maxlen=TAIL_LINES)
    proc = subprocess.Popen(cmd, cwd=out, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert proc.stdout is not None
    for line in proc.stdout:
        tail.append(line)
        if echo:
            sys.stdout.write(line)
            sys.stdout.flush()
    rc = proc.wait()
    text = "".join(tail)
    if rc != 0 or "ERROR" in text:
        raise RunError(explain(text) + f" (exit status {rc}; command: {' '.join(cmd)})")


def parse_log(text: str) -> dict:
    """Steps and checks from the deck's ``silo-lmp:`` markers and thermo output."""
    res: dict = {"settled": None, "settle_steps": None, "hole_opened_step": None, "atoms": None,
                 "final_step": None}
    m = re.search(r"^silo-lmp: settled at step (\d+) KE/grain (\S+)", text, re.M)
    if m:
        res["settled"], res["settle_steps"], res["rest_ke_per_grain"] = True, int(m.group(1)), float(m.group(2))
    elif re.search(r"^silo-lmp: NOT at rest", text, re.M):
        res["settled"] = False
    m = re.search(r"^silo-lmp: hole opened at step (\d+) with (\d+) atoms", text, re.M)
    if m:
        res["hole_opened_step"], res["atoms"] = int(m.group(1)), int(m.group(2))
    steps = re.findall(r"^silo-lmp: (?:flow done|hole opened) at step (\d+)", text, re.M)
    if steps:
        res["final_step"] = max(int(s) for s in steps)
    if re.search(r"^\s*\d+\s+\d+\s+.*\b(nan|inf)\b", text, re.M | re.I):
        res["nan_in_thermo"] = True
    return res


def _versions() -> dict:
    v = {"silo_lmp": __version__, "python": platform.python_version()}
    try:
        from ..lmp import LAMMPS_VERSION_ID

        v["lammps"] = LAMMPS_VERSION_ID
    except Exception:  # pragma: no cover
        pass
    return v


def _atomic_json(path: Path, data: dict) -> None:
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=False) + "\n")
    os.replace(tmp, path)


def run_scene(scene: Scene, out: str | os.PathLike, np: int = 1, engine: str = "auto",
              variables: dict | None = None, echo: bool = True, check_dt: bool = True) -> dict:
    """Run ``scene`` into folder ``out``; return the summary (also written to summary.json).

    ``variables`` override the deck's index variables (settle_chunk,
    settle_max_chunks, settle_strict, flow_steps). Raises SceneError if dt is
    unstable (``check_dt=False`` only warns: for testing the run-time guards),
    RunError if a guard or LAMMPS stops the run (no summary then).
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    if np < 1:
        raise ValueError(f"--np must be >= 1, got {np}")
    if engine == "auto":
        engine = "python" if np == 1 else "lmp"
    if engine == "python" and np > 1:
        raise ValueError("the in-process python engine runs on one rank; use --engine lmp with --np > 1")
    scene = scene.normalised()
    geom = SiloGeometry(scene)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        stab = check_timestep(geom, strict=check_dt)
    for w in caught:
        print(f"silo-lmp run: warning: {w.message}", file=sys.stderr)
    out = Path(out).resolve()
    summary_path = out / SUMMARY_FILE
    clear_run_folder(out)  # never leave a stale summary, dump or log beside new results
    prepare(scene, out)
    t0 = time.perf_counter()
    if engine == "python":
        _run_python(out, variables or {}, echo)
    else:
        _run_subprocess(out, np, variables or {}, echo)
    wall = time.perf_counter() - t0
    log = (out / LOG_FILE).read_text(errors="replace")
    info = parse_log(log)
    if info.get("nan_in_thermo"):
        raise RunError("run produced NaN in the thermo output; results not written (lower dt)")
    summary = {
        "scene": scene_to_dict(scene),
        "seeds": {"fill": scene.seed, "rough_walls": scene.seed + ROUGH_SEED_OFFSET,
                  "recycler": scene.seed + RECYCLE_SEED_OFFSET},
        "versions": _versions(),
        "engine": engine,
        "np": np,
        "variables": dict(variables or {}),
        "steps": {"settle": info["settle_steps"], "hole_opened": info["hole_opened_step"],
                  "final": info["final_step"]},
        "settled": info["settled"],
        "atoms": info["atoms"],
        "wall_time_s": round(wall, 3),
        "stability": {"dt": scene.dt, "dt_max": stab.dt_max, "omega_max": stab.omega_max,
                      "guard_distance": stab.guard_distance},
        "geometry": geom.contract(),
        "files": sorted(p.name for p in out.iterdir() if p.is_file()),
    }
    _atomic_json(summary_path, summary)
    return summary
