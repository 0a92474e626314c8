"""Bad-input corpus: every mistake a user can make gets a clear error, and nothing is lost or half-written.

Each case is one realistic mistake (a scene file in tests/corpus/scenes, a dump, an exit log, a run
folder, a command-line flag, a ``--var`` knob, an output folder, or a Python API call) with the
error it must produce: the key, value, file or frame named in the message. For every case:

* the command exits non-zero (2 = refused, 1 = analyzed but the flux could not be measured);
* no traceback reaches the user: stderr ends with one ``silo-lmp CMD: error: ...`` line;
* it finishes within ``CASE_SECONDS`` (nothing hangs);
* no input file changed (hashes before and after);
* nothing half-written looks complete: a refused command leaves no files in its output folder
  (no summary.json, analysis.json or deck), and no staging leftovers (``.partial-``).

Almost every case is validation only (no LAMMPS run): the command-line cases call ``cli.main`` in
process; a few run ``python -m silo_lmp.cli`` as a subprocess to check stderr end to end.
"""

from __future__ import annotations

import contextlib
import dataclasses
import hashlib
import json
import math
import os
import shutil
import signal
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from silo_lmp import cli
from silo_lmp.analysis import write_dump
from silo_lmp.analysis.exits import EXIT_LOG_COLUMNS, EXIT_LOG_MAGIC
from silo_lmp.run_folder import RunGeometry
from silo_lmp.run_folder.files import MARKER_FILE
from support.runs import fake_summary, write_fake_run

CORPUS = Path(__file__).parent / "corpus"
#: wall-clock limit of one case (s): validation-only cases take well under a second
CASE_SECONDS = 20
#: a subprocess case imports the package (LAMMPS, MDAnalysis, matplotlib) on a busy 2-core machine
SUBPROCESS_SECONDS = 60

# ------------------------------------------------------------------ the synthetic run the cases break
#: time step, dump interval (steps), frames: a 4000-step flow dumped every 100 steps
DT, EVERY, N_FRAMES = 1e-3, 100, 41
#: grains fall at constant speed V through the hole and are recycled from y = -1 to y = TOP - 1
N_GRAINS, V, TOP = 24, 5.0, 26.0
GEOMETRY = RunGeometry(grain_model="disk", grain_diameter=1.0, base_y=0.0, hole_lo=-3.0, hole_hi=3.0,
                       x_lo=-10.0, x_hi=10.0, gravity=10.0, dt=DT, disk_diameter=1.0, moment_of_inertia=0.125)
#: the scene part of the synthetic summary: a continuous-feed run with a grain dump
SCENE = {"name": "run", "protocol": {"flow": {"mode": "recycle"}},
         "outputs": {"dump": {"file": "dump.lammpstrj", "phases": ["flow"]}}}
#: flags that let `analyze` read a foreign dump of this geometry
FOREIGN = ["--base-y", "0", "--hole", "-3", "3", "--walls", "-10", "10", "--grain-diameter", "1",
           "--gravity", "10", "--dt", "0.001"]
#: statistics that fit the synthetic run (4 blocks of 1000 steps)
FAST = ["--block-steps", "1000", "--sample-steps", "200", "--steady", "none", "--no-figures", "--quiet"]


def make_run_folder(folder: Path) -> int:
    """A run folder as `silo-lmp run` writes it (dump, exit log, summary.json) of a uniform stream
    of grains through the hole; returns the number of exits."""
    k = np.arange(N_GRAINS)
    folder.mkdir(parents=True)
    x = -2.5 + (k % 6) * 1.0
    y0 = -1.0 + (k + 0.5) * TOP / N_GRAINS
    frames = []
    for f in range(N_FRAMES):
        t = f * EVERY * DT
        y = -1.0 + np.mod(y0 + 1.0 - V * t, TOP)
        frames.append({"step": f * EVERY, "box": ((-12.0, 12.0), (-3.0, 27.0), (-0.5, 0.5)),
                       "atoms": {"id": k + 1, "type": np.ones(N_GRAINS), "x": x, "y": y, "z": np.zeros(N_GRAINS),
                                 "vx": np.zeros(N_GRAINS), "vy": np.full(N_GRAINS, -V), "vz": np.zeros(N_GRAINS),
                                 "omegaz": np.zeros(N_GRAINS)}})
    write_dump(folder / "dump.lammpstrj", frames)
    t_end = (N_FRAMES - 1) * EVERY * DT
    exits = [(int(round(y0[i] / V / DT)), i + 1, float(x[i])) for i in range(N_GRAINS) if 0 < y0[i] / V <= t_end]
    lines = [EXIT_LOG_MAGIC, "# columns: " + " ".join(EXIT_LOG_COLUMNS)]
    lines += [f"{s} {i} {xi!r} 0.0 {-V!r}" for s, i, xi in sorted(exits)]
    (folder / "exits.log").write_text("\n".join(lines) + "\n")
    summary = dataclasses.replace(fake_summary(GEOMETRY, final=(N_FRAMES - 1) * EVERY, wall_time_s=2.0, scene=SCENE),
                                  exits=len(exits))   # the recycler's count, as a run records it
    write_fake_run(folder, summary, extra_files=("dump.lammpstrj", "exits.log"))
    return len(exits)


@pytest.fixture(scope="module")
def inputs(tmp_path_factory):
    """The good inputs that the cases break: a run folder, the same dump alone (foreign), a small
    valid scene, a pile-at-rest scene, and a plain file."""
    base = tmp_path_factory.mktemp("corpus_inputs")
    n_exits = make_run_folder(base / "run")
    (base / "foreign").mkdir()
    shutil.copy(base / "run" / "dump.lammpstrj", base / "foreign" / "stream.lammpstrj")
    (base / "scene.yaml").write_text("name: small\ngrains: {n: 200}\ncontainer: {width: 20, hole: 8}\n"
                                     "protocol: {flow: {steps: 1000}}\n")
    (base / "rest.yaml").write_text("name: rest\ngrains: {n: 200}\ncontainer: {width: 20, hole: 8}\n"
                                    "protocol: {flow: {mode: none}}\n")
    (base / "notes.txt").write_text("a user's file\n")
    return {"base": base, "n_exits": n_exits}


# ------------------------------------------------------------------ checks shared by every case
@contextlib.contextmanager
def time_limit(seconds: int, what: str):
    def fail(signum, frame):
        raise TimeoutError(f"{what} took longer than {seconds} s")

    old = signal.signal(signal.SIGALRM, fail)
    signal.alarm(seconds)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def digest(paths) -> dict:
    """sha256 of every file under ``paths`` (files or folders)."""
    out = {}
    for p in map(Path, paths):
        files = [p] if p.is_file() else sorted(q for q in p.rglob("*") if q.is_file()) if p.is_dir() else []
        for f in files:
            out[str(f)] = hashlib.sha256(f.read_bytes()).hexdigest()
    return out


def assert_nothing_half_written(out: Path, code: int, runs_done: bool = False) -> None:
    """No staging leftovers; a refused command left no output file (silo-lmp's ownership marker,
    which records what it wrote, is not an output). ``runs_done``: the refusal came at the set level,
    after the runs' own analyses, which may be there but only complete (with their analysis.json)."""
    leftovers = [p for p in out.parent.rglob("*") if ".partial-" in p.name]
    assert not leftovers, f"staging leftovers: {leftovers}"
    if not out.exists():
        return
    files = [p for p in out.rglob("*") if p.is_file() and p.name != MARKER_FILE]
    if code == 1:   # analyzed, flux not measured: every analysis.json says so
        for a in out.rglob("analysis.json"):
            assert json.loads(a.read_text())["flux_measured"] is False
        return
    if runs_done:
        for f in files:
            assert f.parent != out and (f.parent / "analysis.json").is_file(), f"half-written: {f}"
        return
    assert not files, f"a refused command left files in {out}: {files}"


