"""Scene model: paper defaults, Python == YAML, and each bad input gets its message."""

import math

import pytest
import yaml

from silo_lmp.deck.fill import triangle_body
from silo_lmp.scene import (
    Container, Grains, Scene, SceneError, SiloLayout, Walls, load_scene, scene_from_dict, scene_to_yaml,
)

#: r_c / sigma: the WCA force 48 eps/r [(sigma/r)^12 - (sigma/r)^6 / 2] (Eq. 3) vanishes there
RC = 2.0 ** (1.0 / 6.0)
#: float tolerance for quantities derived in a few operations from sigma
REL = 1e-14


def test_disk_defaults_are_the_papers():
    """Sec. III D: for circular grains r_c (the grain diameter) is the unit of length,
    epsilon = m = 1; g, gamma_n, gamma_s, mu, dt are the paper's numbers in those units."""
    s = Scene().normalised()
    g = s.grains
    assert (g.epsilon, g.mass) == (1.0, 1.0)
    # r_c = 1: the Eq. (3) force vanishes at r = 1, i.e. (sigma / 1)^6 = 1/2
    assert g.sigma**6 == pytest.approx(0.5, rel=REL)
    assert g.r_c == pytest.approx(1.0, rel=REL) and g.diameter == pytest.approx(1.0, rel=REL)
    assert (g.gamma_n, g.gamma_s, g.mu) == (100.0, 100.0, 0.5)
    assert s.gravity == 10.0 and s.dt == 1e-3
    # W = 50 d and D = 10 d in the paper's Sec. IV A silo
    d = g.diameter
    assert s.container.width / d == pytest.approx(50.0, rel=REL)
    assert s.container.hole / d == pytest.approx(10.0, rel=REL)
    # Sec. III B: base spacing 0.5 sigma, side walls sigma, i.e. 0.445 and 0.891 r_c
    w = s.container.walls
    assert w.base_spacing == pytest.approx(0.5 * g.sigma, rel=REL)
    assert w.side_spacing == pytest.approx(g.sigma, rel=REL)
    assert w.base_spacing / g.r_c == pytest.approx(0.4454, abs=1e-4)
    assert w.side_spacing / g.r_c == pytest.approx(0.8909, abs=1e-4)


@pytest.mark.parametrize("sigma", [1.0, 2.0])
def test_explicit_sigma_is_kept_and_the_wall_spacings_follow_it(sigma):
    s = scene_from_dict({"grains": {"sigma": sigma, "n": 10}, "container": {"width": 30, "hole": 8}})
    g, w = s.grains, s.container.walls
    assert g.sigma == sigma
    assert g.r_c == pytest.approx(RC * sigma, rel=REL) and g.diameter == pytest.approx(RC * sigma, rel=REL)
    assert w.base_spacing == pytest.approx(0.5 * sigma, rel=REL)
    assert w.side_spacing == pytest.approx(sigma, rel=REL)
    # explicit spacings win over the sigma-based defaults
    s2 = scene_from_dict({"grains": {"sigma": sigma, "n": 10},
                          "container": {"width": 30, "hole": 8, "walls": {"base_spacing": 0.3 * sigma}}})
    assert s2.container.walls.base_spacing == 0.3 * sigma


def test_triangle_defaults_are_the_papers():
    s = Scene(grains=Grains(model="triangle", n=10), container=Container(width=20, hole=8)).normalised()
    g = s.grains
    # Sec. III D: for triangles sigma is the unit of length (r_c = 2^(1/6))
    assert (g.epsilon, g.sigma, g.mass) == (1.0, 1.0, 1.0)
    assert g.r_c == pytest.approx(RC, rel=REL)
    assert g.spacing == 1.6 and g.gamma_n == 2.0 and g.gamma_s == 0.0 and g.mu == 0.0
    assert s.gravity == 1.0 and not g.transverse and s.dt == 1e-3
    # circumscribed circle: 2 * 1.6 r_c / sqrt(3) + r_c = 2.8475 r_c (docs/units.md; the paper rounds to 2.84)
    assert g.diameter / g.r_c == pytest.approx(1 + 2 * 1.6 / 3**0.5, rel=1e-12)
    assert s.container.walls.base_spacing == pytest.approx(RC)
    assert s.container.walls.side_spacing == pytest.approx(RC)


