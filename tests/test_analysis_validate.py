"""Validation (slow, ``-m validate``): Beverloo fit over real continuous-feed runs at the paper's size.

Runs ``silo-lmp run`` for disks, N = 3000, W = 50 and five holes, then ``silo-lmp analyze`` over the
run folders. The paper finds k = 2.2 (Fig. 2) with the 3/2 law; we require the fit to be a
3/2-type law with k of the same order (the runs here are shorter than the paper's 1e5 steps).
"""

import json
import subprocess
import sys
from pathlib import Path

import pytest

HOLES = (6, 8, 10, 12, 14)
FLOW_STEPS = 30000
#: plausible range of k for this model (paper: 2.2; experiments: 1-3)
K_RANGE = (1.0, 3.5)
#: plausible free exponent (paper's law: 1.5; 2D theory 1.5, liquid-like would be 1)
BETA_RANGE = (1.2, 1.9)


@pytest.mark.validate
def test_beverloo_over_real_runs(tmp_path):
    exe = str(Path(sys.executable).with_name("silo-lmp"))
    runs = []
    for D in HOLES:
        scene = tmp_path / f"D{D}.yaml"
        scene.write_text(f"name: D{D}\ngrains: {{model: disk, n: 3000}}\ncontainer: {{width: 50, hole: {D}}}\n"
                         f"protocol:\n  flow: {{mode: recycle, steps: {FLOW_STEPS}}}\n"
                         "outputs:\n  thermo: 1000\n  dump: {every: 1000, columns: [id, type, x, y, z, vx, vy, vz, "
                         "omegaz], phases: [flow]}\n")
        subprocess.run([exe, "run", str(scene), "--out", str(tmp_path / f"D{D}"), "--quiet"], check=True)
        runs.append(str(tmp_path / f"D{D}"))
    out = tmp_path / "out"
    subprocess.run([exe, "analyze", *runs, "--out", str(out), "--block-steps", "2500", "--no-maps", "--quiet"],
                   check=True)
    res = json.loads((out / "beverloo.json").read_text())
    k = res["flux_fit"]["params"]["k"]
    beta = res["free_exponent_fit"]["params"]["beta"]
    print(json.dumps({"k": k, "k_err": res["flux_fit"]["errors"]["k"], "C": res["flux_fit"]["params"]["C"],
                      "beta": beta}, indent=1))
    assert K_RANGE[0] < k < K_RANGE[1]
    assert BETA_RANGE[0] < beta < BETA_RANGE[1]