def run_cli(argv, capsys, what):
    with time_limit(CASE_SECONDS, what):
        try:
            rc = cli.main(argv)
        except SystemExit as e:      # argparse refuses a flag
            rc = e.code
    cap = capsys.readouterr()
    return rc, cap.err


def check_refusal(argv, expect, code, capsys, watched, out: Path, what: str, runs_done: bool = False):
    before = digest(watched)
    rc, err = run_cli(argv, capsys, what)
    assert "Traceback" not in err, err
    assert rc == code, f"{what}: exit {rc} (expected {code}); stderr:\n{err}"
    line = [ln for ln in err.strip().splitlines() if ln.strip()][-1]
    assert line.startswith(("silo-lmp", "usage:")) or "error:" in line, line
    for frag in expect:
        assert frag in err, f"{what}: {frag!r} not in the message:\n{err}"
    assert digest(watched) == before, f"{what}: an input file changed"
    assert_nothing_half_written(out, code, runs_done)
    return err


def expand(argv, inputs, tmp_path):
    base = inputs["base"]
    subs = {"{run}": str(base / "run"), "{dump}": str(base / "foreign" / "stream.lammpstrj"),
            "{scene}": str(base / "scene.yaml"), "{rest}": str(base / "rest.yaml"),
            "{file}": str(base / "notes.txt"), "{out}": str(tmp_path / "out"), "{corpus}": str(CORPUS)}
    out = []
    for a in argv:
        for k, v in subs.items():
            a = a.replace(k, v)
        out.append(a)
    return out


# ------------------------------------------------------------------ 1. scene files (tests/corpus/scenes)
#: file -> fragments of the message (besides the file name, always checked); refused by `silo-lmp deck`
SCENES = {
    "empty.yaml": ["no keys", "--default"],
    "comments_only.yaml": ["no keys"],
    "top_level_zero.yaml": ["scene = 0", "top level must be a mapping"],
    "top_level_list.yaml": ["top level must be a mapping"],
    "top_level_string.yaml": ["top level must be a mapping"],
    "duplicate_top_key.yaml": ["container", "given twice", "line 1"],
    "duplicate_nested_key.yaml": ["grains.n", "given twice", "line 2"],
    "bad_indent.yaml": ["not valid YAML", "line 3"],
    "tab_indent.yaml": ["not valid YAML", "'\\t'"],
    "unclosed_brace.yaml": ["not valid YAML"],
    "recursive_alias.yaml": ["recursive YAML alias", "line 2", "write the values out"],
    "recursive_alias_top.yaml": ["recursive YAML alias", "line 1"],
    "binary.yaml": ["binary file"],
    "utf16.yaml": ["UTF-16", "save it as UTF-8"],
    "latin1.yaml": ["not UTF-8"],
    "unknown_top_key.yaml": ["grain = ", "unknown key", "allowed keys here: name, seed, grains"],
    "unknown_nested_key.yaml": ["grains.colour = 'red'", "unknown key"],
    "grains_null.yaml": ["grains = None", "not null"],
    "container_list.yaml": ["container = [30, 6]", "expected a mapping"],
    "hole_zero.yaml": ["container.hole = 0.0", "no grain can pass"],
    "hole_tenth_d.yaml": ["container.hole = 0.1", "no grain can pass", "mode: none"],
    "hole_one_d.yaml": ["container.hole = 1.0", "no grain can pass"],
    "hole_triangle_too_narrow.yaml": ["container.hole = 2.5", "narrowest triangle grain is 2.678"],
    "hole_negative.yaml": ["container.hole = -2.0", ">= 0"],
    "hole_nan.yaml": ["container.hole = nan", "finite number"],
    "hole_not_below_width.yaml": ["container.hole = 25.0", "smaller than container.width = 20"],
    "width_inf.yaml": ["container.width = inf", "finite number"],
    "width_string.yaml": ["container.width = 'wide'", "expected a number"],
    "width_bool.yaml": ["container.width = True", "expected a number"],
    "width_quoted_number.yaml": ["container.width = '50'", "expected a number"],
    "width_one_grain.yaml": ["container.width = 1.5", "at least two grains"],
    "height_too_low.yaml": ["grains.n = 3000", "container.height = 10"],
    "n_zero.yaml": ["grains.n = 0", "positive integer"],
    "n_fraction.yaml": ["grains.n = 150.5", "expected an integer"],
    "n_huge.yaml": ["grains.n = 100000000000", "at most 2147483647"],
    "n_too_many.yaml": ["grains.n = 20000000", "at most 10000000"],
    "n_string.yaml": ["grains.n = 'many'", "expected an integer"],
    "n_null.yaml": ["grains.n = None", "not null"],
    "model_typo.yaml": ["grains.model = 'disc'", "one of disk, triangle"],
    "spacing_on_disks.yaml": ["grains.spacing = 1.6", "only triangular grains"],
    "triangle_spacing_small.yaml": ["grains.spacing = 0.9", "would overlap"],
    "triangle_rough_walls.yaml": ["container.walls.type = 'rough'", "rigid triangles"],
    "triangle_transverse.yaml": ["grains.transverse = True", "normal damping only"],
    "rotation_string.yaml": ["grains.rotation = 'yes'", "true or false"],
    "walls_type_typo.yaml": ["container.walls.type = 'rugh'", "one of granular, rough, elastic, periodic"],
    "walls_type_wood.yaml": ["container.walls.type = 'wood'", "one of granular"],
    "walls_string.yaml": ["container.walls = 'granular'", "expected a mapping"],
    "base_spacing_tiny.yaml": ["container.walls.base_spacing = 0.0001", "wall disks", "more than 100000"],
    "side_spacing_tiny.yaml": ["container.walls.side_spacing = 0.001", "wall disks"],
    "side_spacing_leaky.yaml": ["container.walls.side_spacing = 1.5", "cannot pass through the wall"],
    "rough_temperature_negative.yaml": ["container.walls.rough_temperature = -0.1", ">= 0"],
    "dt_nan.yaml": ["dt = nan", "finite number"],
    "dt_zero.yaml": ["dt = 0.0", "> 0"],
    "dt_negative.yaml": ["dt = -0.001", "> 0"],
    "dt_with_unit.yaml": ["dt = '5e-4 s'", "expected a number"],
    "gravity_negative.yaml": ["gravity = -10.0", "> 0"],
    "gravity_inf.yaml": ["gravity = inf", "finite number"],
    "mass_nan.yaml": ["grains.mass = nan", "finite number"],
    "mass_zero.yaml": ["grains.mass = 0.0", "> 0"],
    "epsilon_negative.yaml": ["grains.epsilon = -1.0", "> 0"],
    "mu_negative.yaml": ["grains.mu = -0.5", ">= 0"],
    "gamma_n_inf.yaml": ["grains.gamma_n = inf", "finite number"],
    "sigma_string.yaml": ["grains.sigma = 'one'", "expected a number"],
    "rest_ke_nan.yaml": ["protocol.settle.rest_ke = nan", "finite number"],
    "fill_speed_nan.yaml": ["protocol.fill.speed = nan", "finite number"],
    "fill_packing_high.yaml": ["protocol.fill.packing = 0.7", "area fraction"],
    "flow_steps_1e11.yaml": ["protocol.flow.steps = 100000000000", "at most 2147483647"],
    "flow_steps_negative.yaml": ["protocol.flow.steps = -100", ">= 0"],
    "flow_steps_fraction.yaml": ["protocol.flow.steps = '2.5e3.5'", "expected an integer"],
    "flow_mode_typo.yaml": ["protocol.flow.mode = 'recycling'", "one of recycle, periodic, single, none"],
    "flow_every_zero.yaml": ["protocol.flow.every = 0", "positive integer"],
    "entry_speed_zero.yaml": ["protocol.flow.entry_speed = 0.0", "> 0"],
    "settle_chunk_zero.yaml": ["protocol.settle.chunk = 0", "positive integer"],
    "settle_max_chunks_negative.yaml": ["protocol.settle.max_chunks = -1", "positive integer"],
    "guards_min_distance_large.yaml": ["protocol.guards.min_distance = 2.0", "below the contact distance"],
    "dump_columns_string.yaml": ["outputs.dump.columns = 'id x y z'", "list of strings"],
    "dump_columns_unknown.yaml": ["outputs.dump.columns", "'pressure'", "expected one of id, type"],
    "dump_columns_mol_disks.yaml": ["outputs.dump.columns", "no molecule id"],
    "dump_columns_empty.yaml": ["outputs.dump.columns = []", "at least one column"],
    "dump_every_zero.yaml": ["outputs.dump.every = 0", "positive step interval"],
    "dump_phases_string.yaml": ["outputs.dump.phases = 'flow'", "list of strings"],
    "dump_flow_only_mode_none.yaml": ["outputs.dump.phases = ['flow']", "never be written"],
    "restart_mode_none.yaml": ["outputs.restart", "no flow"],
    "thermo_zero.yaml": ["outputs.thermo = 0", "positive step interval"],
    "wall_forces_no_dump.yaml": ["outputs.wall_forces = True", "needs outputs.dump"],
    "wall_forces_rough.yaml": ["outputs.wall_forces = True", "container.walls.type = rough"],
    "seed_zero.yaml": ["seed = 0", "1..900000000"],
    "seed_fraction.yaml": ["seed = 1.5", "expected an integer"],
    "name_space.yaml": ["name = 'my silo'", "without spaces"],
    "name_slash.yaml": ["name = 'runs/d10'", "slashes"],
    "name_number.yaml": ["name = 10", "expected a string"],
}
#: refused by `silo-lmp run` before LAMMPS starts (the time-step check): dt, the file and the keys
STIFF_SCENES = {
    "stiff_gamma_n.yaml": ["dt = 0.001", "stability limit", "grains.gamma_n = 100000"],
    "stiff_gravity.yaml": ["dt = 0.001", "stability limit", "gravity = 100000"],
    "stiff_light_grains.yaml": ["dt = 0.001", "stability limit", "grains.gamma_n = 100"],
    "stiff_epsilon.yaml": ["dt = 0.001", "stability limit", "grains.epsilon = 1e+06"],
}


