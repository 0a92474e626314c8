"""Scene validation of the continuous feed in narrow silos (scene/checks.py ``check_feed``): refuse
W/D in the measured unsafe range, warn in the marginal range, accept the measured steady range
(docs/recycler.md, "Narrow silos"; the numbers: validation/results/2026-12-22-narrow_silo_feed.jsonl)."""

import json
import warnings
from pathlib import Path

import pytest

from silo_lmp.scene import SceneError, scene_from_dict
from silo_lmp.scene.checks import NarrowSiloWarning

RESULTS = Path(__file__).resolve().parents[1] / "validation/results/2026-12-22-narrow_silo_feed.jsonl"


def _scene(width, hole, rotation=True, mode="recycle", model="disk", n=400):
    g = {"model": model, "n": n}
    if model == "disk" and not rotation:
        g.update(rotation=False, transverse=False)
    return scene_from_dict({"grains": g, "container": {"width": width, "hole": hole},
                            "protocol": {"flow": {"mode": mode}}})


def _verdict(width, hole, rotation=True, **kw):
    """'refuse', 'warn' or 'accept'; a refusal must be one line naming the keys."""
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        try:
            _scene(width, hole, rotation, **kw)
        except SceneError as exc:
            msg = str(exc)
            assert exc.path == "container.width" and "\n" not in msg
            assert "container.hole" in msg and "grains.rotation" in msg and "docs/recycler.md" in msg
            return "refuse"
    ours = [w for w in seen if issubclass(w.category, NarrowSiloWarning)]
    if ours:
        msg = str(ours[0].message)
        assert "\n" not in msg and "container.width" in msg and "container.hole" in msg
        return "warn"
    return "accept"


@pytest.mark.parametrize("width, hole, rotation, expected", [
    (12, 10, True, "refuse"),     # measured: recycled grain above the box top
    (12, 10, False, "refuse"),    # measured: plug (and lost grains without the cap)
    (15, 10, False, "refuse"),    # measured: plug at 2.6 sqrt(g D), drifting
    (17.5, 10, False, "refuse"),  # measured: drift z = -2.9 / -3.3
    (6, 5, False, "refuse"),      # measured: plug at 4.5 sqrt(g D), drifting
    (35, 20, True, "refuse"),     # measured: drifting (z = 6.5)
    (15, 10, True, "warn"),       # measured steady at D = 10 d, the marginal range
    (6, 5, True, "warn"),         # measured steady at D = 5 d
    (7.5, 5, False, "warn"),
    (8.75, 5, True, "warn"),
    (20, 10, True, "accept"),     # measured steady
    (20, 10, False, "accept"),
    (40, 20, True, "accept"),
    (50, 10, True, "accept"),     # the paper's silo
    (55, 25, True, "warn"),       # beyond the measured holes, W < 2.5 D
])
def test_refuse_warn_accept(width, hole, rotation, expected):
    assert _verdict(width, hole, rotation) == expected


def test_boundaries_are_sharp():
    """Just below a limit is refused, at it the scene passes (with the marginal warning)."""
    assert _verdict(14.99, 10) == "refuse" and _verdict(15.0, 10) == "warn"
    assert _verdict(7.49, 5, rotation=False) == "refuse" and _verdict(7.5, 5, rotation=False) == "warn"
    assert _verdict(5.99, 5) == "refuse" and _verdict(6.0, 5) == "warn"
    assert _verdict(15.0, 10.01) == "refuse"  # a hole just above 10 d takes the D = 20 d row
    assert _verdict(19.99, 10) == "warn" and _verdict(20.0, 10) == "accept"
    assert _verdict(39.99, 20) == "refuse" and _verdict(40.0, 20) == "accept"


def test_only_the_continuous_feed_is_checked():
    """Single pass and a pile at rest have no feed; triangles (not measured) are warned, not refused."""
    assert _verdict(12, 10, mode="single") == "accept"
    assert _verdict(12, 10, mode="none") == "accept"
    assert _verdict(1.2 * 16, 16, model="triangle", n=100) == "warn"


def test_the_rule_agrees_with_the_committed_measurement():
    """Every measured run the check accepts silently was steady with N constant; every run it refuses
    drifted or failed (granular walls, the deck's capped entry speed). Warned runs may be either."""
    recs = [json.loads(ln) for ln in RESULTS.read_text().splitlines() if ln.strip()]
    recs = [r for r in recs if r["rule"] == "capped" and r.get("walls", "granular") == "granular"]
    assert len(recs) >= 30
    seen = set()
    for r in recs:
        v = _verdict(r["W"], r["D"], r["rotation"], n=r["N"])
        seen.add(v)
        if v == "accept":
            assert r["verdict"] == "steady" and r["n_constant"], r
        if v == "refuse":
            assert r["verdict"] in ("drifting", "failed"), r
    assert seen == {"refuse", "warn", "accept"}
