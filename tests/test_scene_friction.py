"""The static-friction option of the scene model (``grains.friction_kt``): off by default
and absent from decks unless set; rendered as ``pair_style gran/wca friction k_t``;
refused where it cannot apply; the pre-run check includes the tangential spring mode
(silo_lmp.deck.stability, docs/stability.md)."""

import math

import pytest

from silo_lmp.deck import build
from silo_lmp.deck.stability import StabilityError, analyze, check_timestep
from silo_lmp.physics.modes import SLIDE_RATE_NO_ROTATION, SPIN_RATE, lattice_blocks, verlet_limit
from silo_lmp.scene import Container, Grains, Scene, SceneError, SiloLayout


def disk(dt=1e-3, **grains):
    return Scene(name="d", dt=dt, grains=Grains(n=200, **grains), container=Container(width=15, hole=5))


def pair_lines(scene):
    return [ln for ln in build(scene).text.splitlines() if ln.startswith("pair_style")]


def test_off_by_default_and_absent_from_the_deck():
    assert Grains().friction_kt is None
    text = build(disk()).text
    assert "friction" not in text
    assert pair_lines(disk()) == ["pair_style gran/wca"]


def test_on_renders_the_pair_style_keyword():
    assert pair_lines(disk(friction_kt=2000.0)) == ["pair_style gran/wca friction 2000"]


@pytest.mark.parametrize("grains,needle", [
    (dict(friction_kt=0.0), "must be > 0"),
    (dict(friction_kt=-5.0), "must be > 0"),
    (dict(friction_kt=100.0, mu=0.0), "needs the transverse force"),
    (dict(friction_kt=100.0, transverse=False, rotation=False, gamma_s=0.0, mu=0.0),
     "needs the transverse force"),
])
def test_bad_values_name_the_key(grains, needle):
    with pytest.raises(SceneError) as ei:
        disk(**grains).normalised()
    assert "grains.friction_kt" in str(ei.value) and needle in str(ei.value)


def test_triangles_refuse_friction():
    s = Scene(name="t", grains=Grains(model="triangle", n=20, friction_kt=100.0),
              container=Container(width=20, hole=8))
    with pytest.raises(SceneError, match="grains.friction_kt.*circular grains only"):
        s.normalised()


def test_lattice_spring_rate_is_the_transverse_damping_matrix():
    """The spring acts on the sliding coordinate of Eq. (6) like gamma_s: the lattice
    stiffness eigenvalue for k_t equals the damping one for gamma_s = k_t."""
    inertia = 0.5 * 0.5 ** 2   # nve/sphere disc, radius 1/2
    from test_physics_modes import largest

    assert largest(lattice_blocks(1.0, 0.0, 1.0, inertia=inertia), 1) == pytest.approx(SPIN_RATE)
    assert largest(lattice_blocks(1.0, 0.0, 1.0), 1) == pytest.approx(SLIDE_RATE_NO_ROTATION)


@pytest.mark.parametrize("rotation", [True, False])
def test_stability_check_includes_the_spring_mode(rotation):
    kt = 1.0e5
    extra = {} if rotation else dict(rotation=False, transverse=True)
    st = analyze(SiloLayout(disk(friction_kt=kt, **extra).normalised()))
    lim = [lim for lim in st.limits if lim.mode == "tangential spring mode"]
    assert len(lim) == 1
    rate = SPIN_RATE if rotation else SLIDE_RATE_NO_ROTATION
    # the spring (lattice rate) with its dashpot gamma_s = 100 (typical pile, 4.5 of 6 contacts): a
    # sticking contact is linear, both act on the same sliding coordinate
    gs = 100.0
    assert lim[0].dt_max == pytest.approx(verlet_limit(rate * kt, rate * 4.5 / 6 * gs))
    assert lim[0].dt_max < 0.8 * verlet_limit(rate * kt, 0.0)
    assert lim[0].keys == (("grains.friction_kt", kt), ("grains.gamma_s", gs))
    # no spring limit when the option is off
    assert not [x for x in analyze(SiloLayout(disk().normalised())).limits
                if x.mode == "tangential spring mode"]


def test_stiff_spring_refused_at_the_paper_dt_naming_kt():
    kt = 1.0e7   # w = sqrt(24 k_t / m) = 1.5e4: dt_max = 1.3e-4 < 1e-3
    with pytest.raises(StabilityError) as ei:
        check_timestep(SiloLayout(disk(friction_kt=kt).normalised()))
    assert "grains.friction_kt" in ei.value.keys
    h = 2.0 / math.sqrt(SPIN_RATE * kt)
    check_timestep(SiloLayout(disk(dt=0.5 * h, friction_kt=kt).normalised()), strict=True)


def gaps_scene(dt, kt):
    """validation/stability_gaps.py's frictional silo: 300 disks, W = 15, D = 5, fill packing 0.45."""
    from silo_lmp.scene import Fill, Protocol

    return Scene(name="gaps", dt=dt, grains=Grains(n=300, friction_kt=kt), container=Container(width=15, hole=5),
                 protocol=Protocol(fill=Fill(packing=0.45))).normalised()


SPRING_MEASURED = [  # k_t, dt that came to rest (KE per grain < 1e-12 within 20 time units), dt whose KE stayed
    (1e5, 6e-4, 1.0e-3),  # flat (1e-7 ... 6e-7 per grain: the springs chatter at the Coulomb cap); gamma_s = 100
    (1e5, 6e-4, 1.1e-3),
    (1e4, 1.0e-3, 1.6e-3),
    (1e3, 1.0e-3, 1.5e-3),
]


@pytest.mark.parametrize("kt,rests,flat", SPRING_MEASURED)
def test_spring_mode_with_gamma_s_refuses_the_measured_chatter(kt, rests, flat):
    """validation/results/stability_gaps.jsonl: with gamma_s left out the old limit 2 / sqrt(24 k_t / m)
    accepted the flat piles (k_t = 1e5 at 0.78 and 0.85 of it); with the dashpot in the mode the check
    accepts the dt that came to rest and refuses those that chattered."""
    check_timestep(SiloLayout(gaps_scene(rests, kt)))
    with pytest.raises(StabilityError) as ei:
        check_timestep(SiloLayout(gaps_scene(flat, kt)))
    assert "grains.friction_kt" in ei.value.keys and "never comes to rest" in str(ei.value)
    if kt == 1e5:
        assert flat < 2.0 / math.sqrt(SPIN_RATE * kt)   # the old limit accepted it


def test_off_leaves_scene_files_and_campaign_hashes_unchanged(tmp_path):
    """friction_kt = None is left out of the plain-dict form, so scene files, summaries and
    campaign run hashes of scenes without it are what they were before the option existed."""
    from silo_lmp.campaign.plan import run_hash
    from silo_lmp.scene import dump_scene, load_scene
    from silo_lmp.scene.io import scene_to_dict

    off = disk().normalised()
    assert "friction_kt" not in scene_to_dict(off)["grains"]
    on = disk(friction_kt=500.0).normalised()
    assert scene_to_dict(on)["grains"]["friction_kt"] == 500.0
    assert run_hash(off, {}) != run_hash(on, {})
    dump_scene(on, tmp_path / "on.yaml")
    assert load_scene(tmp_path / "on.yaml").grains.friction_kt == 500.0