def test_every_corpus_scene_has_its_expected_error():
    on_disk = {p.name for p in (CORPUS / "scenes").iterdir()}
    assert on_disk == set(SCENES) | set(STIFF_SCENES)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_bad_scene_file(name, capsys, tmp_path):
    f = CORPUS / "scenes" / name
    out = tmp_path / "out"
    check_refusal(["deck", str(f), "-o", str(out)], [str(f)] + SCENES[name], 2, capsys, [f], out, name)


@pytest.mark.parametrize("name", sorted(STIFF_SCENES))
def test_stiff_scene_names_the_keys_and_the_file(name, capsys, tmp_path):
    f = CORPUS / "scenes" / name
    out = tmp_path / "out"
    check_refusal(["run", str(f), "--out", str(out), "--quiet"], [str(f)] + STIFF_SCENES[name], 2, capsys,
                  [f], out, name)


# ------------------------------------------------------------------ 2. command-line cases
@dataclass(frozen=True)
class Case:
    id: str
    argv: tuple
    expect: tuple
    code: int = 2
    runs_done: bool = False     # refused at the set level: the runs' complete analyses may be there


def C(id, argv, *expect, code=2, runs_done=False):
    return Case(id, tuple(argv.split()) if isinstance(argv, str) else tuple(argv), expect, code, runs_done)


