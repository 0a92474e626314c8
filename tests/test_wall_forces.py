"""Side-wall forces from our own run folders (scene ``outputs.wall_forces``, Sec. IV C, Figs. 10-11).

A small silo (200 disks, W = 12, D = 3, hole plugged) settles to rest with
``silo-lmp run``; ``silo-lmp analyze RUN_DIR`` must find ``walls.lammpstrj`` on
its own and write the side-wall pressure next to the virial one. Checks against
independent calculations (raw dump text parsed here, not the analysis reader):

* force balance of the pile (Newton's third law + gravity): the load on the
  container disks equals N m g + sum_grains f_y (the grains' net force, from the
  grain dump) to dump precision, and the pile is at rest (net force << weight);
* virial theorem for sigma_xx: the area integral of the virial sigma_xx of the
  profile equals the moment of the container forces
  M = sum_walls x_w f_wx + sum_grains x_i f_ix, where the side-wall part of M is
  built from the profile's own side-wall pressure (x_wall * integral p_wall dy),
  to dump precision: the profile includes the half of every grain-wall pair virial
  that LAMMPS books on the wall atom (walls.lammpstrj carries the container disks'
  stress). Without that half (the grains' stress alone, as before the fix) the
  integral falls short of M by 0 < M - integral <= (r_c / 2) sum_walls |f_wx|.

Both also on 2 MPI ranks. The run takes ~2 s per rank count.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from silo_lmp.analysis import FieldMaps, Grid, PressureProfile, open_trajectory
from silo_lmp.run_folder import RunFolder
from silo_lmp.analysis.wall_forces import open_wall_forces
from silo_lmp.cli import main as cli_main
from silo_lmp.deck import write_deck
from silo_lmp.runner import run_scene
from silo_lmp.scene import Container, Grains, Protocol, Scene, SceneError, Walls, load_scene
from silo_lmp.scene.model import Dump, Flow, Outputs

N_GRAINS, WIDTH, HOLE, EVERY = 200, 12.0, 3.0, 500
COLUMNS = ("id", "type", "x", "y", "z", "vx", "vy", "vz", "fx", "fy", "stress")
#: LAMMPS writes dump floats with %g (6 significant digits): relative rounding <= 5e-6 per value
DUMP_REL_PRECISION = 5e-6
#: a pile at rest: the net force on the grains (sum of m a) is below this fraction of the weight
#: (rest criterion KE/grain < 1e-4 m g d: the grains' rattling is ~1e-2 of g per grain, incoherent)
REST_NET_FORCE_FRACTION = 0.02


def rest_scene(**outputs) -> Scene:
    """Hole plugged, no flow: the dump (settle phase) ends with the pile at rest."""
    out = dict(dump=Dump(every=EVERY, phases=("settle",), columns=COLUMNS), wall_forces=True)
    out.update(outputs)
    return Scene(name="rest", grains=Grains(n=N_GRAINS), container=Container(width=WIDTH, hole=HOLE),
                 protocol=Protocol(flow=Flow(mode="none")), outputs=Outputs(**out))


def last_frame(path) -> tuple[int, dict]:
    """(step, columns) of the last frame of a LAMMPS text dump, parsed from the text."""
    block = open(path).read().split("ITEM: TIMESTEP\n")[-1].splitlines()
    cols = block[7].split()[2:]
    a = np.array([ln.split() for ln in block[8:]], float)
    return int(block[0]), {c: a[:, i] for i, c in enumerate(cols)}


@pytest.fixture(scope="module", params=[1, 2], ids=["np1", "np2"])
def rest_run(request, tmp_path_factory):
    """A settled pile made by ``run_scene`` and analyzed by ``silo-lmp analyze RUN_DIR``."""
    np_ = request.param
    base = tmp_path_factory.mktemp(f"wall_forces_np{np_}")
    run = base / "rest"
    summ = run_scene(rest_scene(), run, np=np_, echo=False).summary
    assert summ.settled and summ.np == np_ and (run / "walls.lammpstrj").is_file()
    assert cli_main(["analyze", str(run), "--out", str(base / "out"), "--no-figures", "--quiet"]) == 0
    res = base / "out" / "rest"
    return run, res, summ


def test_deck_only_when_asked_and_nothing_resets_wall_forces(tmp_path):
    plain = write_deck(Scene(name="p", grains=Grains(n=N_GRAINS), container=Container(width=WIDTH, hole=HOLE),
                             outputs=Outputs(dump=Dump())), tmp_path / "plain").read_text()
    assert "walls.lammpstrj" not in plain and "group container" not in plain
    deck = write_deck(rest_scene(), tmp_path / "wf").read_text()
    assert "group container union walls plug" in deck
    assert f"dump walls container custom {EVERY} walls.lammpstrj id type x y z vx vy vz fx fy" in deck
    assert "Sec. IV C, Figs. 10-11" in deck
    assert "setforce" not in deck   # the walls' f is the contact force from the grains
    # with stress: computed on every atom, the container disks' values (their half of the grain-wall
    # pair virials) dumped with their forces
    assert "compute sa all stress/atom NULL" in deck
    assert "walls.lammpstrj id type x y z vx vy vz fx fy c_sa[1] c_sa[2] c_sa[4]" in deck
    nostress = write_deck(rest_scene(dump=Dump(every=EVERY, phases=("settle",))), tmp_path / "ns").read_text()
    assert "stress/atom" not in nostress and "walls.lammpstrj id type x y z vx vy vz fx fy\n" in nostress
    # wall forces stop with the grain dump (settle-only dump)
    assert deck.index("undump walls") > deck.index("undump silo")


def test_wall_forces_option_errors_name_the_key(tmp_path):
    with pytest.raises(SceneError, match=r"outputs\.wall_forces = True: needs outputs\.dump"):
        rest_scene(dump=None).normalised()
    s = rest_scene()
    rough = Scene(name="r", grains=s.grains,
                  container=Container(width=WIDTH, hole=HOLE, walls=Walls(type="rough")), outputs=s.outputs)
    with pytest.raises(SceneError, match=r"outputs\.wall_forces.*container\.walls\.type = rough"):
        rough.normalised()
    bad = tmp_path / "bad.yaml"
    bad.write_text("grains: {n: 200}\ncontainer: {width: 12, hole: 3}\noutputs: {dump: {every: 500}, wall_forces: yes_please}\n")
    with pytest.raises(SceneError, match=r"bad\.yaml: outputs\.wall_forces = 'yes_please': expected true or false"):
        load_scene(bad)


def test_force_balance_of_the_pile_at_rest(rest_run):
    run, res, summ = rest_run
    wf = json.loads((res / "analysis.json").read_text())["wall_forces"]
    step, grains = last_frame(run / "dump.lammpstrj")
    wstep, walls = last_frame(run / "walls.lammpstrj")
    assert wf["at_rest"] and wf["step"] == step == wstep == summ.steps.settle
    g = summ.geometry.gravity
    weight = N_GRAINS * 1.0 * g
    assert wf["weight"] == pytest.approx(weight)
    # Newton 3 + gravity: load on all container disks = weight + sum of the grains' (pair + gravity) forces
    net = grains["fy"].sum()
    tol = DUMP_REL_PRECISION * (np.abs(grains["fy"]).sum() + np.abs(walls["fy"]).sum())
    assert wf["load_total"] == pytest.approx(-walls["fy"].sum(), abs=tol)
    assert wf["load_total"] - weight == pytest.approx(net, abs=tol)
    # at rest the base, plug and side walls carry the weight
    assert abs(net) < REST_NET_FORCE_FRACTION * weight
    assert abs(wf["load_over_weight"] - 1.0) < REST_NET_FORCE_FRACTION
    # the side walls are pushed outward; they carry little weight: the transverse force (Eqs. 5-6) is
    # velocity dependent, there is no static friction at rest (the sign of the small share varies)
    assert wf["push_left"] > 0 and wf["push_right"] > 0
    assert abs(wf["side_fraction"]) < 0.5


def test_side_wall_profile_against_virial_sigma_xx(rest_run):
    run, res, summ = rest_run
    geo = summ.geometry
    prof = np.genfromtxt(res / "pressure_profile.csv", delimiter=",", names=True)
    info = json.loads((res / "analysis.json").read_text())["pressure_profile"]
    assert info["wall"] and info["wall_source"] == "walls dump"
    dy = float(np.diff(prof["y"])[0])
    f_left, f_right = prof["f_wall_left"].sum(), prof["f_wall_right"].sum()
    _, grains = last_frame(run / "dump.lammpstrj")
    _, walls = last_frame(run / "walls.lammpstrj")
    r_c = geo.disk_diameter
    x_wl, x_wr = geo.x_lo - r_c / 2, geo.x_hi + r_c / 2   # side-wall disk centres
    side = walls["y"] > geo.base_y + 0.5
    # the side-wall pressure is force per wall length: per strip sum |f_x| / (disks in it x their spacing),
    # not sum |f_x| / dy (strips of d hold one or two disks of spacing 0.891 d)
    spacing = geo.disk_diameter * 2 ** (-1 / 6)   # default side spacing: sigma
    n_left = np.histogram(walls["y"][side & (walls["x"] < 0)], np.r_[prof["y"] - dy / 2, prof["y"][-1] + dy / 2])[0]
    has = n_left > 0
    # (the analysis measures the spacing on dumped positions, 6 significant digits)
    assert prof["p_wall_left"][has] == pytest.approx(prof["f_wall_left"][has] / (n_left[has] * spacing), rel=5e-4)
    assert np.all(np.isnan(prof["p_wall_left"][~has]))
    # the profile's side-wall forces are those of the dumped side-wall disks (all push outward at rest)
    assert f_left == pytest.approx(-walls["fx"][side & (walls["x"] < 0)].sum(), rel=1e-6)
    assert f_right == pytest.approx(walls["fx"][side & (walls["x"] > 0)].sum(), rel=1e-6)
    # moment of the forces on the grains' container: side walls from the profile, base/plug and grains raw
    moment = (-x_wl * f_left + x_wr * f_right + (walls["x"] * walls["fx"])[~side].sum()
              + (grains["x"] * grains["fx"]).sum())
    area_integral = prof["sigma_xx"].sum() * geo.width * dy
    assert info["wall_virial_included"] is True and "c_sa[1]" in walls
    # the grains' own stress (kinetic term m vx vx removed) and the wall disks' halves, from the raw text
    grain_part = -(grains["c_sa[1]"] + grains["vx"] ** 2).sum()
    wall_half = -walls["c_sa[1]"].sum()
    tol = DUMP_REL_PRECISION * (np.abs(grains["x"] * grains["fx"]).sum() + np.abs(walls["x"] * walls["fx"]).sum()
                                + np.abs(grains["c_sa[1]"]).sum() + np.abs(walls["c_sa[1]"]).sum())
    assert area_integral == pytest.approx(grain_part + wall_half, abs=tol)
    # virial theorem at rest: the whole pair virial (both halves of every grain-wall pair) = the moment
    assert area_integral == pytest.approx(moment, abs=tol)
    # the wall half is what the grains' stress alone missed: positive (compression), at most r_c/2 sum |f_wx|,
    # and not negligible (a few per cent of the integral in this narrow pile)
    half_wall_virial_max = 0.5 * r_c * np.abs(walls["fx"]).sum()
    assert 0.02 * area_integral < wall_half <= half_wall_virial_max + tol
    assert moment - half_wall_virial_max - tol <= grain_part < moment - tol
    # and the test is not empty: the side walls carry most of the moment
    assert -x_wl * f_left + x_wr * f_right > 0.5 * area_integral


def test_python_api_and_step_mismatch(rest_run, tmp_path):
    run, res, _ = rest_run
    g = RunFolder(run).geometry
    traj = open_trajectory(run / "dump.lammpstrj", g)
    walls = open_wall_forces(run / "walls.lammpstrj", g)
    pp = PressureProfile(traj, g, dy=g.grain_diameter, walls=walls).run(start=-1)
    prof = np.genfromtxt(res / "pressure_profile.csv", delimiter=",", names=True)
    assert np.allclose(pp.results.p_wall, prof["p_wall"], rtol=1e-9, equal_nan=True)   # NaN: no wall disk
    # a walls dump that misses the grain dump's steps is refused, naming the file
    first = open(run / "walls.lammpstrj").read().split("ITEM: TIMESTEP\n")[1]
    bad = tmp_path / "walls.lammpstrj"
    bad.write_text("ITEM: TIMESTEP\n" + first)
    with pytest.raises(ValueError, match=r"walls\.lammpstrj: no frame at step"):
        PressureProfile(traj, g, walls=open_wall_forces(bad, g)).run()


def test_flow_phase_dump_is_not_taken_for_a_pile_at_rest(tmp_path):
    """Dump during the flow only: analyzed over all frames, flagged not at rest; the open plug feels nothing."""
    s = rest_scene(dump=Dump(every=EVERY, phases=("flow",), columns=COLUMNS))
    s = Scene(name="flow", grains=s.grains, container=s.container, outputs=s.outputs,
              protocol=Protocol(flow=Flow(mode="recycle", steps=2 * EVERY)))
    run = tmp_path / "flow"
    run_scene(s, run, echo=False)
    # two dump intervals of flow are too short for a flux: analyzed, but exit status 1 (not measured)
    assert cli_main(["analyze", str(run), "--out", str(tmp_path / "out"), "--no-figures", "--quiet"]) == 1
    a = json.loads((tmp_path / "out" / "flow" / "analysis.json").read_text())
    assert a["flux_measured"] is False
    assert a["wall_forces"]["at_rest"] is False
    assert a["pressure_profile"]["frames"] == [a["steps"][0], a["steps"][1]]
    _, walls = last_frame(run / "walls.lammpstrj")
    plug = walls["type"] == 3
    assert plug.any() and np.all(walls["fx"][plug] == 0) and np.all(walls["fy"][plug] == 0)


def test_wall_forces_without_stress_give_the_balance_and_say_why_no_profile(tmp_path):
    run = tmp_path / "nostress"
    run_scene(rest_scene(dump=Dump(every=EVERY, phases=("settle",))), run, echo=False)
    assert cli_main(["analyze", str(run), "--out", str(tmp_path / "out"), "--no-figures", "--quiet"]) == 0
    a = json.loads((tmp_path / "out" / "nostress" / "analysis.json").read_text())
    assert "pressure_profile" not in a and "stress" in a["wall_forces"]["note"]
    assert abs(a["wall_forces"]["load_over_weight"] - 1.0) < REST_NET_FORCE_FRACTION


def test_pressure_map_includes_the_walls_half_of_grain_wall_virials(rest_run):
    """The coarse-grained maps (Fig. 9) with ``walls``: the area integral of the map's sigma_xx is the whole
    pair virial, grains' halves + the container disks' halves (raw text), i.e. the moment of the forces on
    the container (virial theorem at rest, computed here from the raw forces of both dumps); without the
    walls it falls short by the wall half. Also what ``silo-lmp analyze`` wrote for the run's maps."""
    run, res, summ = rest_run
    g = RunFolder(run).geometry
    traj = open_trajectory(run / "dump.lammpstrj", g)
    walls = open_wall_forces(run / "walls.lammpstrj", g)
    d = g.grain_diameter
    grid = Grid.regular(g.x_lo, g.x_hi, g.base_y - d, float(traj.frame(-1).y.max()) + d, d)
    with_w = FieldMaps(traj, grid, walls=walls).run(start=-1)
    without = FieldMaps(traj, grid).run(start=-1)
    area = grid.bin_area
    _, grains = last_frame(run / "dump.lammpstrj")
    _, wall = last_frame(run / "walls.lammpstrj")
    grain_part = -(grains["c_sa[1]"] + grains["vx"] ** 2).sum()
    wall_half = -wall["c_sa[1]"].sum()
    moment = (wall["x"] * wall["fx"]).sum() + (grains["x"] * grains["fx"]).sum()
    tol = DUMP_REL_PRECISION * (np.abs(grains["x"] * grains["fx"]).sum() + np.abs(wall["x"] * wall["fx"]).sum()
                                + np.abs(grains["c_sa[1]"]).sum() + np.abs(wall["c_sa[1]"]).sum())
    sxx_with = float(np.sum(with_w.virial_stress[..., 0] * area))
    sxx_without = float(np.sum(without.virial_stress[..., 0] * area))
    assert with_w.wall_virial_included and not without.wall_virial_included
    assert sxx_with == pytest.approx(grain_part + wall_half, abs=tol)
    assert sxx_with == pytest.approx(moment, abs=tol)
    assert sxx_without == pytest.approx(grain_part, abs=tol)
    assert sxx_without < moment - 0.02 * moment   # the bias the walls remove: a few per cent in this pile
    # the pressure (trace) integral: the global check counts the walls' part
    chk = with_w.virial_check()
    assert chk["rel_error"] < 1e-9 and chk["direct_walls"] > 0.02 * chk["direct"]
    assert without.virial_check()["direct_walls"] == 0.0
    # the wall halves sit in the bins along the walls and the base: the interior is unchanged
    diff = with_w.pressure_virial - without.pressure_virial
    inner = (np.abs(grid.x_centres - g.x_lo) > 1.5 * d) & (np.abs(grid.x_centres - g.x_hi) > 1.5 * d)
    assert np.allclose(diff[inner][:, grid.y_centres > g.base_y + 1.5 * d], 0.0)
    assert diff[~inner].sum() > 0
    # results are read-only (freud style)
    with pytest.raises(ValueError):
        with_w.pressure[0, 0] = 0.0
    # silo-lmp analyze used the walls for the run's maps
    maps = json.loads((res / "analysis.json").read_text())["maps"]
    assert maps["wall_virial_included"] is True
    assert maps["virial_check"]["direct_walls"] > 0 and maps["virial_check"]["rel_error"] < 1e-9


