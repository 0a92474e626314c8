"""``silo-lmp deck SCENE.yaml -o DIR``: write the LAMMPS deck of a scene (+ data/molecule files).

The time step is checked as for ``silo-lmp run`` (docs/stability.md): a dt above the
stability limit is refused naming the scene keys that set it; ``--unchecked`` writes the
deck anyway, with a warning at the top of in.silo.
"""

from __future__ import annotations

import sys
import warnings

from ._outdir import check_output_folder


def _run(args) -> int:
    # imported here, not at start-up: the deck writer and scene loader pull in NumPy and YAML
    # (`silo-lmp --help` must start fast, tests/test_cli_startup.py)
    from ..deck import write_deck
    from ..deck.preflight import flow_warnings
    from ..deck.stability import StabilityError, check_timestep
    from ..scene import SiloLayout, load_scene
    from ..scene.presets import default_scene

    if args.default == bool(args.scene):
        raise ValueError("give a scene file or --default (not both)")
    check_output_folder(args.output, "-o")
    scene = default_scene() if args.default else load_scene(args.scene)
    layout = SiloLayout(scene.normalised())
    warning = None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            check_timestep(layout)
        except StabilityError as exc:
            if not args.unchecked:
                raise exc.with_source(args.scene) if args.scene else exc
            warning = f"{exc} -- written with --unchecked; the run may blow up"
    for w in caught:
        print(f"silo-lmp deck: warning: {w.message}", file=sys.stderr)
    for w in flow_warnings(layout):
        print(f"silo-lmp deck: warning: {w}", file=sys.stderr)
    if warning:
        print(f"silo-lmp deck: warning: {warning}", file=sys.stderr)
    path = write_deck(scene, args.output, overwrite=args.overwrite, warning=warning)
    print(f"wrote {path} (run it from {path.parent} with: lmp -in {path.name})")
    return 0


def register(sub) -> None:
    p = sub.add_parser("deck", help="write the LAMMPS deck of a scene")
    p.add_argument("scene", nargs="?", help="scene YAML file")
    p.add_argument("--default", action="store_true", help="the built-in default scene")
    p.add_argument("-o", "--output", required=True, help="output folder")
    p.add_argument("--overwrite", action="store_true",
                   help="replace deck files silo-lmp wrote there even if edited since (files it did not "
                        "write are never replaced; docs/CONTRACTS.md)")
    p.add_argument("--unchecked", action="store_true",
                   help="write the deck even if dt exceeds the stability limit (a warning goes in its header)")
    p.set_defaults(func=_run)