#: wrong flags of run / deck / the command line itself
FLAGS = [
    C("run_no_scene", "run --out {out}", "give a scene file or --default"),
    C("run_scene_and_default", "run {scene} --default --out {out}", "not both"),
    C("deck_no_scene", "deck -o {out}", "give a scene file or --default"),
    C("run_np_zero", "run {scene} --out {out} --np 0", "--np must be a positive integer"),
    C("run_np_above_cores", "run {scene} --out {out} --np 64", "--np 64", "CPU cores", "--oversubscribe"),
    C("run_np_text", "run {scene} --out {out} --np two", "invalid int value"),
    C("run_python_engine_two_ranks", "run {scene} --out {out} --engine python --np 2 --oversubscribe",
      "in-process python engine runs on one rank"),
    C("run_missing_scene", "run {corpus}/scenes/missing.yaml --out {out}", "missing.yaml does not exist"),
    C("run_scene_is_a_folder", "run {corpus}/scenes --out {out}", "is a folder, not a scene file"),
    C("deck_scene_is_a_folder", "deck {corpus} -o {out}", "is a folder"),
    C("unknown_command", "frobnicate {scene}", "invalid choice"),
    C("analyze_without_out", "analyze {run}", "--out"),
    C("run_engine_typo", "run {scene} --out {out} --engine lammps", "invalid choice"),
]
#: --var knobs: checked before LAMMPS starts
VARS = [
    C("var_unknown", "run {scene} --out {out} --var flow_step=100", "--var flow_step", "unknown knob",
      "flow_steps"),
    C("var_case", "run {scene} --out {out} --var FLOW_STEPS=100", "--var FLOW_STEPS", "unknown knob"),
    C("var_text", "run {scene} --out {out} --var flow_steps=abc", "--var flow_steps = 'abc'", "integer in 0.."),
    C("var_negative", "run {scene} --out {out} --var flow_steps=-5", "--var flow_steps = '-5'"),
    C("var_fraction", "run {scene} --out {out} --var flow_steps=2.5", "--var flow_steps = '2.5'"),
    C("var_too_large", "run {scene} --out {out} --var flow_steps=1e11", "--var flow_steps = '1e11'",
      "2147483647"),
    C("var_strict_yes", "run {scene} --out {out} --var settle_strict=yes", "--var settle_strict = 'yes'",
      "0 or 1"),
    C("var_strict_two", "run {scene} --out {out} --var settle_strict=2", "--var settle_strict = '2'"),
    C("var_chunk_zero", "run {scene} --out {out} --var settle_chunk=0", "--var settle_chunk = '0'",
      "integer in 1.."),
    C("var_max_chunks_negative", "run {scene} --out {out} --var settle_max_chunks=-1",
      "--var settle_max_chunks = '-1'"),
    C("var_deck_dir", "run {scene} --out {out} --var deck_dir=/nowhere", "--var deck_dir", "set by the runner"),
    C("var_empty_name", "run {scene} --out {out} --var =5", "--var  = '5'", "unknown knob"),
    C("var_no_equals", "run {scene} --out {out} --var flow_steps", "--var expects NAME=VALUE"),
    C("var_twice", "run {scene} --out {out} --var flow_steps=10 --var flow_steps=20", "--var flow_steps given twice"),
    C("var_empty_value", "run {scene} --out {out} --var flow_steps=", "--var flow_steps = ''"),
    C("var_unused_by_scene", "run {rest} --out {out} --var flow_steps=100", "--var flow_steps",
      "protocol.flow.mode = none"),
]
#: output folders that cannot be written
OUT_FOLDERS = [
    C("run_out_is_a_file", "run {scene} --out {file}", "--out", "notes.txt: exists and is not a folder"),
    C("run_out_under_a_file", "run {scene} --out {file}/run1", "notes.txt is a file, so no folder"),
    C("run_out_empty_name", ["run", "{scene}", "--out", ""], "--out: empty folder name"),
    C("run_out_device", "run {scene} --out /dev/null", "/dev/null: exists and is not a folder"),
    C("deck_out_is_a_file", "deck {scene} -o {file}", "-o", "exists and is not a folder"),
    C("deck_out_under_a_file", "deck {scene} -o {file}/deck", "is a file, so no folder"),
    C("deck_out_in_proc", "deck {scene} -o /proc/silo-corpus-deck", "/proc/silo-corpus-deck"),
    C("analyze_out_is_a_file", "analyze {run} --out {file}", "--out", "exists and is not a folder"),
    C("analyze_out_under_a_file", "analyze {run} --out {file}/res", "is a file, so no folder"),
    C("analyze_out_in_proc", "analyze {run} --out /proc/silo-corpus-res " + " ".join(FAST), "/proc/silo-corpus-res"),
]
#: analyze options on the good run folder (or the same dump as a foreign one)
A = "analyze {run} --out {out} " + " ".join(FAST) + " "
ANALYZE = [
    C("block_steps_zero", A + "--block-steps 0", "block_steps (--block-steps) = 0", ">= 1"),
    C("blocks_one", A + "--blocks 1", "n_blocks (--blocks) = 1", ">= 2"),
    C("sample_steps_zero", A + "--sample-steps 0", "sample_steps (--sample-steps) = 0"),
    C("stride_zero", A + "--stride 0", "map_stride (--stride) = 0"),
    C("paths_frames_zero", A + "--paths-frames 0", "paths_frames (--paths-frames) = 0"),
    C("bin_zero", A + "--bin 0", "bin_size (--bin) = 0.0", "> 0"),
    C("bin_negative", A + "--bin -1", "bin_size (--bin) = -1.0"),
    C("bin_nan", A + "--bin nan", "bin_size (--bin) = nan"),
    C("bin_tiny_memory", A + "--bin 1e-4", "bin_size (--bin) = 0.0001", "bins, more than", "GiB"),
    C("cg_gaussian_without_width", A + "--cg gaussian", "cg_width (--cg-width) = None", "needs a width"),
    C("cg_width_with_bins", A + "--cg-width 0.5", "cg_width (--cg-width) = 0.5", "only the gaussian kernel"),
    C("cg_width_negative", A + "--cg gaussian --cg-width -1", "cg_width (--cg-width) = -1.0"),
    C("gravity_negative", A + "--gravity -10", "--gravity", "gravity must be > 0, got -10.0"),
    C("gravity_nan", A + "--gravity nan", "--gravity", "finite number"),
    C("dt_zero", A + "--dt 0", "--dt", "dt must be > 0"),
    C("dt_inf", A + "--dt inf", "--dt", "finite number"),
    C("inertia_negative", A + "--inertia -1", "--inertia", "moment_of_inertia must be >= 0, got -1.0"),
    C("mass_zero", A + "--mass 0", "--mass", "mass must be > 0"),
    C("grain_diameter_zero", A + "--grain-diameter 0", "--grain-diameter", "grain_diameter must be > 0"),
    C("walls_far_outside", A + "--walls -1000 1000", "side walls [-1000.0, 1000.0] lie outside the box"),
    C("walls_reversed", A + "--walls 10 -10", "--walls", "x_hi (-10.0) must exceed x_lo (10.0)"),
    C("hole_reversed", A + "--hole 3 -3", "--hole", "hole_hi (-3.0) must exceed hole_lo (3.0)"),
    C("base_outside_box", A + "--base-y 100", "base_y = 100.0 is outside the box height"),
    C("steady_before_start", "analyze {run} --out {out} --no-figures --quiet --block-steps 1000 "
      "--sample-steps 200 --steady -5", "steady start t = -5", "outside the measured span [0, 4)"),
    C("steady_after_end", "analyze {run} --out {out} --no-figures --quiet --block-steps 1000 "
      "--sample-steps 200 --steady 10", "steady start t = 10", "outside the measured span"),
    C("steady_text", A + "--steady soon", "--steady expects auto, none or a start time, got 'soon'"),
    C("steady_nan", "analyze {run} --out {out} --no-figures --quiet --steady nan",
      "steady (--steady) = nan"),
    C("column_unknown_quantity", A + "--column pressure=c_p", "columns (--column) = 'pressure=c_p'",
      "unknown quantity"),
    C("column_not_in_dump", A + "--column omegaz=c_spin", "column mapping omegaz=c_spin", "no column 'c_spin'",
      "dump.lammpstrj"),
    C("column_without_equals", A + "--column omegaz", "--column expects NAME=DUMPCOLUMN"),
    C("column_twice", A + "--column omegaz=omegaz --column omegaz=vz", "--column omegaz given twice"),
    C("column_empty_target", A + "--column omegaz=", "the dump column must be a non-empty name"),
    C("single_pass_zero", A + "--single-pass 0", "--single-pass = 0.0", "bin time > 0"),
    C("single_pass_nan", A + "--single-pass nan", "--single-pass = nan"),
    C("single_pass_tiny_bin", A + "--single-pass 1e-9", "bin_time (--single-pass) = 1e-09", "time series of 4e+09 bins",
      runs_done=True),
    C("grain_types_absent", A + "--grain-types 9", "no atoms of grain types ['9'] (types present: ['1'])"),
    C("base_y_at_the_top", A + "--base-y 27", "exits.log: only 0%", "or is the geometry wrong"),
    C("bootstrap_negative", A + "--bootstrap -1", "--bootstrap = -1"),
    C("min_ratio_nan", A + "--min-ratio nan", "--min-ratio = nan"),
    C("log_count_mismatch", A + "--log {run}/exits.log --log {run}/exits.log",
      "--log given 2 times for 1 dumps"),
    C("log_missing", A + "--log {run}/nothing.log", "--log", "nothing.log: no such exit log"),
    C("open_step_negative", A + "--open-step -5", "open_step (--open-step) = -5"),
    C("open_step_past_the_last_step", A + "--open-step 99999", "open_step (--open-step) = 99999",
      "after the last step of the run", "from 0 to 3999"),
    C("open_step_at_the_last_frame_foreign", "analyze {dump} --out {out} --open-step 4000 " + " ".join(FOREIGN + FAST),
      "open_step (--open-step) = 4000", "after the last frame of", "stream.lammpstrj", "from 0 to 3999"),
    C("same_run_twice", "analyze {run} {run} --out {out} " + " ".join(FAST), "is the same file as that of",
      "count twice in the set fit"),
    C("same_dump_by_another_path", "analyze {run} {run}/../run/dump.lammpstrj --out {out} " + " ".join(FAST),
      "is the same file as that of"),
    C("same_dump_copied", "analyze {run} {dump} --out {out} " + " ".join(FOREIGN + FAST),
      "stream.lammpstrj is a copy (same content) of", "give each run once"),
    C("jump_zero", A + "--jump 0", "jump (--jump) = 0.0"),
    C("profile_dy_zero", A + "--profile-dy 0", "profile_dy (--profile-dy) = 0.0"),
    C("equilibration_typo", A + "--equilibration auto", "invalid choice"),
    C("block_steps_text", A + "--block-steps many", "invalid int value"),
    C("no_such_input", "analyze {run}/../nothing --out {out}", "nothing: no such dump file or run folder"),
    C("foreign_dump_without_geometry", "analyze {dump} --out {out}", "foreign dump", "give --base-y --hole "
      "--grain-diameter"),
    C("foreign_dump_walls_outside", "analyze {dump} --out {out} --base-y 0 --hole -3 3 --walls -500 500 "
      "--grain-diameter 1 " + " ".join(FAST), "stream.lammpstrj frame 0", "lie outside the box"),
    C("foreign_dump_log_of_another_run", "analyze {dump} --out {out} --log {corpus}/exit_logs/extra_exits.log "
      + " ".join(FOREIGN + FAST), "extra_exits.log: 24 exits in the time span of", "which shows 18", "another run",
      "--accept-log"),
    C("flux_not_measured", "analyze {run} --out {out} --no-figures --quiet --block-steps 3000 --sample-steps 200 "
      "--steady none", "the flux could not be measured for run", "too short for 2 blocks", code=1),
]
CLI_CASES = FLAGS + VARS + OUT_FOLDERS + ANALYZE


