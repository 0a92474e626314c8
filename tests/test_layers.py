"""The import graph follows the layers: no module imports a layer above its own.

Every ``import`` of a silo_lmp module (at module level or inside a function) is an edge
from the importing layer to the imported one; each layer may use only the layers listed
below. A new edge needs a reason, here.
"""

import ast
from pathlib import Path

import silo_lmp

SRC = Path(silo_lmp.__file__).parent

#: layer -> layers it may import (itself always). "silo_lmp" is the package root (its __version__).
ALLOWED = {
    "silo_lmp": {"_plugin"},
    "_plugin": set(),
    "run_folder": set(),                      # the contract: every layer may use it, it uses none
    "progress": set(),                        # progress displays (bars, plain lines): a leaf, like run_folder
    "lmp": {"_plugin"},
    "physics": {"lmp"},
    "scene": {"run_folder", "physics"},
    "deck": {"scene", "run_folder", "physics"},
    # runner -> analysis: the error-target flow (runner.blocks) stops on the flux error of
    # analysis.statistics.series_error in analysis.flux's bins (one estimator, one home)
    "runner": {"deck", "scene", "run_folder", "physics", "lmp", "silo_lmp", "progress", "analysis"},
    "plotting": set(),                        # draws arrays and result objects; knows no other layer
    "analysis": {"run_folder", "plotting", "progress"},  # plotting only for result objects' plot(ax=None), see below
    "reports": {"analysis", "plotting", "run_folder", "progress"},
    # sweeps of runs: plans, schedules, resumes and records them (runner, scene, run_folder); measuring the runs
    # and the set analysis are reports' (the campaign starts them, it neither measures, fits nor draws);
    # the package root for where silo_lmp lives (a run's process imports the same code)
    "campaign": {"reports", "runner", "scene", "run_folder", "silo_lmp", "progress"},
    "commands": {"campaign", "reports", "analysis", "runner", "deck", "scene", "run_folder", "physics", "lmp",
                 "_plugin", "plotting", "silo_lmp", "progress"},
    "cli": {"commands"},
}
#: single edges allowed against the table above, with the reason
EXCEPTIONS: dict = {}


def layer_of(rel: Path) -> str:
    return rel.parts[0].removesuffix(".py") if rel.parts[0] != "__init__.py" else "silo_lmp"


def imports(path: Path) -> list[tuple[str, int, bool]]:
    """(imported silo_lmp layer, line, inside a function) for every import in ``path``."""
    rel = path.relative_to(SRC)
    package = ["silo_lmp", *rel.parent.parts]
    tree = ast.parse(path.read_text())
    inside: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            inside.update(id(n) for n in ast.walk(node) if n is not node)
    out = []
    for node in ast.walk(tree):
        targets = []
        if isinstance(node, ast.ImportFrom):
            base = package[:len(package) - node.level + 1] if node.level else []
            mod = base + (node.module.split(".") if node.module else [])
            if mod and mod[0] == "silo_lmp":
                targets = [mod + [a.name] for a in node.names] if len(mod) == 1 else [mod]
        elif isinstance(node, ast.Import):
            targets = [a.name.split(".") for a in node.names if a.name.split(".")[0] == "silo_lmp"]
        for t in targets:
            name = t[1] if len(t) > 1 else "silo_lmp"
            if name == "__version__":
                name = "silo_lmp"
            out.append((name, node.lineno, id(node) in inside))
    return out


def test_no_module_imports_a_layer_above_its_own():
    bad = []
    layers_seen = set()
    for path in sorted(SRC.rglob("*.py")):
        rel = path.relative_to(SRC)
        src = layer_of(rel)
        layers_seen.add(src)
        assert src in ALLOWED, f"{rel}: layer {src!r} is not in the layer table of this test"
        for target, line, _ in imports(path):
            if target == src or target in ALLOWED[src] or (rel.as_posix(), target) in EXCEPTIONS:
                continue
            bad.append(f"{rel}:{line}: {src} imports {target}")
    assert not bad, "imports against the layers:\n" + "\n".join(bad)
    assert {"run_folder", "scene", "deck", "runner", "analysis", "plotting", "reports", "commands"} <= layers_seen


