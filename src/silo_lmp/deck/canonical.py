"""Regenerate the canonical decks: ``lammps_inputs/<name>/`` from ``scenes/<name>.yaml``.

    python -m silo_lmp.deck.canonical            # rewrite lammps_inputs/ from scenes/
    python -m silo_lmp.deck.canonical --check    # exit 1 if any deck differs

tests/test_deck_golden.py regenerates them into a temporary folder and fails on any difference.
"""

from __future__ import annotations

import argparse
import filecmp
import sys
import tempfile
from pathlib import Path

from ..scene import load_scene
from .writer import write_deck

REPO = Path(__file__).resolve().parents[3]
SCENES = REPO / "scenes"
INPUTS = REPO / "lammps_inputs"


def scene_files(scenes: Path = SCENES) -> list[Path]:
    return sorted(scenes.glob("*.yaml"))


def generate(out: Path = INPUTS, scenes: Path = SCENES) -> list[Path]:
    """Write every scene's deck into ``out/<scene file stem>/``; returns the deck folders."""
    dirs = []
    for f in scene_files(scenes):
        d = out / f.stem
        write_deck(load_scene(f), d)
        dirs.append(d)
    return dirs


def differences(out: Path = INPUTS, scenes: Path = SCENES) -> list[str]:
    """Files of ``out`` that differ from a fresh generation (or are missing / extra)."""
    problems = []
    with tempfile.TemporaryDirectory() as tmp:
        fresh = Path(tmp)
        generate(fresh, scenes)
        names = {p.relative_to(fresh) for p in fresh.rglob("*") if p.is_file()}
        have = {p.relative_to(out) for p in out.rglob("*") if p.is_file()} if out.is_dir() else set()
        for rel in sorted(names | have):
            a, b = fresh / rel, out / rel
            if not b.is_file():
                problems.append(f"missing {b}")
            elif not a.is_file():
                problems.append(f"extra {b} (no scene generates it)")
            elif not filecmp.cmp(a, b, shallow=False):
                problems.append(f"differs {b}")
    return problems


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="python -m silo_lmp.deck.canonical", description=__doc__.splitlines()[0])
    p.add_argument("--check", action="store_true", help="only compare, exit 1 on differences")
    args = p.parse_args(argv)
    if args.check:
        probs = differences()
        for line in probs:
            print(line)
        return 1 if probs else 0
    for d in generate():
        print(f"wrote {d}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
