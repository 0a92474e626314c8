"""Coarse-grained fields on synthetic dumps with known answers: KE, density, pressure profiles."""

import numpy as np
import pytest

from silo_lmp.analysis import FieldMaps, GrainTrajectory, Grid, PressureProfile, RunGeometry, write_dump

A = 1.0          # lattice spacing: number density 1/A^2
L = 12           # lattice is L x L grains, centres at 0.5 .. 11.5 (2x2 bins split the halves)
RHO_G = 0.8      # rho * g of the hydrostatic column (pressure per length)
H = 12.0         # height at which the hydrostatic pressure vanishes
INERTIA = 0.125  # I of a unit-mass disk of diameter 1 (m d^2 / 8)
V_LEFT = np.array([1.0, -2.0])
OMEGA = 3.0
DELTA = 0.4      # velocity fluctuation about the mean flow in the right half
#: float32 positions/velocities in MDAnalysis: relative error < 1e-6 on the quantities below
F32_RTOL = 1e-5

STRESS_COLS = ("c_sa[1]", "c_sa[2]", "c_sa[4]")


def lattice():
    g = (np.arange(L) + 0.5) * A
    X, Y = np.meshgrid(g, g, indexing="ij")
    return X.ravel(), Y.ravel()


def p_hydro(y):
    return RHO_G * (H - y)


def make_dump(path, n_frames=2, ke_in_stress=False, walls=False):
    x, y = lattice()
    n = x.size
    left = x < L * A / 2
    # right half: checkerboard of +-DELTA in vx so every 2x2 bin has zero mean fluctuation
    ix, iy = np.floor(x / A).astype(int), np.floor(y / A).astype(int)
    sign = np.where((ix + iy) % 2 == 0, 1.0, -1.0)
    vx = np.where(left, V_LEFT[0], DELTA * sign)
    vy = np.where(left, V_LEFT[1], 0.0)
    om = np.where(left, OMEGA, 0.0)
    # per-atom stress*volume for a hydrostatic state: S = -P * (area per grain), isotropic
    s = -p_hydro(y) * A * A
    sxx, syy, sxy = s.copy(), s.copy(), np.zeros(n)
    if ke_in_stress:  # what compute stress/atom NULL writes: S = -(m v v + W)
        sxx, syy, sxy = sxx - vx * vx, syy - vy * vy, sxy - vx * vy
    # one free-falling grain below the lattice (outside the grids): no contacts, so zero virial; it lets the
    # reader recognise whether the dumped stress carries the kinetic term
    x, y, vx, vy, om = np.r_[x, 5.25], np.r_[y, -0.5], np.r_[vx, 0.0], np.r_[vy, -3.0], np.r_[om, 0.0]
    sxx, syy, sxy = np.r_[sxx, 0.0], np.r_[syy, 0.0], np.r_[sxy, 0.0]
    if ke_in_stress:
        sxx[-1], syy[-1] = -vx[-1] ** 2, -vy[-1] ** 2
    n += 1
    cols = {"id": np.arange(1, n + 1), "type": np.ones(n), "mol": np.arange(1, n + 1), "x": x, "y": y,
            "z": np.zeros(n), "vx": vx, "vy": vy, "vz": np.zeros(n), "omegaz": om,
            "c_sa[1]": sxx, "c_sa[2]": syy, "c_sa[4]": sxy, "fx": np.zeros(n), "fy": np.zeros(n)}
    if walls:
        wy = np.arange(L) * A + 0.5 * A
        nw = wy.size
        add = {"id": np.arange(n + 1, n + 2 * nw + 1), "type": np.full(2 * nw, 2.0), "mol": np.zeros(2 * nw),
               "x": np.r_[np.full(nw, -0.5), np.full(nw, L * A + 0.5)], "y": np.r_[wy, wy],
               "fx": np.r_[-p_hydro(wy) * A, p_hydro(wy) * A]}
        for k in cols:
            cols[k] = np.r_[cols[k], add.get(k, np.zeros(2 * nw))]
    frames = [{"step": 1000 * k, "box": ((-1.0, L * A + 1.0), (-1.0, L * A + 2.0), (-0.5, 0.5)), "atoms": cols}
              for k in range(n_frames)]
    write_dump(path, frames)
    return path