def test_analysis_uses_plotting_only_inside_plot_methods():
    """Analysis result objects may draw themselves (``plot(ax=None)``, freud style); nothing else in the
    analysis layer touches figures: writing them with the data is the report layer's job."""
    bad = []
    for path in sorted((SRC / "analysis").rglob("*.py")):
        tree = ast.parse(path.read_text())
        plot_bodies: set[int] = set()
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and node.name == "plot":
                plot_bodies.update(id(n) for n in ast.walk(node))
        for node in ast.walk(tree):
            if isinstance(node, (ast.Import, ast.ImportFrom)) and id(node) not in plot_bodies:
                names = [node.module or ""] if isinstance(node, ast.ImportFrom) else [a.name for a in node.names]
                if any("plotting" in n or n.startswith("matplotlib") for n in names):
                    bad.append(f"{path.relative_to(SRC)}:{node.lineno}")
    assert not bad, bad


def test_the_checker_sees_real_edges():
    """The checker sees real edges (a broken parser would pass the layer test vacuously)."""
    edges = {t for t, _, _ in imports(SRC / "reports" / "run_report.py")}
    assert {"analysis", "run_folder"} <= edges
    assert ("plotting", True) in {(t, f) for t, _, f in imports(SRC / "reports" / "run_report.py")}


#: the files that only run_folder/ opens (RunSummary, CampaignIndex)
CONTRACT_FILES = ("summary.json", "index.json")
#: names of those files' constants (opening them by name is the same as by string)
CONTRACT_NAMES = ("SUMMARY_FILE", "INDEX_FILE")
REPO = SRC.parents[1]


def _contract_reads(path: Path) -> list[str]:
    """Reads of summary.json / index.json in ``path``: a json.load(s) or read_text/open whose argument
    names one of them (a string literal or its constant)."""
    tree = ast.parse(path.read_text())
    bad, lines = [], set()
    for node in ast.walk(tree):
        if not isinstance(node, ast.Call) or node.lineno in lines:
            continue
        f = node.func
        name = f.attr if isinstance(f, ast.Attribute) else (f.id if isinstance(f, ast.Name) else "")
        if name not in ("loads", "load", "read_text", "read_bytes", "open"):
            continue
        text = ast.unparse(node)
        if any(c in text for c in CONTRACT_FILES + CONTRACT_NAMES) or (
                name in ("loads", "load") and any(w in text for w in ("summary_file", "index_file"))):
            bad.append(f"{path}:{node.lineno}: {text[:80]}")
            lines.add(node.lineno)
    return bad


def test_only_run_folder_reads_summaries_and_indexes():
    """summary.json and index.json are read through run_folder (RunFolder/RunSummary, CampaignFolder/
    CampaignIndex) only: no json.loads of them, no read_text/open of them, in src/ and reproduction/."""
    bad = []
    files = [p for p in SRC.rglob("*.py") if p.relative_to(SRC).parts[0] != "run_folder"]
    files += sorted((REPO / "reproduction").glob("*.py")) if (REPO / "reproduction").is_dir() else []
    for path in files:
        bad += _contract_reads(path)
    assert not bad, "reads of summary.json / index.json outside run_folder/:\n" + "\n".join(bad)


def test_the_contract_read_checker_sees_a_raw_read(tmp_path):
    p = tmp_path / "x.py"
    p.write_text('import json\ns = json.loads((d / "summary.json").read_text())\n'
                 'i = json.loads(open(f / INDEX_FILE).read())\nok = json.loads(t)\n')
    assert len(_contract_reads(p)) == 2   # lines 2 and 3; a json.loads of anything else is fine