def test_python_and_yaml_build_the_same_scene(tmp_path):
    py = Scene(name="x", grains=Grains(n=500), container=Container(width=30, hole=6,
                                                                   walls=Walls(type="rough"))).normalised()
    f = tmp_path / "x.yaml"
    f.write_text("name: x\ngrains: {n: 500}\ncontainer: {width: 30, hole: 6, walls: {type: rough}}\n")
    assert load_scene(f) == py
    # normalised YAML round trip is exact
    assert scene_from_dict(yaml.safe_load(scene_to_yaml(py))) == py


BAD = [
    ({"grains": {"colour": "red"}}, "grains.colour", "unknown key"),
    ({"container": {"width": "wide"}}, "container.width", "expected a number"),
    ({"container": {"hole": -1}}, "container.hole", "must be >= 0"),
    ({"container": {"width": -5}}, "container.width", "must be > 0"),
    ({"container": {"width": 20, "hole": 25}}, "container.hole", "smaller than container.width"),
    ({"grains": {"n": 3000}, "container": {"height": 10}}, "grains.n", "above container.height"),
    ({"grains": {"n": 0}}, "grains.n", "positive integer"),
    ({"grains": {"n": 2.5}}, "grains.n", "expected an integer"),
    ({"grains": {"model": "triangle", "spacing": 0.9}}, "grains.spacing", "would overlap"),
    ({"grains": {"model": "triangle", "spacing": 2.0}}, "grains.spacing", "would\nnot close".replace("\n", " ")),
    ({"grains": {"model": "square"}}, "grains.model", "one of disk, triangle"),
    ({"grains": {"model": "triangle"}, "container": {"walls": {"type": "elastic"}}},
     "container.walls.type", "rigid triangles"),
    ({"grains": {"model": "triangle", "transverse": True}}, "grains.transverse", "normal damping only"),
    ({"container": {"walls": {"type": "glass"}}}, "container.walls.type", "one of granular"),
    ({"container": {"walls": {"side_spacing": 1.5}}}, "container.walls.side_spacing", "cannot pass"),
    ({"grains": {"gamma_n": -1}}, "grains.gamma_n", "must be >= 0"),
    ({"protocol": {"fill": {"packing": 0.7}}}, "protocol.fill.packing", "area fraction"),
    ({"protocol": {"flow": {"mode": "sideways"}}}, "protocol.flow.mode", "one of recycle"),
    ({"protocol": {"settle": {"chunk": 0}}}, "protocol.settle.chunk", "positive integer"),
    ({"outputs": {"dump": {"columns": ["x", "pressure"]}}}, "outputs.dump.columns", "one of id"),
    ({"outputs": {"dump": {"columns": ["id", "mol", "x"]}}}, "outputs.dump.columns", "no molecule id"),
    ({"grains": {"rotation": "yes"}}, "grains.rotation", "true or false"),
    ({"dt": 0}, "dt", "must be > 0"),
    ({"seed": 0}, "seed", "1..900000000"),
    ({"name": "a b"}, "name", "without spaces"),
    ({"protocol": {"guards": {"min_distance": 2.0}}}, "protocol.guards.min_distance", "below the contact"),
]


@pytest.mark.parametrize("data,path,fragment", BAD, ids=[b[1] + ":" + str(i) for i, b in enumerate(BAD)])
def test_bad_input_names_key_value_and_allowed(data, path, fragment):
    with pytest.raises(SceneError) as ei:
        scene_from_dict(data)
    e = ei.value
    assert e.path == path
    assert fragment in str(e), str(e)
    assert repr(e.value) in str(e)


def test_yaml_error_names_the_file(tmp_path):
    f = tmp_path / "bad.yaml"
    f.write_text("container: {hole: 60}\n")
    with pytest.raises(SceneError, match=r"bad\.yaml: container\.hole = 60"):
        load_scene(f)


