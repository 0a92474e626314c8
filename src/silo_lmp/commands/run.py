"""``silo-lmp run SCENE.yaml --out DIR [--np N]``: run a scene and write summary.json."""

from __future__ import annotations

import shlex
import sys
from pathlib import Path

# light modules only (the runner, deck writer and scene loader pull in NumPy and YAML): they are
# imported in _run, so that `silo-lmp --help` starts fast (tests/test_cli_startup.py)
from ..analysis.defaults import PAPER_BLOCK_STEPS, PAPER_N_BLOCKS, SAMPLE_STEPS
from ..run_folder.files import ANALYSIS_DIR, ANALYSIS_FILE
from ..run_folder.flow_rules import fitted_block_steps, fitted_sample_steps
from ..run_folder.ownership import check_folder
from ._outdir import check_output_folder
from ._pairs import parse_pairs




def _run(args) -> int:
    from ..runner import RunError, run_scene
    from ..runner.recap import analysis_flux, recap
    from ..scene import SceneError, load_scene
    from ..scene.presets import default_scene

    if args.default == bool(args.scene):
        raise ValueError("give a scene file or --default (not both)")
    check_output_folder(args.out, "--out")
    scene = default_scene() if args.default else load_scene(args.scene)
    if args.analyze:   # before the run: the analysis folder must be usable too
        check_folder(Path(args.out) / ANALYSIS_DIR, what="analysis", overwrite=args.overwrite)
    progress = "off" if args.verbose else ("plain" if args.quiet else "auto")
    try:
        run = run_scene(scene, args.out, np=args.np, engine=args.engine, variables=parse_pairs(args.var, "--var", "NAME=VALUE"),
                        echo=args.verbose, progress=progress, overwrite=args.overwrite, scene_file=args.scene,
                        oversubscribe=args.oversubscribe, resume=args.resume)
    except RunError as exc:
        raise RuntimeError(str(exc)) from None
    except SceneError as exc:   # e.g. the time-step check: name the scene file
        raise (exc.with_source(args.scene) if args.scene and not exc.source else exc) from None
    s = run.summary
    out = Path(args.out)
    analyze_argv = ["analyze", str(out), "--out", str(out / ANALYSIS_DIR),
                    *(["--overwrite"] if args.overwrite else []), *_statistics_args(s.flow_steps or 0)]
    rc, flux, next_command = 0, None, None
    if args.analyze:
        from .analyze import run_analysis   # the same code path as `silo-lmp analyze`

        rc = run_analysis(analyze_argv[1:] + (["--quiet"] if args.quiet else []))
        found = sorted(run.analysis_dir.glob(f"*/{ANALYSIS_FILE}"))
        flux = analysis_flux(found[0]) if len(found) == 1 else None
        if rc == 0:
            next_command = f"look at {out / ANALYSIS_DIR}/ (figures, tables, {ANALYSIS_FILE})"
    elif (run.dump_file is not None and run.dump_file.is_file()) or run.exit_log.is_file():
        next_command = "silo-lmp " + " ".join(shlex.quote(a) for a in analyze_argv)
        if s.flow is not None and s.flow.state == "jammed":   # what `analyze` does for a jammed run
            next_command += ("  (a jammed flow has no steady flux: this gives its exits up to the jam"
                             + (" and the maps" if run.dump_file is not None and run.dump_file.is_file() else "")
                             + "; the time to jam is flow.time_to_jam in summary.json)")
    sys.stdout.flush()
    print(recap(s, out, flux, next_command), flush=True)
    return rc


def _statistics_args(flow_steps: int) -> list[str]:
    """Block and sample lengths for ``--analyze`` that fit the run: the paper's blocks of 1e4
    steps (Sec. III D) when the flow lasts long enough for ten of them after the transient,
    else flow_steps / (10 + 2) so that ten blocks fit; fine samples of at most 1000 steps,
    at least MIN_FINE_SAMPLES per run (``run_folder.flow_rules``)."""
    block = fitted_block_steps(flow_steps, PAPER_N_BLOCKS, PAPER_BLOCK_STEPS)
    sample = fitted_sample_steps(flow_steps, SAMPLE_STEPS)
    return ["--block-steps", str(block), "--sample-steps", str(sample)]


def register(sub) -> None:
    p = sub.add_parser("run", help="run a scene (in-process lammps or lmp/mpirun)")
    p.add_argument("scene", nargs="?", help="scene YAML file")
    p.add_argument("--default", action="store_true",
                   help="the built-in default scene (paper's disks: N=3000, W=50, D=10)")
    p.add_argument("--out", required=True, help="run folder")
    p.add_argument("--np", type=int, default=1, help="MPI ranks (> 1 runs mpirun -np N lmp); at most the "
                   "number of CPU cores unless --oversubscribe")
    p.add_argument("--oversubscribe", action="store_true", help="allow --np above the number of CPU cores")
    p.add_argument("--engine", choices=("auto", "python", "lmp"), default="auto",
                   help="python: in-process lammps module; lmp: subprocess (default: python for 1 rank)")
    p.add_argument("--var", action="append", metavar="NAME=VALUE",
                   help="override a deck knob (settle_chunk, settle_max_chunks, settle_strict, flow_steps)")
    out = p.add_mutually_exclusive_group()
    out.add_argument("-v", "--verbose", action="store_true",
                     help="show LAMMPS's own output (always in OUT/log.lammps) instead of the progress display")
    out.add_argument("--quiet", action="store_true",
                     help="no live progress bar: a few plain lines (as when output is not a terminal)")
    p.add_argument("--overwrite", action="store_true",
                   help="run even if OUT holds files silo-lmp did not write (they are kept, never removed) "
                        "and replace silo-lmp files edited since (docs/CONTRACTS.md)")
    p.add_argument("--resume", action="store_true",
                   help="continue a killed run in OUT from its last checkpoint (protocol.flow.restart_every; "
                        "the same scene and --var as the killed run)")
    p.add_argument("--analyze", action="store_true",
                   help=f"then run `silo-lmp analyze` on the run folder into OUT/{ANALYSIS_DIR}")
    p.set_defaults(func=_run)
