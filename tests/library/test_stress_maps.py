"""Stress maps, loads and peak tests of the null-stress experiments (observables.stress_maps).

Checks against closed forms (force balance across a line, the uniform-load stresses, chi^2 of
two values) and against independent computations (a per-realisation loop of
coarse_grained_stress, pack_responses for a downward force).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.stats import chi2 as chi2_dist

from isostatic.errors import InvalidArgumentError
from isostatic.floors.cuts import floor_cut, hard_ceiling, top_surface_beads
from isostatic.forcing import ResponseSettings, forcing_candidates
from isostatic.mechanics.solvers import ForceSolver, solve_forces
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.observables.stress import coarse_grained_stress
from isostatic.observables.stress_maps import (
    angle_profiles,
    constant_chi2,
    force_direction,
    mid_height_beads,
    pack_walls,
    point_loads,
    realisation_forces,
    relative_grid,
    relative_stress_sum,
    side_peaks,
    smooth_profile,
    uniform_bulk_stress,
    uniform_top_load,
)
from isostatic.packs.sequential import sequential


@pytest.fixture(scope="module")
def pack():
    return sequential(200, 14.0, 1.4, seed=3, floor="drawn", placement="anywhere")


def test_force_direction_is_a_unit_vector_from_minus_y_toward_plus_x():
    np.testing.assert_allclose(force_direction(0.0), [0.0, -1.0], atol=1e-15)
    np.testing.assert_allclose(force_direction(90.0), [1.0, 0.0], atol=1e-15)
    d = force_direction(30.0)
    np.testing.assert_allclose(d, [0.5, -math.sqrt(3) / 2], atol=1e-15)
    with pytest.raises(InvalidArgumentError):
        force_direction(float("nan"))


def test_point_loads_put_one_unit_force_on_each_bead(pack):
    beads = np.flatnonzero(~pack.fixed)[:3]
    loads = point_loads(pack, beads, 45.0)
    assert loads.shape == (3, pack.n_beads, 2)
    np.testing.assert_allclose(loads.sum(axis=1), np.tile(force_direction(45.0), (3, 1)))
    with pytest.raises(InvalidArgumentError, match="fixed"):
        point_loads(pack, np.flatnonzero(pack.fixed)[:1])


def test_walls_of_sequential_floor_cut_and_ceiling(pack):
    floor, top = pack_walls(pack)
    y = pack.positions[:, 1]
    assert floor < 1.5 and abs(top - y[top_surface_beads(pack)].mean()) < 1e-12
    ceiling = hard_ceiling(pack)
    assert pack_walls(ceiling) == pytest.approx((floor, top))
    band = mid_height_beads(ceiling, 1.0)
    assert band.size > 0 and np.all(np.abs(y[band] - 0.5 * (floor + top)) <= 1.0)
    assert not np.any(ceiling.fixed[band])


def test_walls_of_a_floor_cut_with_ceiling_are_one_period_apart(small_jammed_pack):
    net = hard_ceiling(floor_cut(small_jammed_pack, 0.0))
    floor, ceiling = pack_walls(net)
    assert ceiling - floor == pytest.approx(net.box[1])
    assert abs(floor) < 0.5


def test_relative_grid_is_centred_with_the_requested_spacing():
    xs, ys, pts = relative_grid((-5.0, 5.0), (-3.0, 3.0), 0.5)
    assert xs.size == 20 and ys.size == 12
    np.testing.assert_allclose(np.diff(xs), 0.5)
    assert xs.mean() == pytest.approx(0.0, abs=1e-12) and ys.mean() == pytest.approx(0.0, abs=1e-12)
    np.testing.assert_allclose(pts.reshape(ys.size, xs.size, 2)[3, 7], [xs[7], ys[3]])


def test_relative_stress_sum_equals_a_loop_over_realisations(pack):
    beads = forcing_candidates(pack, ResponseSettings(depth=3.0))[:5]
    rf = realisation_forces(pack, beads)
    assert rf.beads.size == 5 and not rf.failures
    _, _, pts = relative_grid((-7.0, 7.0), (-8.0, 1.0), 1.0)
    walls = pack_walls(pack)
    got = relative_stress_sum(pack, rf.forces, rf.origins, pts, 1.5, walls=walls, block=2)
    total = np.zeros((pts.shape[0], 2, 2))
    count = np.zeros(pts.shape[0], dtype=int)
    for f, o in zip(rf.forces, rf.origins, strict=True):
        absolute = o + pts
        inside = (absolute[:, 1] >= walls[0]) & (absolute[:, 1] <= walls[1])
        total[inside] += coarse_grained_stress(pack, f, absolute, 1.5)[inside]
        count += inside
    np.testing.assert_array_equal(got.count, count)
    np.testing.assert_allclose(got.total, total, rtol=1e-12, atol=1e-14)


def test_averaged_sigma_yy_integrates_to_the_unit_load_below_the_source(pack):
    """Force balance: the x-integral of sigma_yy across any line between source and floor is 1
    (compression positive, unit downward force); a disk average keeps it when the disk fits."""
    b = forcing_candidates(pack, ResponseSettings(depth=5.0))[:1]
    rf = realisation_forces(pack, b)
    h = 0.05
    width = pack.box[0]
    xs = -0.5 * width + h * (np.arange(round(width / h)) + 0.5)
    pts = np.column_stack([xs, np.full_like(xs, -4.0)])
    s = relative_stress_sum(pack, rf.forces, rf.origins, pts, 1.0)
    assert np.all(s.count == 1)
    integral = s.mean[:, 1, 1].sum() * h
    assert integral == pytest.approx(1.0, abs=2e-3)
    # Above the source of a free-top pack nothing is carried.
    pts_up = np.column_stack([xs, np.full_like(xs, 2.5)])
    up = relative_stress_sum(pack, rf.forces, rf.origins, pts_up, 0.5, walls=(-1e9, 1e9))
    assert np.abs(up.mean[:, 1, 1]).sum() * h < 0.05


def test_realisation_forces_balance_the_load(pack):
    beads = np.flatnonzero(~pack.fixed)[-4:]
    rf = realisation_forces(pack, beads, 30.0)
    ref = solve_forces(pack, point_loads(pack, rf.beads, 30.0)).forces
    np.testing.assert_allclose(rf.forces, ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(rf.cluster_beads, 1)


def test_uniform_load_gives_the_closed_form_bulk_stress(pack):
    """Uniform top load F: sigma_yy = F_y / W and sigma_xy = F_x / W exactly (equilibrium),
    i.e. sigma_xy / sigma_yy = -tan(theta) in the compression-positive convention."""
    solver = ForceSolver(pack)
    for angle in (0.0, 20.0, 50.0):
        load, beads = uniform_top_load(pack, angle)
        assert beads.size > 5
        np.testing.assert_allclose(load.sum(axis=0), force_direction(angle), atol=1e-14)
        f = solver.solve(load).forces
        sigma = uniform_bulk_stress(pack, f, margin=2.0)
        t = math.radians(angle)
        assert sigma[1, 1] == pytest.approx(math.cos(t) / pack.box[0], rel=1e-9)
        assert sigma[0, 1] == pytest.approx(-math.sin(t) / pack.box[0], abs=1e-12)
    with pytest.raises(InvalidArgumentError, match="no bulk"):
        uniform_bulk_stress(pack, f, margin=100.0)


def test_angle_profiles_at_zero_match_pack_responses(pack):
    settings = ResponseSettings(depth=4.0, bin_width=0.5)
    beads = forcing_candidates(pack, settings)[:4]
    x_range = common_x_range([pack], 0.5)
    prof = angle_profiles(
        pack, beads, [0.0, 40.0], depth=4.0, bin_width=0.5, strip_height=1.0, x_range=x_range
    )
    ref = pack_responses(pack, beads, settings, x_range)
    assert prof.shape == (2, 4, ref.profiles.shape[1], 2)
    np.testing.assert_allclose(prof[0], ref.profiles, rtol=1e-10, atol=1e-12)
    assert not np.allclose(prof[1], prof[0])


def test_side_peaks_find_two_gaussian_cones():
    x = np.arange(-10.0, 10.0001, 0.5)
    prof = -(
        1.0 * np.exp(-0.5 * ((x + 4.2) / 0.8) ** 2) + 0.3 * np.exp(-0.5 * ((x - 3.9) / 0.8) ** 2)
    )
    left, right = side_peaks(prof, x)
    assert left == pytest.approx(-4.2, abs=0.05) and right == pytest.approx(3.9, abs=0.05)
    # Smoothing a symmetric peak does not move it; renormalised ends keep a constant constant.
    left_s, right_s = side_peaks(prof, x, 1.0, smoothing=1.0)
    assert left_s == pytest.approx(-4.2, abs=0.1) and right_s == pytest.approx(3.9, abs=0.1)
    np.testing.assert_allclose(smooth_profile(np.ones_like(x), x, 2.0), 1.0)


def test_constant_chi2_closed_forms():
    t = constant_chi2(np.array([0.0, 2.0]), np.eye(2))
    assert t.constant == pytest.approx(1.0)
    assert t.chi2 == pytest.approx(2.0) and t.dof == 1
    assert t.p_value == pytest.approx(chi2_dist.sf(2.0, 1))
    assert t.constant_stderr == pytest.approx(1 / math.sqrt(2))
    # Strongly correlated estimates: a common shift costs nothing, a difference a lot.
    c = np.array([[1.0, 0.99], [0.99, 1.0]])
    shifted = constant_chi2(np.array([1.0, 1.0]), c)
    split = constant_chi2(np.array([0.0, 0.3]), c)
    assert shifted.chi2 == pytest.approx(0.0, abs=1e-12)
    d = np.array([-0.15, 0.15])
    assert split.chi2 == pytest.approx(d @ np.linalg.solve(c, d), rel=1e-9)
    assert split.chi2 > 10 * split.chi2_diagonal
    with pytest.raises(InvalidArgumentError):
        constant_chi2(np.array([1.0]), np.eye(1))


def test_realisation_forces_spread_loads_on_a_pack_with_floppy_modes(small_jammed_pack):
    """A floor cut with a free top has floppy modes: the load is spread over a cluster whose
    net force is still the requested unit force (M f summed over the free beads' rows)."""
    from isostatic.mechanics.matrices import contact_matrix

    net = floor_cut(small_jammed_pack, 0.0)
    solver = ForceSolver(net)
    if solver.floppy_modes is None or solver.floppy_modes.shape[1] == 0:
        pytest.skip("this floor cut happens to have no floppy mode")
    beads = np.flatnonzero(~net.fixed)[::7][:5]
    rf = realisation_forces(net, beads, 20.0, solver=solver)
    assert rf.beads.size + len(rf.failures) == beads.size
    assert rf.beads.size > 0 and np.any(rf.cluster_beads > 1)
    bead_forces = (contact_matrix(net) @ rf.forces.T).T.reshape(rf.beads.size, -1, 2)
    np.testing.assert_allclose(
        bead_forces.sum(axis=1), np.tile(force_direction(20.0), (rf.beads.size, 1)), atol=1e-8
    )


def test_cone_height_ratio_against_a_numerical_ray_decomposition():
    from isostatic.observables.stress_maps import cone_height_ratio

    c = 0.9
    n_right, n_left = np.array([c, -1.0]), np.array([-c, -1.0])
    for angle in (0.0, 10.0, 30.0, 50.0, 70.0, -25.0):
        f = force_direction(angle)
        a_right, a_left = np.linalg.solve(np.column_stack([n_right, n_left]), f)
        sigma = {k: a * np.outer(n, n) for k, a, n in
                 (("r", a_right, n_right), ("l", a_left, n_left))}  # fmt: skip
        g = {k: (f @ sig)[1] for k, sig in sigma.items()}  # G_y = (F_hat . sigma)_y per ray
        assert cone_height_ratio(angle, c) == pytest.approx(g["l"] / g["r"], rel=1e-12)
    assert cone_height_ratio(0.0, c) == pytest.approx(1.0)
    assert cone_height_ratio(math.degrees(math.atan(c)), c) == pytest.approx(0.0, abs=1e-15)
    assert cone_height_ratio(-30.0, c) == pytest.approx(1.0 / cone_height_ratio(30.0, c))