def test_disk_moment_of_inertia_is_solid_disc():
    g = Scene().normalised().grains
    # solid disc of unit mass and unit diameter (r_c = 1): I = m R^2 / 2 = 1/8
    assert g.moment_of_inertia == pytest.approx(0.125, rel=REL)


def test_triangle_moment_of_inertia_from_body_coordinates():
    g = Scene(grains=Grains(model="triangle", n=1), container=Container(width=20, hole=8)).normalised().grains
    body = triangle_body(g.spacing, g.r_c)
    assert body.mean(axis=0) == pytest.approx([0, 0], abs=1e-14)  # centre of mass at the centre disk
    # parallel-axis sum over the point masses + rigid/small's sphere term 0.4 m a^2 per disk
    expected = float((body**2).sum()) + 4 * 0.4 * (g.r_c / 2) ** 2
    assert g.moment_of_inertia == pytest.approx(expected, rel=1e-12)
    # corner-to-corner spacing is 1.6 r_c
    assert math.dist(body[0], body[1]) == pytest.approx(1.6 * g.r_c, rel=1e-12)


def test_hole_is_the_clear_gap_between_base_disk_surfaces():
    s = Scene(container=Container(width=30, hole=7.3)).normalised()
    layout = SiloLayout(s)
    a = s.grains.r_c / 2
    left = max(x for x, _ in layout.base if x < 0)
    right = min(x for x, _ in layout.base if x > 0)
    assert (right - a) - (left + a) == pytest.approx(7.3, abs=1e-12)
    # the plug closes the hole at a spacing no larger than the base spacing
    xs = [left] + [x for x, _ in layout.plug] + [right]
    gaps = [b - c for c, b in zip(xs, xs[1:])]
    assert max(gaps) <= s.container.walls.base_spacing + 1e-12 and min(gaps) > 0
    # base spacing honoured and the corner disks sit under the side walls
    bx = [x for x, _ in layout.base]
    assert min(bx) == pytest.approx(layout.x_lo - a) and max(bx) == pytest.approx(layout.x_hi + a)
    same_side = [b - c for c, b in zip(bx, bx[1:]) if not (c < 0 < b)]
    assert max(same_side) <= 0.5 * s.grains.sigma + 1e-12  # Sec. III B: 0.5 sigma


#: the same invalid value built in Python and written in YAML: (Python scene, YAML text, dotted key)
SAME_BAD = [
    (lambda: Scene(container=Container(walls=Walls(type="rugh"))),
     "container: {walls: {type: rugh}}", "container.walls.type"),
    (lambda: Scene(container=Container(width="50")), "container: {width: '50'}", "container.width"),
    (lambda: Scene(grains=Grains(n=150.5)), "grains: {n: 150.5}", "grains.n"),
    (lambda: Scene(container=Container(hole=None)), "container: {hole: null}", "container.hole"),
    (lambda: Scene(dt=float("nan")), "dt: .nan", "dt"),
    (lambda: Scene(grains=Grains(spacing=1.5)), "grains: {spacing: 1.5}", "grains.spacing"),
]


@pytest.mark.parametrize("build,text,path", SAME_BAD, ids=[b[2] for b in SAME_BAD])
def test_python_and_yaml_scenes_are_refused_by_the_same_validator(tmp_path, build, text, path):
    """Issue: a Python-built scene skipped the type/choices checks that YAML got."""
    with pytest.raises(SceneError) as py:
        build().normalised()
    f = tmp_path / "bad.yaml"
    f.write_text(text + "\n")
    with pytest.raises(SceneError) as ya:
        load_scene(f)
    assert py.value.path == ya.value.path == path
    assert py.value.expected == ya.value.expected


def test_rough_typo_does_not_reach_the_deck():
    from silo_lmp.deck import build

    with pytest.raises(SceneError, match="container.walls.type = 'rugh': expected one of granular"):
        build(Scene(container=Container(walls=Walls(type="rugh"))))