def test_pressure_map_walls_errors_name_what_is_missing(rest_run, tmp_path):
    run, _, _ = rest_run
    g = RunFolder(run).geometry
    traj = open_trajectory(run / "dump.lammpstrj", g)
    grid = Grid.regular(g.x_lo, g.x_hi, g.base_y - 1, g.base_y + 10, 1.0)
    # a walls dump without the stress columns
    text = open(run / "walls.lammpstrj").read()
    frames = text.split("ITEM: TIMESTEP\n")[1:]
    def strip_stress(fr):
        lines = fr.splitlines()
        lines[7] = lines[7].replace(" c_sa[1] c_sa[2] c_sa[4]", "")
        return "\n".join(lines[:8] + [" ".join(ln.split()[:10]) for ln in lines[8:]]) + "\n"
    nos = tmp_path / "walls.lammpstrj"
    nos.write_text("".join("ITEM: TIMESTEP\n" + strip_stress(f) for f in frames))
    with pytest.raises(ValueError, match=r"walls\.lammpstrj.*c_sa\[1\].*outputs\.wall_forces"):
        FieldMaps(traj, grid, walls=open_wall_forces(nos, g))
    # a walls dump that misses the analysed step
    one = tmp_path / "one" / "walls.lammpstrj"
    one.parent.mkdir()
    one.write_text("ITEM: TIMESTEP\n" + frames[0])
    with pytest.raises(ValueError, match=r"walls\.lammpstrj: no frame at step"):
        FieldMaps(traj, grid, walls=open_wall_forces(one, g)).run(start=-1)
