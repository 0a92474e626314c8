"""Opt-in: custom_styles/ builds with find_package(LAMMPS) against an installed,
non-wheel LAMMPS, loads into that LAMMPS's own ``lmp`` and gives the wheel's physics.

Runs only when ``SILO_LAMMPS_DIR`` names an installed LAMMPS (built with
``-D BUILD_SHARED_LIBS=on -D PKG_PLUGIN=on`` plus GRANULAR, RIGID, MOLECULE and
EXTRA-FIX, then ``cmake --install``): either its install prefix or its
``lib*/cmake/LAMMPS`` folder.  Optional:

* ``SILO_LAMMPS_CXX``: C++ compiler for the plugin (e.g. the ``mpicxx`` LAMMPS was
  built with); default: CMake's choice, and LAMMPSConfig.cmake finds MPI itself.
* ``SILO_LAMMPS_MPIRUN``: the ``mpirun`` of that LAMMPS's MPI; adds a 2-rank run.

What is compared, and why these tolerances (positions in sigma):

* short run (SHORT_STEPS of falling and first collisions, hole plugged): the
  installed LAMMPS and the wheel start from the same data file, so only
  compiler/version roundoff (1e-16) differs, which grows to far below POS_TOL
  over these steps (as in test_deck_mpi.py); a plugin built against the wrong
  headers, integer sizes or MPI crashes or moves grains by orders of magnitude more.
* ``plugin load`` vs ``LAMMPS_PLUGIN_PATH``: same binary, same plugin, same input:
  bit-identical.
* flow with recycling (FLOW_SETTLE + FLOW_STEPS steps, hundreds of exits): the
  trajectories may decorrelate after many collisions if roundoff differs, so the
  discharge count is compared as a count: within EXIT_SIGMAS * sqrt(N) of the
  wheel's (Poisson bound; granular discharge is more regular than Poisson).

Takes about 30 s (plugin compile ~10 s, seven short LAMMPS runs).
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from silo_lmp.deck.canonical import inputs_dir

pytestmark = pytest.mark.validate

REPO = Path(__file__).resolve().parents[1]
WHEEL_BIN = Path(sys.executable).parent
ENV_DIR = "SILO_LAMMPS_DIR"
#: decks run by both LAMMPS builds: disks (pair gran/wca + nve/sphere) and triangles (rigid/small)
DECKS = ("disks_D10_W20_N1000", "triangles_D13_W40_N800")
#: short run: settle steps (hole plugged), no flow
SHORT_STEPS = 400
#: positions of the two builds must agree to this after SHORT_STEPS (sigma); see docstring
POS_TOL = 1e-6
#: flow check on the disks deck: settle steps then flow steps (grains reach the hole
#: after ~3000 steps of free fall and then exit, so recycling runs hundreds of times)
FLOW_SETTLE = 3000
FLOW_STEPS = 6000
#: the flow check is meaningless unless at least this many grains exited
MIN_EXITS = 100
#: exit counts of the two builds agree within this many sqrt(N)
EXIT_SIGMAS = 4.0
#: per-run wall-clock limit (s)
RUN_TIMEOUT = 300


def _config_dir(value: str) -> Path:
    path = Path(value).expanduser()
    if (path / "LAMMPSConfig.cmake").is_file():
        return path
    found = sorted(path.glob("lib*/cmake/LAMMPS/LAMMPSConfig.cmake"))
    if not found:
        raise pytest.UsageError(
            f"{ENV_DIR}={value!r}: expected a LAMMPS install prefix holding lib*/cmake/LAMMPS/"
            "LAMMPSConfig.cmake, or that folder itself (build LAMMPS with -D BUILD_SHARED_LIBS=on "
            "-D PKG_PLUGIN=on and run cmake --install)")
    return found[0].parent


@pytest.fixture(scope="module")
def lammps_install():
    """(config dir, lmp binary, environment for running it)."""
    value = os.environ.get(ENV_DIR)
    if not value:
        pytest.skip(f"set {ENV_DIR} to an installed LAMMPS (prefix or lib*/cmake/LAMMPS) to run")
    cfg = _config_dir(value)
    prefix = cfg.parents[2]
    lmp = prefix / "bin" / "lmp"
    if not lmp.is_file():
        raise pytest.UsageError(f"{ENV_DIR}={value!r}: no lmp executable at {lmp}")
    env = {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}
    # an installed lmp has no RUNPATH to its liblammps
    env["LD_LIBRARY_PATH"] = os.pathsep.join(
        [str(cfg.parents[1])] + [p for p in env.get("LD_LIBRARY_PATH", "").split(os.pathsep) if p])
    return cfg, lmp, env


@pytest.fixture(scope="module")
def plugin(lammps_install, tmp_path_factory):
    """Configure, build and install custom_styles/ as custom_styles/README.md section 2 says.

    Returns (built plugin, installed plugin folder, version string CMake reported)."""
    cfg, _, env = lammps_install
    root = tmp_path_factory.mktemp("find_package")
    build, prefix = root / "build", root / "install"
    cmd = ["cmake", "-S", str(REPO / "custom_styles"), "-B", str(build), f"-DLAMMPS_DIR={cfg}"]
    if os.environ.get("SILO_LAMMPS_CXX"):
        cmd.append(f"-DCMAKE_CXX_COMPILER={os.environ['SILO_LAMMPS_CXX']}")
    steps = [cmd, ["cmake", "--build", str(build), "-j2"], ["cmake", "--install", str(build), "--prefix", str(prefix)]]
    outputs = []
    for step in steps:
        out = subprocess.run(step, capture_output=True, text=True, env=env, timeout=RUN_TIMEOUT)
        assert out.returncode == 0, f"{' '.join(step)} failed:\n{(out.stdout + out.stderr)[-3000:]}"
        outputs.append(out.stdout)
    version = re.search(r"plugin built for LAMMPS '([^']+)'", outputs[0]).group(1)
    plugins = prefix / "lib" / "lammps" / "plugins"
    assert (plugins / "silolmpplugin.so").is_file()
    return build / "silolmpplugin.so", plugins, version


def _wrapper(work: Path, load: Path | None) -> Path:
    """Input that runs the unchanged deck, then writes every atom's final state."""
    lines = [f"plugin load {load}"] if load else []
    lines += ["include ${deck_dir}/in.silo",
              "write_dump all custom final.dump id type x y vx vy modify sort id format float %.17g"]
    path = work / "in.wrapper"
    path.write_text("\n".join(lines) + "\n")
    return path


