"""silo_lmp.deck.recycle renders deck lines LAMMPS accepts, and rejects bad values by name."""

import pytest

from silo_lmp.lmp import new_lammps
from silo_lmp.deck.recycle import RecycleFix, RecycleRun


def _fix(**kw):
    base = dict(base_y=0.0, x_lo=0.5, x_hi=20.5, diameter=2.0 ** (1 / 6))
    base.update(kw)
    return RecycleFix(**base)


def test_render_writes_only_what_is_set():
    """Defaults live in the C++ fix (docs/recycler.md): unset fields are not written."""
    line = _fix().render()
    assert line == f"fix recycle grains silo/recycle base_y 0.0 x_lo 0.5 x_hi 20.5 diameter {2.0 ** (1 / 6)!r}"
    full = _fix(mode="recycle", place="lowest", drop=2.0, vin_window=50, vin_initial=1.0, orient="random",
                jitter=0.5, seed=5871, log="exits.log", append=False, sync=10).render()
    assert full == line + (" mode recycle place lowest drop 2.0 vin measured 50 1.0 orient random jitter 0.5"
                           " seed 5871 log exits.log append no sync 10")
    assert _fix(vin=2.0).render() == line + " vin constant 2.0"
    assert _fix(vmax=14.0).render() == line + " vmax 14.0"
    assert RecycleRun(_fix(), 1000, 250).render() == 'run 1000 pre yes post no every 250 "silo_recycle recycle"'
    assert RecycleRun(_fix(mode="periodic"), 1000).render() == "run 1000"


@pytest.mark.parametrize(
    "kw, field",
    [
        (dict(x_hi=0.0), "x_hi"),
        (dict(diameter=0.0), "diameter"),
        (dict(mode="loop"), "mode"),
        (dict(orient="up"), "orient"),
        (dict(jitter=1.5), "jitter"),
        (dict(fix_id="a b"), "fix_id"),
        (dict(park=1.0), "park"),
        (dict(vin=-1.0), "vin"),
        (dict(sync=0), "sync"),
        (dict(place="top"), "place"),
        (dict(vin_window=50), "vin_window"),
        (dict(vin=1.0, vin_window=50, vin_initial=1.0), "vin_window"),
        (dict(seed=0), "seed"),
        (dict(vmax=0.0), "vmax"),
        (dict(vin=1.0, vmax=5.0), "vmax"),
    ],
)
def test_bad_values_name_the_field(kw, field):
    with pytest.raises(ValueError, match=f"RecycleFix.{field}"):
        _fix(**kw)


def test_bad_run_values():
    with pytest.raises(ValueError, match="RecycleRun.every"):
        RecycleRun(_fix(), 100, 0)


def test_rendered_line_is_accepted_by_lammps(tmp_path):
    lmp = new_lammps()
    try:
        for c in ["units lj", "dimension 2", "atom_style sphere", "boundary f m p",
                  "region box block 0 22 -5 10 -0.5 0.5", "create_box 1 box",
                  "create_atoms 1 single 5 5 0", "group grains type 1"]:
            lmp.command(c)
        fix = _fix(vin=2.0, gap=0.1, contact=1.1, strip=2.0, log=str(tmp_path / "e.log"), seed=3, sync=5)
        lmp.command(fix.render())
        assert lmp.extract_fix("recycle", 0, 0) == 0.0  # global scalar: no exits yet
        assert lmp.extract_fix("recycle", 0, 1, 4) == 2.0  # f_recycle[5]: the inlet speed given
        assert (tmp_path / "e.log").read_text().startswith("# silo-lmp exit log v1\n")
        # the minimal line takes the fix's defaults: measured inlet speed, 1.0 before any exit
        lmp.command("unfix recycle")
        lmp.command(_fix().render())
        assert lmp.extract_fix("recycle", 0, 1, 4) == 1.0
        # vmax caps the measured speed, the starting speed included
        lmp.command("unfix recycle")
        lmp.command(_fix(vin_window=50, vin_initial=3.0, vmax=2.5).render())
        assert lmp.extract_fix("recycle", 0, 1, 4) == 2.5  # f_recycle[5] before any recycle: min(V0, vmax)
    finally:
        lmp.close()