@pytest.mark.parametrize("case", CLI_CASES, ids=[c.id for c in CLI_CASES])
def test_bad_command_line(case, inputs, capsys, tmp_path):
    base = inputs["base"]
    argv = expand(case.argv, inputs, tmp_path)
    expect = [e.replace("{out}", str(tmp_path / "out")) for e in case.expect]
    check_refusal(argv, expect, case.code, capsys, [base], tmp_path / "out", case.id, case.runs_done)


def test_the_inputs_the_cases_break_are_good(inputs, capsys, tmp_path):
    """Each case is one mistake away from a working command: the run folder analyses (flux = exits /
    time of the synthetic stream), the foreign dump too, and the scenes validate."""
    base = inputs["base"]
    out = tmp_path / "good"
    assert cli.main(["analyze", str(base / "run"), "--out", str(out), *FAST]) == 0
    a = json.loads((out / "run" / "analysis.json").read_text())
    t_span = (N_FRAMES - 1) * EVERY * DT
    assert a["flux_measured"] and a["problems"] == []
    # one block of 1000 steps counts whole grains: discreteness of one exit per block
    assert abs(a["flux_log"]["flux"]["mean"] - inputs["n_exits"] / t_span) <= 1.0 / (1000 * DT)
    assert a["exits_log"]["dump_minus_log_in_span"] == 0
    assert cli.main(["analyze", str(base / "foreign" / "stream.lammpstrj"), "--out", str(tmp_path / "g2"),
                     *FOREIGN, *FAST]) == 0
    for scene in ("scene.yaml", "rest.yaml"):
        assert cli.main(["deck", str(base / scene), "-o", str(tmp_path / scene)]) == 0
    capsys.readouterr()


# ------------------------------------------------------------------ 3. dumps, exit logs, run folders
#: foreign dumps in tests/corpus/dumps, analyzed with the geometry flags: the file and frame named
DUMPS = {
    "empty.lammpstrj": ["empty.lammpstrj: empty dump file"],
    "truncated.lammpstrj": ["truncated.lammpstrj: frame 2", "truncated"],
    "bad_header.lammpstrj": ["bad_header.lammpstrj: frame 0", "expected 'ITEM: TIMESTEP'"],
    "atom_count_changes.lammpstrj": ["atom count changes from 4 (frame 0) to 3 at frame 2"],
    "duplicate_id_frame0.lammpstrj": ["frame 0 (step 0): atom id 2 occurs 2 times"],
    "duplicate_id_frame2.lammpstrj": ["frame 2 (step 200): atom id 3 occurs 2 times"],
    "ids_change.lammpstrj": ["frame 1 (step 100): atom ids differ from frame 0"],
    "nan_position.lammpstrj": ["frame 1 (step 100)", "non-finite positions"],
    "no_velocities.lammpstrj": ["vx", "vy", "vz", "not in the dump"],
    "no_z.lammpstrj": ["positions need x y z"],
    "steps_decrease.lammpstrj": ["steps do not increase at frame 2 (step 100 after 200)"],
    "binary.lammpstrj": ["binary.lammpstrj: frame 0", "corrupt or truncated"],
    "utf16.lammpstrj": ["utf16.lammpstrj: frame 0", "corrupt or truncated"],
    "units_item.lammpstrj": ["ITEM: UNITS", "dump_modify units/time"],
    "non_numeric_step.lammpstrj": ["frame 1: bad timestep line"],
    "inf_spin.lammpstrj": ["frame 2 (step 200): non-finite omegaz for atom id 2"],
}
#: one frame: nothing to measure a flux over -> analyzed, exit status 1
DUMPS_UNMEASURED = {"single_frame.lammpstrj": ["flux could not be measured for single_frame", "t_end (0.0)"]}
#: exit logs in tests/corpus/exit_logs, given with --log to the good run folder
EXIT_LOGS = {
    "wrong_magic.log": ["wrong_magic.log: line 1 is '# exit log'", "expected '# silo-lmp exit log v1'"],
    "wrong_columns.log": ["wrong_columns.log: line 2: columns"],
    "non_numeric.log": ["non_numeric.log: line 4: non-numeric field"],
    "nan_field.log": ["nan_field.log: line 4", "finite x vx vy"],
    "negative_step.log": ["negative_step.log: line 3", "step >= 0"],
    "id_zero.log": ["id_zero.log: line 3", "grain id >= 1"],
    "truncated_line.log": ["truncated_line.log: line 4: 3 fields, expected 5", "truncated file?"],
    "empty.log": ["empty.log: line 1 is ''"],
    "binary.log": ["binary.log: line 1"],
    "utf16.log": ["utf16.log: line 1"],
    "after_the_run.log": ["after_the_run.log: exits up to step 6100, after the last step 4000",
                          "another run"],
    "another_run.log": ["another_run.log: only", "match an exit of the same grain", "another run"],
    "extra_exits.log": ["extra_exits.log: 24 exits, but the run in", "counted 18 (summary.json exits)",
                        "another run", "--accept-log"],
}
#: run folders in tests/corpus/run_folders (exit log and summary.json, no dump)
RUN_FOLDERS = {
    "no_dump_no_log": ["run folder has neither dump.lammpstrj nor exits.log"],
    "run_did_not_finish": ["the run did not finish (no summary.json", "outputs are incomplete"],
    "summary_not_json": ["summary.json: not valid JSON"],
    "summary_is_a_list": ["summary.json: expected a JSON object, got list"],
    "summary_binary": ["summary.json: not valid JSON", "can't decode"],
    "summary_future_version": ["summary.json: summary version 7"],
    "steps_not_an_object": ["summary.json: 'steps' must be an object, got 'many'"],
    "no_geometry": ["summary.json: geometry: expected a mapping"],
    "geometry_missing_keys": ["missing key(s) ['base_y', 'hole_lo']"],
    "geometry_negative_gravity": ["summary.json: geometry: gravity must be > 0, got -10.0"],
    "geometry_negative_inertia": ["geometry: moment_of_inertia must be >= 0, got -0.125"],
    "geometry_text_number": ["summary.json: geometry: hole_lo = 'left' is not a number"],
    "geometry_hole_reversed": ["hole_hi (-3.0) must exceed hole_lo (3.0)"],
    "geometry_nan_diameter": ["geometry: grain_diameter must be a finite number, got nan"],
    "log_only_no_final_step": ["summary.json: no steps.final"],
    "log_before_hole_opened": ["exits from step 100, before the hole opened (step 2000)", "another run"],
    "log_after_final_step": ["exits up to step 3500, after the last step 2000"],
}
RUN_FOLDERS_UNMEASURED = {"log_only_too_short": ["flux could not be measured for log_only_too_short"]}