def _run(cmd_prefix, deck: Path, work: Path, load: Path | None, env, settle: int, flow: int):
    """Run ``deck`` (unchanged) in ``work``; returns (screen text, final atoms sorted by id, exits)."""
    work.mkdir(parents=True)
    knobs = ["-var", "deck_dir", str(deck), "-var", "settle_chunk", str(settle), "-var", "settle_max_chunks",
             "1", "-var", "settle_strict", "0", "-var", "flow_steps", str(flow)]
    cmd = [*cmd_prefix, "-in", str(_wrapper(work, load)), "-log", "log.lammps", *knobs]
    out = subprocess.run(cmd, cwd=work, capture_output=True, text=True, env=env, timeout=RUN_TIMEOUT)
    text = out.stdout + out.stderr
    assert out.returncode == 0, f"{' '.join(cmd)} failed in {work}:\n{text[-3000:]}"
    rows = (work / "final.dump").read_text().splitlines()[9:]
    atoms = np.array([[float(v) for v in row.split()] for row in rows])
    exits_log = work / "exits.log"
    exits = 0
    if exits_log.is_file():
        exits = sum(1 for ln in exits_log.read_text().splitlines() if ln.strip() and not ln.startswith("#"))
    return text, atoms, exits


def _wheel_env():
    return {k: v for k, v in os.environ.items() if k != "LAMMPS_PLUGIN_PATH"}