def test_known_kinetic_energy_density_and_velocity(tmp_path):
    tr = GrainTrajectory(make_dump(tmp_path / "d"), stress_kinetic="excluded")
    fm = FieldMaps(tr, Grid.regular(0, L * A, 0, L * A, 2 * A), inertia=INERTIA, disk_diameter=1.0).run()
    assert fm.number_density.shape == (L // 2, L // 2)
    np.testing.assert_allclose(fm.number_density, 1.0 / A**2, rtol=1e-12)
    np.testing.assert_allclose(fm.packing_fraction, np.pi / 4, rtol=1e-12)
    left = fm.x_centres < L * A / 2
    np.testing.assert_allclose(fm.ke_trans[left], 0.5 * V_LEFT @ V_LEFT, rtol=F32_RTOL)
    np.testing.assert_allclose(fm.ke_trans[~left], 0.5 * DELTA**2, rtol=F32_RTOL)
    np.testing.assert_allclose(fm.ke_rot[left], 0.5 * INERTIA * OMEGA**2, rtol=F32_RTOL)
    np.testing.assert_allclose(fm.ke_rot[~left], 0.0, atol=1e-12)
    np.testing.assert_allclose(fm.velocity[left], np.broadcast_to(V_LEFT, (left.sum(), L // 2, 2)), rtol=F32_RTOL)
    np.testing.assert_allclose(fm.velocity[~left], 0.0, atol=1e-6)
    # kinetic pressure: uniform flow contributes nothing; fluctuations +-DELTA give n m DELTA^2 / 2 (2D)
    np.testing.assert_allclose(fm.pressure_kinetic[left], 0.0, atol=1e-5)
    np.testing.assert_allclose(fm.pressure_kinetic[~left], 0.5 * DELTA**2 / A**2, rtol=F32_RTOL)
    # read-only bin geometry
    with pytest.raises(ValueError):
        fm.x_edges[0] = 3.0
    with pytest.raises(AttributeError):
        fm.number_density = 0


@pytest.mark.parametrize("ke_in_stress", [False, True])
def test_hydrostatic_pressure_field_binning(tmp_path, ke_in_stress):
    """Linear profile: the bin average over a symmetric lattice equals the value at the bin centre.

    With the kinetic term in the dumped stress (compute stress/atom NULL), the reader must detect and
    remove it: the virial field is then the same.
    """
    tr = GrainTrajectory(make_dump(tmp_path / "d", ke_in_stress=ke_in_stress))
    fm = FieldMaps(tr, Grid.regular(0, L * A, 0, L * A, 2 * A)).run()
    assert tr.stress_kinetic == ("included" if ke_in_stress else "excluded")
    want = np.broadcast_to(p_hydro(fm.y_centres), fm.pressure_virial.shape)
    np.testing.assert_allclose(fm.pressure_virial, want, rtol=F32_RTOL)
    chk = fm.virial_check()
    assert chk["rel_error"] < 1e-12
    # independent: global virial sum over grains = sum_i P(y_i) A^2
    x, y = lattice()
    assert chk["direct"] == pytest.approx(np.sum(p_hydro(y)) * A * A, rel=1e-6)


def test_gaussian_kernel_profile_and_area_integral(tmp_path):
    """Gaussian smoothing (w = A) reproduces a linear field in the interior; its integral is the global virial."""
    w = 1.0 * A
    tr = GrainTrajectory(make_dump(tmp_path / "d"), stress_kinetic="excluded")
    grid = Grid.regular(-5 * w, L * A + 5 * w, -5 * w, L * A + 5 * w, 0.25 * A)
    fm = FieldMaps(tr, grid, method="gaussian", width=w).run()
    inner_x = (fm.x_centres > 3.5 * w) & (fm.x_centres < L * A - 3.5 * w)
    inner_y = (fm.y_centres > 3.5 * w) & (fm.y_centres < L * A - 3.5 * w)
    pv = fm.pressure_virial[np.ix_(inner_x, inner_y)]
    # interior error: lattice aliasing ~ exp(-2 pi^2 w^2 / A^2) ~ 3e-9 plus edge tails erfc(3.5/sqrt 2) ~ 5e-4
    np.testing.assert_allclose(pv, np.broadcast_to(p_hydro(fm.y_centres[inner_y]), pv.shape), rtol=2e-3)
    np.testing.assert_allclose(fm.number_density[np.ix_(inner_x, inner_y)], 1.0, rtol=2e-3)
    # 5 w margin: the Gaussian mass outside the grid is < 1e-6 of the total
    assert fm.virial_check()["rel_error"] < 1e-5
    # a grid that misses the top two rows of grains fails the check
    short = FieldMaps(tr, Grid.regular(-5 * w, L * A + 5 * w, -5 * w, L * A - 2 * A, 0.25 * A),
                      method="gaussian", width=w).run()
    assert short.virial_check()["rel_error"] > 0.02


def test_pressure_depth_profile_virial_and_walls(tmp_path):
    tr = GrainTrajectory(make_dump(tmp_path / "d", walls=True), grain_types=[1], stress_kinetic="excluded")
    geo = RunGeometry("disk", 1.0, 0.0, 4.0, 6.0, 0.0, L * A)
    pp = PressureProfile(tr, geo, dy=A, wall_types=[2], y_lo=0.0, y_hi=L * A).run()
    r = pp.results
    np.testing.assert_allclose(r.p_virial, p_hydro(r.y), rtol=F32_RTOL)
    # per strip (one row): L/2 grains at V_LEFT, L/2 at (+-DELTA, 0); kinetic part about the strip's mean
    # velocity: (sum m v^2 - |sum m v|^2 / M) / 2 / (W dy)
    h = L / 2
    sum_v2 = h * V_LEFT @ V_LEFT + h * DELTA**2
    p2 = (h * V_LEFT) @ (h * V_LEFT) / L
    np.testing.assert_allclose(r.p_kinetic, 0.5 * (sum_v2 - p2) / (L * A * A), rtol=F32_RTOL)
    np.testing.assert_allclose(r.p_wall, p_hydro(r.y), rtol=F32_RTOL)
    assert r.y_surface == pytest.approx((L - 0.5) * A, abs=1e-5)
    np.testing.assert_allclose(r.depth, r.y_surface - r.y)


def test_fields_need_stress_for_pressure(tmp_path):
    x, y = lattice()
    n = x.size
    p = tmp_path / "nostress"
    write_dump(p, [{"step": 0, "box": ((0, 10), (0, 10), (-0.5, 0.5)),
                    "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n), "x": x, "y": y, "z": np.zeros(n),
                              "vx": np.zeros(n), "vy": np.zeros(n), "vz": np.zeros(n)}}])
    fm = FieldMaps(GrainTrajectory(p), Grid.regular(0, 10, 0, 10, 2.0)).run()
    with pytest.raises(AttributeError, match="stress"):
        fm.pressure
    with pytest.raises(AttributeError, match="inertia"):
        fm.ke_rot


def test_packing_fraction_counts_the_disks_of_rigid_grains(tmp_path):
    """Triangles (4 disks per molecule): packing = disks per area x pi r_c^2 / 4."""
    rc = 1.0
    cx, cy = np.meshgrid(np.arange(4) * 4.0 + 2.0, np.arange(4) * 4.0 + 2.0, indexing="ij")
    off = np.array([[0.0, 0.92], [-0.8, -0.46], [0.8, -0.46], [0.0, 0.0]])
    x = (cx.ravel()[:, None] + off[:, 0]).ravel()
    y = (cy.ravel()[:, None] + off[:, 1]).ravel()
    n = x.size
    write_dump(tmp_path / "t", [{"step": 0, "box": ((0, 16), (0, 16), (-0.5, 0.5)),
                                 "atoms": {"id": np.arange(1, n + 1), "type": np.ones(n),
                                           "mol": np.repeat(np.arange(1, 17), 4), "x": x, "y": y, "z": np.zeros(n),
                                           "vx": np.zeros(n), "vy": np.zeros(n), "vz": np.zeros(n)}}])
    fm = FieldMaps(GrainTrajectory(tmp_path / "t", grouping="mol"), Grid.regular(0, 16, 0, 16, 4.0),
                   disk_diameter=rc).run()
    np.testing.assert_allclose(fm.number_density, 1 / 16.0, rtol=1e-12)
    np.testing.assert_allclose(fm.packing_fraction, 4 * np.pi * rc**2 / 4 / 16.0, rtol=1e-12)


def test_side_wall_pressure_is_force_per_wall_length_whatever_the_strip(tmp_path):
    """Wall disks 0.9 apart, each pushed by P0 x 0.9 (a uniform pressure P0 on the wall), strips of 1:
    a strip holds one or two disks, yet the side-wall pressure is P0 in every strip (sum |f_x| / dy
    would give 0.9 P0 or 1.8 P0: the aliasing of the strip height against the disk spacing)."""
    p0, s = 5.0, 0.9
    x, y = lattice()
    n = x.size
    wy = np.arange(0.2, L * A, s)
    nw = wy.size
    cols = {"id": np.arange(1, n + 2 * nw + 1), "type": np.r_[np.ones(n), np.full(2 * nw, 2.0)],
            "x": np.r_[x, np.full(nw, -0.5), np.full(nw, L * A + 0.5)], "y": np.r_[y, wy, wy],
            "z": np.zeros(n + 2 * nw), "vx": np.zeros(n + 2 * nw), "vy": np.zeros(n + 2 * nw),
            "vz": np.zeros(n + 2 * nw), "fx": np.r_[np.zeros(n), np.full(nw, -p0 * s), np.full(nw, p0 * s)],
            "c_sa[1]": np.r_[np.full(n, -1.0), np.zeros(2 * nw)], "c_sa[2]": np.r_[np.full(n, -1.0), np.zeros(2 * nw)],
            "c_sa[4]": np.zeros(n + 2 * nw)}
    write_dump(tmp_path / "w", [{"step": 0, "box": ((-1.0, L * A + 1.0), (-1.0, L * A + 2.0), (-0.5, 0.5)),
                                 "atoms": cols}])
    tr = GrainTrajectory(tmp_path / "w", grain_types=[1], stress_kinetic="excluded")
    geo = RunGeometry("disk", 1.0, 0.0, 4.0, 6.0, 0.0, L * A)
    r = PressureProfile(tr, geo, dy=1.0, wall_types=[2], y_lo=0.0, y_hi=L * A).run().results
    counts = np.histogram(wy, np.arange(0.0, L * A + 0.5, 1.0))[0]
    assert set(counts) == {1, 2}                      # the case that aliased
    np.testing.assert_allclose(r.p_wall, p0, rtol=1e-6)
    np.testing.assert_allclose(r.f_wall_left, counts * p0 * s, rtol=1e-6)
    assert r.wall_spacing == pytest.approx((s, s), rel=1e-6)