def test_every_corpus_file_has_its_expected_error():
    assert {p.name for p in (CORPUS / "dumps").iterdir()} == set(DUMPS) | set(DUMPS_UNMEASURED)
    assert {p.name for p in (CORPUS / "exit_logs").iterdir()} == set(EXIT_LOGS)
    assert {p.name for p in (CORPUS / "run_folders").iterdir()} == set(RUN_FOLDERS) | set(RUN_FOLDERS_UNMEASURED)


@pytest.mark.parametrize("name", sorted(DUMPS) + sorted(DUMPS_UNMEASURED))
def test_bad_dump(name, capsys, tmp_path):
    f = CORPUS / "dumps" / name
    code = 1 if name in DUMPS_UNMEASURED else 2
    expect = (DUMPS_UNMEASURED if code == 1 else DUMPS)[name]
    out = tmp_path / "out"
    check_refusal(["analyze", str(f), "--out", str(out), *FOREIGN, *FAST], expect, code, capsys, [f], out, name)


@pytest.mark.parametrize("name", sorted(EXIT_LOGS))
def test_bad_exit_log(name, inputs, capsys, tmp_path):
    f = CORPUS / "exit_logs" / name
    run = inputs["base"] / "run"
    out = tmp_path / "out"
    check_refusal(["analyze", str(run), "--log", str(f), "--out", str(out), *FAST], EXIT_LOGS[name], 2, capsys,
                  [f, run], out, name)


def test_an_exit_log_judged_another_runs_is_analyzed_with_accept_log(inputs, capsys, tmp_path):
    """The way on that the refusal names works: --accept-log analyzes with that log (its exits counted)."""
    base = inputs["base"]
    log = CORPUS / "exit_logs" / "extra_exits.log"
    for argv in ([str(base / "run")], [str(base / "foreign" / "stream.lammpstrj"), *FOREIGN]):
        out = tmp_path / f"out{len(argv)}"
        assert cli.main(["analyze", *argv, "--log", str(log), "--accept-log", "--out", str(out), *FAST]) == 0
        a = json.loads(next(out.glob("*/analysis.json")).read_text())
        assert a["flux_source"] == "log" and a["exits_log"]["n_total"] == 24
    capsys.readouterr()


@pytest.mark.parametrize("name", sorted(RUN_FOLDERS) + sorted(RUN_FOLDERS_UNMEASURED))
def test_bad_run_folder(name, capsys, tmp_path):
    d = CORPUS / "run_folders" / name
    code = 1 if name in RUN_FOLDERS_UNMEASURED else 2
    expect = (RUN_FOLDERS_UNMEASURED if code == 1 else RUN_FOLDERS)[name]
    out = tmp_path / "out"
    check_refusal(["analyze", str(d), "--out", str(out), *FAST], [str(d)] * (code == 2) + expect, code, capsys,
                  [d], out, name)


# ------------------------------------------------------------------ 3b. campaign files and campaign folders
#: a good campaign (two runs of 150 disks): every case is one mistake away from it (only planned here)
GOOD_CAMPAIGN = {"name": "small", "scene": {"name": "small", "grains": {"n": 150}, "container": {"width": 12, "hole": 4},
                                             "protocol": {"flow": {"steps": 3000}}},
                 "sweep": {"grid": {"container.hole": [3.5, 4.5]}},
                 "measure": {"block_steps": 500, "n_blocks": 4, "transient_steps": 500, "sample_steps": 250}}
#: campaign files in tests/corpus/campaigns, refused at plan time (nothing written into --out, nothing run)
CAMPAIGNS = {
    "binary.yaml": ["binary.yaml", "is a binary file, not a YAML campaign"],
    "utf16.yaml": ["utf16.yaml", "UTF-16", "save it as UTF-8"],
    "recursive_alias.yaml": ["recursive_alias.yaml", "recursive YAML alias", "line 2"],
    "derived_power_tower.yaml": ["sweep.derived.grains.n = '10**10**10'", "beyond 1e+15"],
    "derived_overflow.yaml": ["sweep.derived.grains.n", "beyond 1e+15"],
    "run_name_dot.yaml": ["sweep.name = '.'", "not a folder name", "plain folder names"],
    "run_name_dotdot.yaml": ["sweep.name = '..'", "not a folder name"],
    "run_name_hidden.yaml": ["sweep.name = '.D{container.hole:g}'", "hidden folder"],
    "free_variable_typo.yaml": ["sweep.grid.sed = [1, 2]", "did you mean seed?"],
    "free_variable_unused.yaml": ["sweep.grid.replica = [1, 2, 3]", "would be the same scene", "sweep.derived"],
    "transient_longer_than_flow.yaml": ["measure.transient_steps = 5000", "protocol.flow.steps = 3000"],
    "transient_longer_than_max_steps.yaml": ["measure.transient_steps = 4000", "run.flow.max_steps = 4000"],
    "scene_path_missing.yaml": ["scene_path_missing.yaml: scene = 'no_such_scene.yaml'", "does not exist"],
    "scene_path_folder.yaml": ["scene = '../scenes'", "is a folder"],
    "scene_path_binary.yaml": ["scene = '../scenes/binary.yaml'", "binary file"],
    "scene_path_list.yaml": ["scene = '../scenes/top_level_list.yaml'", "not a mapping of scene keys"],
    "scene_path_bad_yaml.yaml": ["scene = '../scenes/unclosed_brace.yaml'", "not valid YAML"],
    "scene_path_is_a_campaign.yaml": ["scene = 'transient_longer_than_flow.yaml'", "looks like a campaign file"],
}


def test_every_corpus_campaign_has_its_expected_error():
    assert {p.name for p in (CORPUS / "campaigns").iterdir()} == set(CAMPAIGNS)


