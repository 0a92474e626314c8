"""Settle once gives the same steady flux as separate settles (validation; -m validate, a few minutes).

Two campaigns of the same runs (600 disks, W = 20, holes D = 4 and 6 d, three seeds, 4e4 flow steps):
one settles every run separately, the other settles one pile per seed with the widest hole plugged
and opens each hole from it. The piles differ microscopically (they settled on different floors,
then re-settled), so the two fluxes of a (hole, seed) are independent measurements of one steady
flux: their difference over the combined block standard error must look like a standard normal
variable. Checked: every |z| < Z_MAX and |mean z| < Z_MEAN_MAX / sqrt(n) (a systematic shift of the
flux by settle once would move every z the same way).
"""

import math

import pytest
import yaml

from silo_lmp.campaign import load_campaign
from silo_lmp.campaign.driver import run_campaign

pytestmark = pytest.mark.validate

#: a single |z| beyond this would be a 1-in-370 event for equal fluxes
Z_MAX = 3.0
#: the mean of n independent z's has a standard deviation 1 / sqrt(n): 3 of those
Z_MEAN_MAX = 3.0

CAMPAIGN = {
    "name": "settle_once_validation",
    "scene": {"name": "so", "grains": {"n": 600}, "container": {"width": 20, "hole": 6},
              "protocol": {"flow": {"steps": 40000}}},
    "sweep": {"grid": {"seed": [11, 12, 13], "container.hole": [4, 6]}, "name": "D{container.hole:g}_s{seed}"},
    # transient of 5 time units (the tiny silo's flux is flat after ~1-2), 14 blocks of 2500 steps
    "measure": {"block_steps": 2500, "n_blocks": 14, "transient_steps": 5000, "sample_steps": 500},
    "analysis": {"error_budget": False, "figures": False},
}


def test_settle_once_flux_equals_separate_settles(tmp_path):
    results = {}
    for once in (False, True):
        f = tmp_path / f"once{once}.yaml"
        f.write_text(yaml.safe_dump({**CAMPAIGN, "run": {"settle_once": once}}))
        res = run_campaign(load_campaign(f), tmp_path / f"c{once}", progress=False)
        assert res.ok
        results[once] = {r.name: r for r in res.index.runs}
    zs = []
    for name, sep in results[False].items():
        one = results[True][name]
        a, b = sep.result, one.result
        assert b.settle_steps < a.settle_steps  # the pile was settled once, the run only re-settled
        zs.append((b.flux - a.flux) / math.hypot(a.flux_sem, b.flux_sem))
        print(f"{name}: flux {a.flux:.3f} +- {a.flux_sem:.3f} (own settle, {a.settle_steps} steps) vs "
              f"{b.flux:.3f} +- {b.flux_sem:.3f} (settle once, {b.settle_steps} steps): z = {zs[-1]:+.2f}")
    assert all(abs(z) < Z_MAX for z in zs), zs
    assert abs(sum(zs) / len(zs)) < Z_MEAN_MAX / math.sqrt(len(zs)), zs