def test_plugin_records_the_installed_version(lammps_install, plugin, tmp_path):
    """The version CMake parsed is the one that LAMMPS prints, so plugin load does not warn."""
    _, lmp, env = lammps_install
    built, _, version = plugin
    text, _, _ = _run([str(lmp)], inputs_dir(REPO) / DECKS[0], tmp_path / "run", built, env, 10, 0)
    printed = re.search(r"^LAMMPS \((\d+ \w+ \d+)", text, re.M).group(1)
    assert printed == version
    assert "compiled for LAMMPS version" not in text
    assert "Loading plugin: silo-lmp" in text


@pytest.mark.parametrize("name", DECKS)
def test_short_run_matches_wheel(name, lammps_install, plugin, tmp_path):
    _, lmp, env = lammps_install
    built, plugins, _ = plugin
    deck = inputs_dir(REPO) / name
    _, own, _ = _run([str(lmp)], deck, tmp_path / "own", built, env, SHORT_STEPS, 0)
    _, wheel, _ = _run([str(WHEEL_BIN / "lmp")], deck, tmp_path / "wheel", None, _wheel_env(), SHORT_STEPS, 0)
    assert own.shape == wheel.shape and np.array_equal(own[:, :2], wheel[:, :2])
    assert np.abs(own[:, 2:4] - wheel[:, 2:4]).max() < POS_TOL
    # the grains fell and collided, so agreement is not trivial
    assert np.abs(wheel[:, 4:6]).max() > 1.0


def test_plugin_path_equals_plugin_load(lammps_install, plugin, tmp_path):
    _, lmp, env = lammps_install
    built, plugins, _ = plugin
    deck = inputs_dir(REPO) / DECKS[0]
    _, loaded, _ = _run([str(lmp)], deck, tmp_path / "load", built, env, SHORT_STEPS, 0)
    text, auto, _ = _run([str(lmp)], deck, tmp_path / "path", None, {**env, "LAMMPS_PLUGIN_PATH": str(plugins)},
                         SHORT_STEPS, 0)
    assert f"Loaded 1 plugins from {plugins}" in text
    assert np.array_equal(loaded, auto)


def test_flow_with_recycling_matches_wheel(lammps_install, plugin, tmp_path):
    """fix silo/recycle and the silo_recycle command run in the installed LAMMPS."""
    _, lmp, env = lammps_install
    built, _, _ = plugin
    deck = inputs_dir(REPO) / DECKS[0]
    _, own, n_own = _run([str(lmp)], deck, tmp_path / "own", built, env, FLOW_SETTLE, FLOW_STEPS)
    _, wheel, n_wheel = _run([str(WHEEL_BIN / "lmp")], deck, tmp_path / "wheel", None, _wheel_env(),
                             FLOW_SETTLE, FLOW_STEPS)
    assert n_wheel >= MIN_EXITS
    assert abs(n_own - n_wheel) <= EXIT_SIGMAS * math.sqrt(n_wheel), (n_own, n_wheel)
    # recycling keeps every grain in the container
    assert len(own) == len(wheel)


def test_two_ranks_match_one_rank(lammps_install, plugin, tmp_path):
    mpirun = os.environ.get("SILO_LAMMPS_MPIRUN")
    if not mpirun:
        pytest.skip("set SILO_LAMMPS_MPIRUN to the mpirun of the installed LAMMPS's MPI to run")
    _, lmp, env = lammps_install
    built, _, _ = plugin
    deck = inputs_dir(REPO) / DECKS[0]
    _, one, _ = _run([str(lmp)], deck, tmp_path / "np1", built, env, SHORT_STEPS, 0)
    _, two, _ = _run([mpirun, "-np", "2", str(lmp)], deck, tmp_path / "np2", built, env, SHORT_STEPS, 0)
    assert np.array_equal(one[:, :2], two[:, :2])
    assert np.abs(one[:, 2:4] - two[:, 2:4]).max() < POS_TOL