@pytest.mark.parametrize("name", sorted(CAMPAIGNS))
def test_bad_campaign_file(name, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(CORPUS / "campaigns")   # relative scene paths as a user would type them
    out = tmp_path / "out"
    check_refusal(["campaign", name, "--out", str(out), "--quiet"], CAMPAIGNS[name], 2, capsys,
                  [CORPUS / "campaigns", CORPUS / "scenes"], out, name)
    assert not out.exists(), "a plan-time refusal created --out"


@pytest.fixture(scope="module")
def campaign_inputs(tmp_path_factory):
    """A good campaign file, the same with an error target, a user's project folder holding their own
    campaign.yaml, and campaign folders silo-lmp made for the good file, each with one defect."""
    import yaml

    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import write_campaign_folder
    from silo_lmp.run_folder.campaign import CampaignFolder
    from silo_lmp.run_folder.ownership import Marker, file_hash, write_marker

    base = tmp_path_factory.mktemp("campaign_inputs")
    good = base / "good.yaml"
    good.write_text(yaml.safe_dump(GOOD_CAMPAIGN))
    target = base / "target.yaml"
    target.write_text(yaml.safe_dump({**GOOD_CAMPAIGN, "run": {"flow": {"target_error": 0.05, "block_steps": 500,
                                                                       "min_blocks": 2, "max_steps": 4000}}}))
    project = base / "project"
    project.mkdir()
    (project / "campaign.yaml").write_text(good.read_text())
    (project / "notes.md").write_text("my notes\n")
    folders = {}
    for name in ("made", "edited", "unreadable", "foreign_in_run", "edited_in_run"):
        folders[name] = base / name
        write_campaign_folder(load_campaign(good), folders[name])
    cf = CampaignFolder(folders["edited"])
    cf.campaign_file.write_text(cf.campaign_file.read_text().replace("name: small", "name: [small\n", 1))
    cf = CampaignFolder(folders["unreadable"])   # a marker that does not hash it (written before the hash)
    cf.campaign_file.write_text("scene: {grains: [\n")
    write_marker(cf.path, Marker("campaign", files={"campaign.yaml": None, "index.json": None}, dirs=["runs"]))
    for name, own in (("foreign_in_run", {"log.lammps": None}), ("edited_in_run", {"log.lammps": None})):
        run = CampaignFolder(folders[name]).run_dir("hole3.5")
        run.mkdir(parents=True)
        (run / "log.lammps").write_text("LAMMPS (killed run)\n")
        if name == "foreign_in_run":
            (run / "my_notes.txt").write_text("a user's file in a run folder\n")
        else:
            (run / "scene.yaml").write_text("name: small\n")
            own = {**own, "scene.yaml": file_hash(run / "scene.yaml")}
            (run / "scene.yaml").write_text("name: small  # edited by hand\n")
        write_marker(run, Marker("run", files=own))
    return {"good": good, "target": target, "project": project, **folders}


#: campaign command lines; {X} is a copy of the fixture's input X; the folders must stay as they are
CAMPAIGN_RUNS = [
    C("out_is_users_project_folder", "campaign {project}/campaign.yaml --out {project}",
      "holds campaign.yaml, which silo-lmp did not write", "not a campaign folder", "new or empty folder"),
    C("out_is_users_project_folder_rerun_all", "campaign {project}/campaign.yaml --out {project} --rerun-all",
      "holds campaign.yaml, which silo-lmp did not write", "even with --rerun-all"),
    C("stored_campaign_edited", "campaign {good} --out {edited}", "edited/campaign.yaml: written by silo-lmp and "
      "changed since", "--rerun-all"),
    C("stored_campaign_unreadable", "campaign {good} --out {unreadable}", "unreadable/campaign.yaml: cannot be read",
      "not valid YAML", "--rerun-all"),
    C("run_option_added", "campaign {target} --out {made}", "run.flow", "run options differ", "--rerun-all",
      "another --out"),
    C("foreign_file_in_run_folder", "campaign {good} --out {foreign_in_run}", "hole3.5: holds my_notes.txt, not "
      "written by silo-lmp", "never removes a file it did not write"),
    C("foreign_file_in_run_folder_rerun_all", "campaign {good} --out {foreign_in_run} --rerun-all",
      "holds my_notes.txt", "not even with --rerun-all"),
    C("edited_file_in_run_folder", "campaign {good} --out {edited_in_run}", "scene.yaml was written by silo-lmp and "
      "changed since", "--rerun-all"),
    C("scheduler_closed_port", "campaign {good} --out {out} --scheduler tcp://127.0.0.1:1",
      "--scheduler tcp://127.0.0.1:1: cannot connect", "no Dask scheduler listens there"),
]


@pytest.mark.parametrize("case", CAMPAIGN_RUNS, ids=[c.id for c in CAMPAIGN_RUNS])
def test_bad_campaign_run(case, campaign_inputs, capsys, tmp_path):
    subs = {"{out}": str(tmp_path / "out")}
    for k, v in campaign_inputs.items():
        if v.is_dir():
            shutil.copytree(v, tmp_path / k)
            subs[f"{{{k}}}"] = str(tmp_path / k)
        else:
            subs[f"{{{k}}}"] = str(v)
    argv = [a for a in case.argv]
    for k, v in subs.items():
        argv = [a.replace(k, v) for a in argv]
    watched = [tmp_path / k for k in campaign_inputs if (tmp_path / k).exists()]
    check_refusal([*argv, "--quiet"], case.expect, case.code, capsys, watched, tmp_path / "out", case.id)
    assert not (tmp_path / "out").exists()


def test_the_campaign_the_cases_break_is_good(campaign_inputs, tmp_path):
    """The good campaign plans its two runs; each folder case is refused only for its defect: the
    folder silo-lmp made takes the good campaign again (checked, not run)."""
    from silo_lmp.campaign import load_campaign
    from silo_lmp.campaign.driver import check_campaign_folder
    from silo_lmp.campaign.plan import build_plan

    spec = load_campaign(campaign_inputs["good"])
    plan = build_plan(spec)
    assert [r.name for r in plan.runs] == ["hole3.5", "hole4.5"]
    check_campaign_folder(spec, campaign_inputs["made"], False, plan)
    build_plan(load_campaign(campaign_inputs["target"]))


# ------------------------------------------------------------------ 4. Python API
def _api_cases():
    from silo_lmp.analysis.fields import Grid
    from silo_lmp.analysis.flux import measure_flux
    from silo_lmp.analysis.exits import ExitEvents
    from silo_lmp.reports.run_report import RunOptions
    from silo_lmp.deck import write_deck
    from silo_lmp.deck.knobs import check_variables
    from silo_lmp.runner import run_scene
    from silo_lmp.scene import (Container, Dump, Flow, Grains, Outputs, Protocol, Restart, Scene, Settle, Walls,
                                scene_from_dict)

    ev = ExitEvents(*(np.zeros(0) for _ in range(6)))
    geo = dict(grain_model="disk", grain_diameter=1.0, base_y=0.0, hole_lo=-3.0, hole_hi=3.0)
    S = lambda **kw: Scene(**kw).normalised()  # noqa: E731
    return {
        "walls_rugh": (lambda: S(container=Container(walls=Walls(type="rugh"))), "container.walls.type = 'rugh'"),
        "walls_wood": (lambda: S(container=Container(walls=Walls(type="wood"))), "container.walls.type = 'wood'"),
        "dump_columns_string": (lambda: S(outputs=Outputs(dump=Dump(columns="id x y z"))),
                                "outputs.dump.columns = 'id x y z'"),
        "width_string": (lambda: S(container=Container(width="50")), "container.width = '50': expected a number"),
        "n_fraction": (lambda: S(grains=Grains(n=150.5)), "grains.n = 150.5: expected an integer"),
        "grains_dict": (lambda: S(grains={"n": 100}), "grains = {'n': 100}: expected a Grains(...) object"),
        "hole_none": (lambda: S(container=Container(hole=None)), "container.hole = None: expected a number"),
        "walls_string": (lambda: S(container=Container(walls="granular")), "container.walls = 'granular'"),
        "outputs_dump_dict": (lambda: S(outputs=Outputs(dump={"every": 100})), "outputs.dump = {'every': 100}"),
        "protocol_none": (lambda: S(protocol=None), "protocol = None"),
        "dt_nan": (lambda: S(dt=float("nan")), "dt = nan: expected a finite number"),
        "gravity_inf": (lambda: S(gravity=math.inf), "gravity = inf"),
        "seed_string": (lambda: S(seed="12345"), "seed = '12345': expected an integer"),
        "seed_bool": (lambda: S(seed=True), "seed = True: expected an integer"),
        "name_none": (lambda: S(name=None), "name = None"),
        "n_numpy_fraction": (lambda: S(grains=Grains(n=np.float64(2.5))), "grains.n = 2.5"),
        "flow_steps_huge": (lambda: S(protocol=Protocol(flow=Flow(steps=10**11))), "protocol.flow.steps"),
        "settle_chunk_float": (lambda: S(protocol=Protocol(settle=Settle(chunk=0.5))), "protocol.settle.chunk = 0.5"),
        "phases_string": (lambda: S(outputs=Outputs(dump=Dump(phases="flow"))), "outputs.dump.phases = 'flow'"),
        "restart_every_text": (lambda: S(outputs=Outputs(restart=Restart(every="often"))),
                               "outputs.restart.every = 'often'"),
        "hole_zero": (lambda: S(container=Container(hole=0)), "container.hole = 0.0: no grain can pass"),
        "spacing_on_disks": (lambda: S(grains=Grains(spacing=1.6)), "grains.spacing = 1.6"),
        "yaml_dict_width_text": (lambda: scene_from_dict({"container": {"width": "50"}}), "container.width = '50'"),
        "write_deck_bad_scene": (lambda: write_deck(Scene(container=Container(walls=Walls(type="rugh"))), "unused"),
                                 "container.walls.type = 'rugh'"),
        "run_scene_path": (lambda: run_scene("scene.yaml", "unused"), "expected a Scene object"),
        "run_scene_np_zero": (lambda: run_scene(Scene(), "unused", np=0), "--np must be a positive integer"),
        "run_scene_np_text": (lambda: run_scene(Scene(), "unused", np="2"), "--np must be a positive integer"),
        "run_scene_np_many": (lambda: run_scene(Scene(), "unused", np=4096), "--oversubscribe"),
        "run_scene_bad_knob": (lambda: run_scene(Scene(), "unused", variables={"flow_step": 1}),
                               "--var flow_step = 1: unknown knob"),
        "knob_python_float": (lambda: check_variables({"flow_steps": 2.5}), "--var flow_steps = 2.5"),
        "geometry_negative_g": (lambda: RunGeometry(**geo, gravity=-10.0), "gravity must be > 0"),
        "geometry_text": (lambda: RunGeometry(**dict(geo, base_y="0")), "base_y must be a finite number"),
        "geometry_negative_inertia": (lambda: RunGeometry(**geo, moment_of_inertia=-1.0), "moment_of_inertia"),
        "options_stride_zero": (lambda: RunOptions(map_stride=0), "map_stride (--stride) = 0"),
        "options_bin_nan": (lambda: RunOptions(bin_size=float("nan")), "bin_size (--bin) = nan"),
        "options_blocks_float": (lambda: RunOptions(n_blocks=2.5), "n_blocks (--blocks) = 2.5"),
        "options_columns_unknown": (lambda: RunOptions(columns={"spin": "c_s"}), "unknown quantity 'spin'"),
        "flux_steady_before_start": (lambda: measure_flux(ev, 1.0, 5.0, 1e-3, steady=0.5), "steady start t = 0.5"),
        "flux_zero_blocks": (lambda: measure_flux(ev, 0.0, 5.0, 1e-3, block_steps=0), "block_steps"),
        "flux_series_memory": (lambda: measure_flux(ev, 0.0, 1e5, 1e-3, sample_steps=1),
                               "sample_steps (--sample-steps) = 1: gives a time series of 1e+08 bins"),
        "grid_memory": (lambda: Grid.regular(0.0, 50.0, 0.0, 160.0, 1e-4), "bin_size (--bin) = 0.0001"),
    }


API = _api_cases()


@pytest.mark.parametrize("name", sorted(API))
def test_python_api_refuses_with_a_clear_error(name, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)   # "unused" output folders must stay unused
    call, fragment = API[name]
    with time_limit(CASE_SECONDS, name):
        with pytest.raises(ValueError) as ei:   # SceneError, OptionError, GeometryError are ValueErrors
            call()
    assert fragment in str(ei.value), str(ei.value)
    assert not any(tmp_path.iterdir()), "a refused call wrote files"


# ------------------------------------------------------------------ 5. the error handler itself
def test_an_unexpected_error_is_one_line_with_a_debug_hint(monkeypatch, capsys):
    import silo_lmp.commands.demo as demo

    def broken(args):
        raise TypeError("unsupported operand type(s) for +: 'int' and 'str'")

    monkeypatch.setattr(demo, "_run", broken)
    assert cli.main(["demo"]) == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "internal error (TypeError" in err and "--debug" in err
    # --debug lets the traceback through, for a bug report
    with pytest.raises(TypeError):
        cli.main(["--debug", "demo"])


def test_interrupt_is_one_line(monkeypatch, capsys):
    import silo_lmp.commands.demo as demo

    def interrupted(args):
        raise KeyboardInterrupt

    monkeypatch.setattr(demo, "_run", interrupted)
    assert cli.main(["demo"]) == 130
    assert capsys.readouterr().err.strip() == "silo-lmp demo: interrupted"


SUBPROCESS = [
    ("deck", [str(CORPUS / "scenes" / "hole_zero.yaml"), "-o", "{out}"], "container.hole = 0.0"),
    ("run", [str(CORPUS / "scenes" / "utf16.yaml"), "--out", "{out}"], "UTF-16"),
    ("analyze", ["{run}", "--out", "{out}", "--bin", "1e-4", *FAST], "bin_size (--bin) = 0.0001"),
]


@pytest.mark.parametrize("cmd,args,fragment", SUBPROCESS, ids=[s[0] for s in SUBPROCESS])
def test_no_traceback_reaches_stderr(cmd, args, fragment, inputs, tmp_path):
    argv = expand([cmd, *args], inputs, tmp_path)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(p for p in (str(Path(cli.__file__).parents[1]),
                                                               os.environ.get("PYTHONPATH")) if p))
    env.pop("SILO_LMP_DEBUG", None)
    p = subprocess.run([sys.executable, "-m", "silo_lmp.cli", *argv], capture_output=True, text=True,
                       timeout=SUBPROCESS_SECONDS, env=env)
    assert p.returncode == 2, p.stderr
    assert "Traceback" not in p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert lines[-1].startswith(f"silo-lmp {cmd}: error: ") and fragment in lines[-1], p.stderr
    assert_nothing_half_written(tmp_path / "out", 2)
