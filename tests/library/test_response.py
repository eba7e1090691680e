"""Response vectors G, depth profiles, light-cone angles and the noise function."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic import ContactNetwork, contact_matrix
from isostatic.observables.light_cone import light_cone_angle
from isostatic.observables.noise import noise_function
from isostatic.observables.response import average_profiles, depth_profile, response_vectors
from networks import dense_forces, three_bead_network

S = 1.0 / np.sqrt(2.0)
SQ3 = np.sqrt(3.0)


# ---------------------------------------------------------------------------- networks
def diagonal_lattice(width: int, height: int, *, noise: float = 0.0, seed: int = 0):
    """Square lattice rotated by 45 degrees, periodic in x, bond length 1, radii 1/2.

    Row 0 is a fixed floor; rows 1..height are free; every free bead bonds to the two beads of
    the row below it, so M is square (2 W H rows and columns). ``noise`` displaces every bead by
    a normal deviate of that width (in mean diameters) in x and y.
    """
    rows = height + 1
    pos = np.zeros((rows * width, 2))
    for r in range(rows):
        for c in range(width):
            pos[r * width + c] = (2 * S * c + S * (r % 2), S * r)
    if noise:
        pos += noise * np.random.default_rng(seed).normal(size=pos.shape)
    contacts = []
    for r in range(1, rows):
        for c in range(width):
            below = (c, c + 1) if r % 2 else (c - 1, c)
            for cb in below:
                contacts.append((r * width + c, (r - 1) * width + cb % width))
    fixed = np.zeros(rows * width, bool)
    fixed[:width] = True
    return ContactNetwork(
        pos,
        np.full(rows * width, 0.5),
        np.array(contacts),
        box=(2 * S * width, S * rows + 2.0),
        periodic=(True, False),
        fixed=fixed,
    )


def point_force(network: ContactNetwork, bead: int, force) -> np.ndarray:
    a = np.zeros((network.n_beads, 2))
    a[bead] = force
    return a


# ---------------------------------------------------------------------------- response vectors
def test_three_bead_example_matches_paper():
    net = three_bead_network()
    m_paper = 0.5 * np.array(
        [
            [-1, 1, 0, 0, 0, 0],
            [-SQ3, -SQ3, 0, 0, 0, 0],
            [1, 0, 2, -1, 0, 0],
            [SQ3, 0, 0, -SQ3, -2, 0],
            [0, -1, -2, 0, 0, np.sqrt(2)],
            [0, SQ3, 0, 0, 0, -np.sqrt(2)],
        ]
    )
    np.testing.assert_allclose(contact_matrix(net).toarray(), m_paper, atol=1e-15)
    f = dense_forces(net, point_force(net, 0, (0.0, -1.0)))
    f_paper = [1 / SQ3, 1 / SQ3, (3 - SQ3) / 6, 1, (1 - SQ3) / 2, S]
    np.testing.assert_allclose(f, f_paper, atol=1e-14)
    G, loc = response_vectors(net, f, (0.0, -1.0))
    np.testing.assert_allclose(G[0], [-0.25, -SQ3 / 4], atol=1e-14)
    np.testing.assert_allclose(loc[0] - net.positions[0], [-0.25, -SQ3 / 4], atol=1e-14)
    # Every contact by the formula with hand-written normals.
    normals = np.array(
        [[-0.5, -SQ3 / 2], [0.5, -SQ3 / 2], [1, 0], [-0.5, -SQ3 / 2], [0, -1], [S, -S]]
    )
    expected = np.array(f_paper)[:, None] * normals * (normals @ [0.0, -1.0])[:, None]
    np.testing.assert_allclose(G, expected, atol=1e-14)


def test_response_independent_of_contact_orientation_and_force_scale():
    net = three_bead_network()
    f = dense_forces(net, point_force(net, 0, (0.3, -1.0)))
    G, loc = response_vectors(net, f, (0.3, -1.0))
    flipped = net.replace(contacts=net.contacts[:, ::-1].copy())
    f2 = dense_forces(flipped, point_force(flipped, 0, (0.3, -1.0)))
    np.testing.assert_allclose(f2, f, atol=1e-13)
    G2, loc2 = response_vectors(flipped, f2, (0.3, -1.0))
    np.testing.assert_allclose(G2, G, atol=1e-13)
    np.testing.assert_allclose(loc2, loc, atol=1e-14)
    # G is per unit applied force: scaling the load leaves it unchanged.
    G3, _ = response_vectors(net, 7.0 * f, (2.1, -7.0))
    np.testing.assert_allclose(G3, G, atol=1e-13)


def test_response_vectors_stacked_and_lengths_in_mean_diameters():
    net = three_bead_network()
    loads = np.stack([point_force(net, 0, (0, -1)), point_force(net, 1, (1, 0))])
    f = dense_forces(net, loads)
    G, _ = response_vectors(net, f, np.array([[0, -1], [1, 0]]))
    assert G.shape == (2, 6, 2)
    np.testing.assert_allclose(G[1], response_vectors(net, f[1], (1, 0))[0], atol=1e-15)
    # Doubling every length (mean diameter 2) leaves G, in mean diameters, unchanged.
    big = net.replace(positions=2 * net.positions, radii=2 * net.radii)
    np.testing.assert_allclose(response_vectors(big, f[0], (0, -1))[0], G[0], atol=1e-14)


@pytest.mark.parametrize(
    ("forces", "net_force"),
    [(np.zeros(5), (0, -1)), (np.zeros(6), (0, 0)), (np.zeros(6), (0, 1, 2))],
)
def test_response_vectors_rejects_bad_input(forces, net_force):
    with pytest.raises(ValueError, match=r"forces|net_force"):
        response_vectors(three_bead_network(), forces, net_force)


# ---------------------------------------------------------------------------- exact lattice
def test_diagonal_lattice_point_force_travels_on_two_rays():
    width, height = 8, 5
    net = diagonal_lattice(width, height)
    m = contact_matrix(net).toarray()
    assert m.shape == (2 * width * height, 2 * width * height)
    assert np.linalg.matrix_rank(m) == m.shape[0]
    top = height * width + 3
    f = dense_forces(net, point_force(net, top, (0.0, -1.0)))
    origin = net.positions[top]
    rel = net.contact_points() - origin
    rel[:, 0] -= net.box[0] * np.round(rel[:, 0] / net.box[0])
    on_ray = np.isclose(np.abs(rel[:, 0]), -rel[:, 1], atol=1e-9)
    assert on_ray.sum() == 2 * height
    assert np.max(np.abs(f[~on_ray])) < 1e-12
    np.testing.assert_allclose(f[on_ray], S, atol=1e-12)

    G, loc = response_vectors(net, f, (0.0, -1.0))
    for k in range(height):
        depth = (k + 0.5) * S
        prof = depth_profile(net, G, loc, origin, depth, bin_width=S, strip_height=S)
        assert prof.profile.shape == (2 * width, 2)
        np.testing.assert_allclose(prof.bin_width, S)
        peak = np.flatnonzero(np.abs(prof.profile[:, 1]) > 1e-12)
        np.testing.assert_allclose(np.sort(prof.bin_centres[peak]), [-depth, depth], atol=1e-12)
        np.testing.assert_allclose(prof.profile[peak, 1], -1 / np.sqrt(2), atol=1e-12)
        np.testing.assert_allclose(prof.integral, [0.0, -1.0], atol=1e-12)

    # Translating the forcing point along the top row gives identical profiles: phi = 45 deg.
    profiles = []
    depth = 3.5 * S
    for c in range(width):
        bead = height * width + c
        fc = dense_forces(net, point_force(net, bead, (0.0, -1.0)))
        Gc, _ = response_vectors(net, fc, (0.0, -1.0))
        profiles.append(
            depth_profile(net, Gc, loc, net.positions[bead], depth, bin_width=S, strip_height=S)
        )
    cone = light_cone_angle(profiles, profiles[0].bin_centres, depth, seed=1, n_bootstrap=20)
    assert cone.status == "two_peaks"
    np.testing.assert_allclose([cone.phi, cone.phi_left, cone.phi_right], 45.0, atol=1e-9)
    assert cone.bootstrap_std < 1e-9
    np.testing.assert_allclose(cone.phi_error, cone.resolution)


# ---------------------------------------------------------------------------- depth profiles
@pytest.mark.parametrize("direction", [(0.0, -1.0), (np.sin(0.4), -np.cos(0.4))])
def test_full_width_profile_integral_is_transmitted_force(direction):
    net = diagonal_lattice(10, 8, noise=0.05, seed=3)
    bead = 8 * 10 + 4
    f = dense_forces(net, point_force(net, bead, direction))
    G, loc = response_vectors(net, f, direction)
    origin = net.positions[bead]
    # Exact identity with segment weighting, at any depth between the forcing point and floor.
    for depth, height in [(2.0, 1.0), (3.1, 2.5), (4.0, 0.3)]:
        prof = depth_profile(
            net, G, loc, origin, depth, bin_width=0.5, strip_height=height, weighting="segment"
        )
        np.testing.assert_allclose(prof.integral[1], -1.0, atol=1e-10)
    # The paper's contact-point binning estimates it (error from segments cut by the strip edges).
    prof = depth_profile(net, G, loc, origin, 2.75, bin_width=0.5, strip_height=3.5)
    assert abs(prof.integral[1] + 1.0) < 0.15
    # Stacked G gives the same profiles.
    prof2 = depth_profile(net, np.stack([G, 2 * G]), loc, origin, 2.0, weighting="segment")
    np.testing.assert_allclose(prof2.profile[1], 2 * prof2.profile[0], atol=1e-14)


def test_depth_profile_bins_and_wrap():
    # Two contacts by hand, periodic in x (box 10): one point just across the edge.
    pos = np.array([[9.8, 0.0], [0.8, 0.0], [2.0, 0.0], [3.0, 0.0]])
    net = ContactNetwork(
        pos, np.full(4, 0.5), [[0, 1], [2, 3]], box=(10.0, 5.0), periodic=(True, False)
    )
    G = np.array([[1.0, 2.0], [3.0, 4.0]])
    loc = net.contact_points()  # (10.3, 0) and (2.5, 0)
    prof = depth_profile(net, G, loc, (0.0, 1.0), 1.0, bin_width=1.0, strip_height=0.5)
    assert prof.bin_centres.size == 10
    # 10.3 wraps to 0.3 relative to the origin; 2.5 falls in [2, 3).
    k03 = np.flatnonzero((prof.bin_edges[:-1] <= 0.3) & (prof.bin_edges[1:] > 0.3))[0]
    k25 = np.flatnonzero((prof.bin_edges[:-1] <= 2.5) & (prof.bin_edges[1:] > 2.5))[0]
    np.testing.assert_allclose(prof.profile[k03], G[0] / 0.5)
    np.testing.assert_allclose(prof.profile[k25], G[1] / 0.5)
    assert prof.counts.sum() == 2
    # A strip that misses the contacts gives zeros.
    empty = depth_profile(net, G, loc, (0.0, 3.0), 1.0, strip_height=0.5)
    assert not empty.profile.any()
    with pytest.raises(ValueError, match="strip_height"):
        depth_profile(net, G, loc, (0.0, 1.0), 1.0, strip_height=0.0)
    with pytest.raises(ValueError, match="weighting"):
        depth_profile(net, G, loc, (0.0, 1.0), 1.0, weighting="area")


def test_average_profiles():
    rng = np.random.default_rng(0)
    arr = rng.normal(size=(50, 7, 2))
    mean, sem = average_profiles(arr)
    np.testing.assert_allclose(mean, arr.mean(0))
    np.testing.assert_allclose(sem, arr.std(0, ddof=1) / np.sqrt(50))
    with pytest.raises(ValueError, match="at least 2"):
        average_profiles(arr[:1])


# ---------------------------------------------------------------------------- light cone
def _two_peak_profiles(rng, x, depth, phi_deg, r, noise, sign=1.0):
    x0 = depth * np.tan(np.radians(phi_deg))
    base = np.exp(-0.5 * ((x - x0) / 0.8) ** 2) + np.exp(-0.5 * ((x + x0) / 0.8) ** 2)
    return sign * (base + noise * rng.normal(size=(r, x.size)))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_light_cone_angle_recovers_synthetic_peaks(sign):
    rng = np.random.default_rng(4)
    x = np.arange(-12, 12.01, 0.5)
    depth = 5.0
    profs = _two_peak_profiles(rng, x, depth, 30.0, 300, 0.5, sign)
    cone = light_cone_angle(profs, x, depth, seed=2, n_bootstrap=100)
    assert cone.status == "two_peaks"
    # Fixed tolerance from the noise level, not from the reported error: the mean profile has
    # noise sigma_m = 0.5 / sqrt(300) per bin. The vertex of the three-point parabola,
    # x_k + h (y0 - y2) / (2 (y0 - 2 y1 + y2)), has gradient (-2.06, 1.21, 0.84) / bin in
    # (y0, y1, y2) for these peaks (std 0.8, 0.21 bins off the grid), so each peak moves by
    # h sigma_m |grad| = 0.037, the mean of two by 0.026, phi by cos^2(30) / 5 x 0.026 rad
    # = 0.22 deg (1 sigma; 0.24 deg measured over 200 such ensembles). The noise-free parabola
    # is biased by 0.07 deg. 0.07 + 5 x 0.22 < 1.2.
    assert abs(cone.phi - 30.0) < 1.2
    # The reported error is the bootstrap spread (~0.22 deg by the same estimate) combined with
    # the bin resolution 0.5 cos^2(30) / (sqrt12 5) rad = 1.24 deg.
    resolution = math.degrees(0.5 * math.cos(math.radians(30.0)) ** 2 / (math.sqrt(12) * 5.0))
    assert cone.resolution == pytest.approx(resolution, rel=0.02)
    assert 0.11 < cone.bootstrap_std < 0.44
    # Same seed, same answer.
    again = light_cone_angle(profs, x, depth, seed=2, n_bootstrap=100)
    assert again == cone
    # The (R, nbins, 2) form uses G_y by default.
    stacked = np.stack([np.zeros_like(profs), profs], axis=-1)
    assert light_cone_angle(stacked, x, depth, seed=2, n_bootstrap=100) == cone


def test_light_cone_angle_central_window_skips_a_central_peak():
    # Side cones at 45 deg plus a stronger central peak (as in the paper's kagome lattice (c)).
    rng = np.random.default_rng(3)
    x = np.arange(-10, 10.01, 0.25)
    depth = 4.0
    base = 2.0 * np.exp(-0.5 * (x / 0.4) ** 2)
    base += np.exp(-0.5 * ((x - depth) / 0.6) ** 2) + np.exp(-0.5 * ((x + depth) / 0.6) ** 2)
    profs = base + 0.2 * rng.normal(size=(200, x.size))
    cone = light_cone_angle(profs, x, depth, seed=1, n_bootstrap=50, central_window=0.4)
    assert cone.status == "two_peaks"
    # Peaks on bin centres (no parabola bias), noise 0.2 / sqrt(200) per bin of the mean,
    # curvature |c| = 0.166: each peak moves by 0.015, their mean by 0.011, phi by
    # cos^2(45) / 4 x 0.011 rad = 0.08 deg (1 sigma); 5 sigma < 0.4 deg.
    assert abs(cone.phi - 45.0) < 0.4
    single = light_cone_angle(profs, x, depth, seed=1, n_bootstrap=0)
    assert single.status == "single_peak" and single.phi < 3.0


def test_light_cone_angle_flags_single_peak():
    rng = np.random.default_rng(5)
    x = np.arange(-10, 10.01, 0.5)
    profs = np.exp(-0.5 * (x / 1.5) ** 2) + 0.05 * rng.normal(size=(100, x.size))
    cone = light_cone_angle(profs, x, 5.0, seed=0, n_bootstrap=50)
    assert cone.status == "single_peak"
    assert cone.phi < 6.0
    assert np.isnan(cone.x_left) and np.isnan(cone.phi_right)
    with pytest.raises(ValueError, match="depth"):
        light_cone_angle(profs, x, -1.0)


# ---------------------------------------------------------------------------- noise function
def _fit_exponent(result):
    return np.polyfit(np.log(result.n_realisations), np.log(result.mean), 1)[0]


def test_noise_function_gaussian_noise_scales_as_inverse_sqrt():
    rng = np.random.default_rng(6)
    x = np.linspace(-10, 10, 40)
    base = 0.5 + np.exp(-0.5 * ((x - 4) / 1.0) ** 2) + np.exp(-0.5 * ((x + 4) / 1.0) ** 2)
    sigma = 0.5
    profs = base + sigma * rng.normal(size=(2048, x.size))
    sizes = [8, 16, 32, 64, 128, 256, 512, 1024]
    res = noise_function(profs, sizes, n_splits=25, seed=7)
    assert res.values.shape == (len(sizes), 25)
    assert abs(_fit_exponent(res) + 0.5) < 0.1
    # Small-noise closed form: c = sum E|e1 - e2| / sum 2 G0 with E|e| = sigma sqrt(2/N) sqrt(2/pi).
    expected = x.size * sigma * np.sqrt(2 / 512) * np.sqrt(2 / np.pi) / (2 * base.sum())
    assert abs(res.mean[sizes.index(512)] / expected - 1) < 0.1
    assert np.all(res.std > 0)


def test_noise_function_heavy_tailed_noise_does_not_average():
    rng = np.random.default_rng(8)
    x = np.linspace(-10, 10, 40)
    base = 0.5 + np.exp(-0.5 * ((x - 4) / 1.0) ** 2)
    profs = base + 0.5 * rng.standard_cauchy(size=(2048, x.size))
    res = noise_function(profs, [8, 16, 32, 64, 128, 256, 512, 1024], seed=9)
    assert _fit_exponent(res) > -0.2


def test_noise_function_validates_sizes():
    profs = np.ones((10, 5))
    with pytest.raises(ValueError, match="n_realisations"):
        noise_function(profs, [6])
    with pytest.raises(ValueError, match="n_splits"):
        noise_function(profs, [2], n_splits=0)
