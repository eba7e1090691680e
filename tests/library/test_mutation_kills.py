"""Tests written to kill surviving mutants of the estimator and engine modules (issue 17).

Each test states, in its own arithmetic, the number the code must produce: bins, weights and
strip membership of hand-placed contacts, closed-form stresses and moduli, dense
recomputations. docs/mutation_testing.md lists the mutants each one kills.
"""

from __future__ import annotations

import numpy as np
import pytest

from isostatic import ContactNetwork
from isostatic.observables.response import average_profiles, depth_profile, response_vectors


# ---------------------------------------------------------------------------- response.py
def _network(
    positions, contacts, *, box=None, periodic=(False, False), radii=None, fixed=None
) -> ContactNetwork:
    positions = np.asarray(positions, dtype=np.float64)
    radii = np.full(len(positions), 0.5) if radii is None else np.asarray(radii, dtype=np.float64)
    return ContactNetwork(
        positions, radii, np.asarray(contacts), box=box, periodic=periodic, fixed=fixed
    )


def _chain_network(n_contacts: int, **kwargs) -> ContactNetwork:
    """n_contacts disjoint two-bead contacts; only the contact count matters to point weighting."""
    pos = [(3.0 * k, 0.0) for k in range(n_contacts)] + [(3.0 * k, 1.0) for k in range(n_contacts)]
    if kwargs.get("box") is not None:
        lx, ly = kwargs["box"]
        pos = [(x % lx, y % ly) for x, y in pos]
    return _network(pos, [(k, k + n_contacts) for k in range(n_contacts)], **kwargs)


# Contact points relative to the forcing point (0, 2), line 2.5 below it at y = -0.5, strip
# [-1, 0) in y (height 1, half-open), box 8 x 10 periodic in x and y, 8 bins of width 1 on
# [-4, 4): bin k holds x in [-4 + k, -3 + k).
_POINTS = np.array(
    [
        [1.2, 9.8],  # dy = 10.3 -> wrapped 0.3: in the strip, bin 5
        [-2.3, -0.9],  # dy = -0.4: in, bin 1
        [0.1, -1.0],  # dy = -0.5: on the closed lower edge, in, bin 4
        [0.4, 0.0],  # dy = +0.5: on the open upper edge, out
        [3.0, 4.5],  # far from the line, out
        [4.4, -0.2],  # x wraps to -3.6: in, bin 0 (the first bin)
    ]
)
_IN_BIN = {0: 5, 1: 1, 2: 4, 5: 0}  # contact -> bin, for the contacts in the strip


def test_point_strip_wraps_in_y_is_half_open_and_keeps_the_first_and_last_bins():
    net = _chain_network(6, box=(8.0, 10.0), periodic=(True, True))
    G = np.arange(12, dtype=np.float64).reshape(6, 2) * 0.1 + 0.05
    prof = depth_profile(net, G, _POINTS, (0.0, 2.0), 2.5, bin_width=1.0, strip_height=1.0)
    expected = np.zeros((8, 2))
    counts = np.zeros(8, dtype=int)
    for c, k in _IN_BIN.items():
        expected[k] += G[c]
        counts[k] += 1
    np.testing.assert_allclose(prof.profile, expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(prof.counts, counts)  # length 8: the last three bins are empty
    np.testing.assert_allclose(prof.bin_edges, np.arange(-4.0, 4.5, 1.0), atol=1e-15)
    # The bookkeeping the downstream light-cone code reads.
    assert prof.origin == (0.0, 2.0) and prof.depth == 2.5
    assert prof.strip_height == 1.0 and prof.weighting == "point"
    assert prof.bin_width == 1.0 and prof.requested_bin_width == 1.0
    # A taller strip divides by its height: h = 2 takes dy in [-1, 1), i.e. contact 3 as well.
    tall = depth_profile(net, G, _POINTS, (0.0, 2.0), 2.5, strip_height=2.0)
    expected_tall = expected.copy()
    expected_tall[4] += G[3]  # x = 0.4 -> bin 4
    np.testing.assert_allclose(tall.profile, expected_tall / 2.0, rtol=0, atol=1e-15)
    # Defaults: bin width 1 and strip height 1 (the paper's).
    default = depth_profile(net, G, _POINTS, (0.0, 2.0), 2.5)
    assert default.requested_bin_width == 1.0 and default.strip_height == 1.0
    np.testing.assert_allclose(default.profile, expected, rtol=0, atol=1e-15)


def test_stacked_loads_give_one_profile_per_load():
    net = _chain_network(6, box=(8.0, 10.0), periodic=(True, True))
    G = np.arange(12, dtype=np.float64).reshape(6, 2) * 0.1 + 0.05
    stacked = np.stack([G, -2.0 * G, G[:, ::-1]])  # k = 3 < n = 6
    prof = depth_profile(net, stacked, _POINTS, (0.0, 2.0), 2.5)
    assert prof.profile.shape == (3, 8, 2)
    for k in range(3):
        single = depth_profile(net, stacked[k], _POINTS, (0.0, 2.0), 2.5)
        np.testing.assert_allclose(prof.profile[k], single.profile, rtol=0, atol=1e-15)
    expected = np.zeros((8, 2))
    for c, k in _IN_BIN.items():
        expected[k] += G[c]
    np.testing.assert_allclose(prof.profile[1], -2.0 * expected, rtol=0, atol=1e-15)


def test_default_span_without_periodic_x_holds_every_strip_contact_symmetrically():
    # Strip contacts at x = -2.2, 0.4, 3.1 (origin x = 0); one far away outside the strip.
    pts = np.array([[-2.2, 0.1], [0.4, -0.3], [3.1, 0.2], [10.0, 5.0]])
    net = _chain_network(4)
    G = np.array([[1.0, -1.0], [2.0, -2.0], [3.0, -3.0], [7.0, -7.0]])
    prof = depth_profile(net, G, pts, (0.0, 1.0), 1.0, bin_width=0.5)
    # half = 3.1, m = floor(3.1 / 0.5 + 1/2) = 6: 13 bins of 0.5 on [-3.25, 3.25), one centred on 0.
    np.testing.assert_allclose(prof.bin_edges, -3.25 + 0.5 * np.arange(14), atol=1e-14)
    assert prof.bin_centres[6] == pytest.approx(0.0, abs=1e-14)
    expected = np.zeros((13, 2))
    expected[2] = G[0] / 0.5  # (-2.2 + 3.25) / 0.5 = 2.1
    expected[7] = G[1] / 0.5  # 7.3
    expected[12] = G[2] / 0.5  # 12.7
    np.testing.assert_allclose(prof.profile, expected, rtol=0, atol=1e-14)
    np.testing.assert_allclose(prof.integral, G[:3].sum(axis=0), rtol=1e-14)
    # An empty strip: one bin centred on the forcing point, nothing in it.
    empty = depth_profile(net, G, pts, (0.0, 1.0), 20.0, bin_width=0.5)
    np.testing.assert_allclose(empty.bin_edges, [-0.25, 0.25], atol=1e-15)
    np.testing.assert_array_equal(empty.counts, [0])
    np.testing.assert_array_equal(empty.profile, np.zeros((1, 2)))


def test_segment_weights_across_the_periodic_y_seam_by_hand():
    # Box 6 x 3, periodic in x and y; line at y = 0 (origin (0, 1.5), depth 1.5), strip height
    # 0.8: relative y in [-0.4, 0.4). Each weight is the fraction of the centre-to-centre
    # segment (minimum image) inside the strip, counting every periodic image of the strip.
    pos = [
        (0.5, 1.3), (1.0, 2.7),  # up 1.4 from rel. y 1.3: image at -1.7..-0.3, 0.1 / 1.4 inside
        (2.0, 1.7), (2.5, 0.3),  # down 1.4 from rel. y -1.3: image 1.7..0.3, 0.1 / 1.4 inside
        (3.0, 0.2), (3.8, 0.2),  # horizontal at 0.2: inside, weight 1
        (4.0, 1.0), (4.8, 1.0),  # horizontal at 1.0: outside, weight 0
        (5.0, 2.8), (5.3, 0.5),  # up 0.7 across the seam: -0.2..0.5, 0.6 / 0.7 inside
        (1.5, 2.75), (1.5, 0.75),  # up exactly 1.0 across the seam: -0.25..0.75, 0.65 inside
    ]  # fmt: skip
    net = _network(pos, [(0, 1), (2, 3), (4, 5), (6, 7), (8, 9), (10, 11)], box=(6.0, 3.0),
                   periodic=(True, True))  # fmt: skip
    weights = np.array([1 / 14, 1 / 14, 1.0, 0.0, 6 / 7, 0.65])
    G = np.column_stack([np.ones(6), np.arange(1.0, 7.0)])
    prof = depth_profile(
        net, G, net.contact_points(), (0.0, 1.5), 1.5, strip_height=0.8, weighting="segment"
    )
    # Contact points x = 0.75, 2.25, 3.4 -> -2.6, 4.4 -> -1.6, 5.15 -> -0.85, 1.5; bins of 1
    # on [-3, 3).
    bins = [3, 5, 0, 1, 2, 4]
    expected = np.zeros((6, 2))
    for c, k in enumerate(bins):
        expected[k] += weights[c] * G[c] / 0.8
    np.testing.assert_allclose(prof.profile, expected, rtol=1e-12, atol=1e-15)
    np.testing.assert_array_equal(prof.counts, [1, 0, 1, 1, 1, 1])
    assert prof.weighting == "segment" and prof.strip_height == 0.8


def test_average_profiles_of_plain_lists_and_of_two_realisations():
    a = [[1.0, 2.0, 4.0], [0.0, -1.0, 1.0]]
    mean, sem = average_profiles([a[0], a[1]])  # a list of lists, not DepthProfiles
    np.testing.assert_allclose(mean, [0.5, 0.5, 2.5], rtol=1e-15)
    # Two values: std(ddof=1) / sqrt(2) = |a - b| / 2.
    np.testing.assert_allclose(sem, [0.5, 1.5, 1.5], rtol=1e-15)


def test_response_vectors_refuse_a_non_finite_net_force():
    net = _chain_network(2)
    with pytest.raises(ValueError, match="finite"):
        response_vectors(net, np.ones(2), np.array([np.nan, -1.0]))
    with pytest.raises(ValueError, match="finite"):
        response_vectors(net, np.array([1.0, np.inf]), np.array([0.0, -1.0]))


# ---------------------------------------------------------------------------- angles.py
_S3 = np.sqrt(3.0)


def _tri(extra: bool = False) -> ContactNetwork:
    """A fixed big bead F0 under bead A; A, B, C a unit triangle; D up to the right of C.

    Radii: F0 2.0 (fixed), A 0.35, B 0.5, C 0.7, D 0.35, so the default size split is the
    midpoint of the *free* radii, (0.35 + 0.7) / 2 = 0.525: C is the only large free bead.
    Contacts: AB (horizontal), AC and BC (30 degrees from the vertical), F0-A (vertical,
    touches a fixed bead), CD (atan2(2.5, 0.634) = 75.8 degrees). ``extra`` adds a horizontal
    pair E-G far above and a pair H-I at 87.5 degrees from the vertical.
    """
    pos = [(0.0, 0.0), (0.0, 1.0), (1.0, 1.0), (0.5, 1 + _S3 / 2), (3.0, 2.5)]
    radii = [2.0, 0.35, 0.5, 0.7, 0.35]
    contacts = [(1, 2), (1, 3), (2, 3), (0, 1), (3, 4)]
    if extra:
        pos += [(10.0, 9.0), (11.0, 9.0), (20.0, 2.0), (21.0, 2.0 + np.tan(np.radians(2.5)))]
        radii += [0.5] * 4
        contacts += [(5, 6), (7, 8)]
    fixed = np.zeros(len(pos), bool)
    fixed[0] = True
    return _network(pos, contacts, radii=radii, fixed=fixed)


_CD = float(np.degrees(np.arctan2(2.5, 2.5 - (1 + _S3 / 2))))  # 75.8 degrees


def test_default_size_split_is_the_midpoint_of_the_free_radii():
    from isostatic.observables.angles import large_beads

    net = _tri()
    np.testing.assert_array_equal(large_beads(net), [True, False, False, True, False])
    # "Strictly above": B's radius 0.5 is not above a threshold of 0.5.
    np.testing.assert_array_equal(large_beads(net, 0.5), [True, False, False, True, False])
    np.testing.assert_array_equal(large_beads(net, 0.4), [True, False, True, True, False])


def test_mean_angles_by_hand_on_a_bidisperse_triangle():
    from isostatic.observables.angles import mean_contact_angle, mean_downward_angle

    net = _tri()
    by_hand = (90.0 + 30.0 + 30.0 + _CD) / 4  # AB, AC, BC, CD; F0-A touches a fixed bead
    assert mean_contact_angle(net).mean == pytest.approx(by_hand, abs=1e-12)
    assert mean_downward_angle(net, beads="all").mean == pytest.approx(by_hand, abs=1e-12)
    # Down from the large beads: C (default split) goes down to A and B at 30 degrees.
    assert mean_downward_angle(net).mean == pytest.approx(30.0, abs=1e-12)
    # threshold 0.4 makes B large too: half of the horizontal AB (90) at B, AC and BC at C.
    got = mean_downward_angle(net, threshold=0.4).mean
    assert got == pytest.approx((0.5 * 90.0 + 30.0 + 30.0) / 2.5, abs=1e-12)
    # Small beads: A has AB (half, 90); D has CD going down at 75.8 degrees; B has AB (half).
    small = mean_downward_angle(net, beads="small").mean
    assert small == pytest.approx((0.5 * 90 + 0.5 * 90 + _CD) / 2.0, abs=1e-12)
    # Two packs: the mean of the pack means and |m1 - m2| / 2 as the standard error.
    vertical = _network([(0.0, 0.0), (0.0, 1.0)], [(0, 1)])
    two = mean_contact_angle([net, vertical])
    assert two.mean == pytest.approx(by_hand / 2, abs=1e-12)
    assert two.sem == pytest.approx(by_hand / 2, abs=1e-12)


def test_angle_distributions_count_fixed_contacts_on_request():
    from isostatic.observables.angles import angle_distribution, size_resolved_angle_distribution

    net = _tri()
    # Two bins [0, pi/2), [pi/2, pi]. End angles: AB pi/2 twice; AC, BC 30 and 150 degrees;
    # CD 75.8 and 104.2; F0-A 0 (at F0) and 180 (at A).
    half = np.pi / 2
    got = angle_distribution(net, bins=2)
    np.testing.assert_allclose(got.density, np.array([3, 5]) / (8 * half), rtol=1e-14)
    every = angle_distribution(net, bins=2, include_fixed=True)
    np.testing.assert_allclose(every.density, np.array([4, 6]) / (10 * half), rtol=1e-14)
    sized = size_resolved_angle_distribution(net, bins=2, include_fixed=True)
    np.testing.assert_allclose(sized.total, every.density, rtol=1e-14)
    # Large ends (default split): F0's end of F0-A (0), C's ends of AC, BC (150) and CD (75.8).
    np.testing.assert_allclose(sized.large, np.array([2, 2]) / (10 * half), rtol=1e-14)
    assert sized.fraction_large == pytest.approx(0.4, abs=1e-15)
    assert angle_distribution(net).density.shape == (90,)  # 2-degree bins by default
    assert size_resolved_angle_distribution(net).total.shape == (90,)
    only_fixed = _network([(0.0, 0.0), (0.0, 1.0)], [(0, 1)], fixed=[True, False])
    with pytest.raises(ValueError, match="no contact"):
        size_resolved_angle_distribution(only_fixed)


def test_force_carrying_fractions_by_hand():
    from isostatic.observables.angles import force_carrying_fractions

    net = _tri()
    f = np.array([0.0, 0.7, 0.0, 0.0, 0.0])  # only AC (A is its first end, C its second)
    large, small = force_carrying_fractions(net, f)
    assert np.ndim(large) == 0 and np.ndim(small) == 0
    assert large == 1.0 and small == pytest.approx(1 / 3, abs=1e-15)  # C; A of A, B, D
    # Size threshold 0.4: large free beads B, C; small A, D.
    large, small = force_carrying_fractions(net, f, size_threshold=0.4)
    assert (large, small) == (0.5, 0.5)
    # A zero force carries nothing even with threshold 0.
    large, small = force_carrying_fractions(net, f, threshold=0.0)
    assert small == pytest.approx(1 / 3, abs=1e-15)
    # Stacked loads on a monodisperse pack: no large bead, NaN per load.
    mono = _network([(0.0, 0.0), (1.0, 0.0), (0.5, 0.8)], [(0, 1), (0, 2), (1, 2)])
    large, small = force_carrying_fractions(mono, np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]))
    assert large.shape == (2,) and np.all(np.isnan(large))
    np.testing.assert_allclose(small, [2 / 3, 0.0], rtol=1e-15)


def test_bond_order_profile_by_hand():
    from isostatic.observables.angles import bond_order_profile

    net = _tri(extra=True)
    edges = np.array([0.0, 0.25, 1.0, 2.0, 3.0])
    got = bond_order_profile(net, edges, window=3.0)
    # Contact midpoints above the lowest free bead (y = 1): AB 0; AC, BC sqrt3/4; CD
    # 0.866 + 0.317 = 1.18; H-I 1.02; E-G 8 (above the last edge). F0-A is left out.
    np.testing.assert_array_equal(got.contacts, [1, 2, 2, 0])
    # Near 30 or within 3 of 90: AB (90), AC, BC (30), H-I (87.5); not CD (75.8).
    np.testing.assert_allclose(got.near_fraction[:3], [1.0, 1.0, 0.5], rtol=0)
    assert np.isnan(got.near_fraction[3])
    # psi_6 per bead: bond directions 0, 60, 120 degrees give exp(6 i a) = 1; C also has CD.
    z = np.exp(6j * np.arctan2(2.5 - (1 + _S3 / 2), 2.5))
    np.testing.assert_array_equal(got.beads, [2, 1, 3, 0])  # A, B | C | D, H, I
    np.testing.assert_allclose(got.psi6[:3], [1.0, abs(2 + z) / 3, 1.0], rtol=1e-12)
    assert np.isnan(got.psi6[3])
    np.testing.assert_array_equal(got.height_edges, edges)
    assert got.near_uniform == pytest.approx(0.1, abs=1e-15) and got.window == 3.0
    # A number of bins spans [0, tallest height]: D at 1.5 is the tallest of _tri().
    auto = bond_order_profile(_tri(), 2)
    np.testing.assert_allclose(auto.height_edges, [0.0, 0.75, 1.5], atol=1e-8)
    np.testing.assert_array_equal(auto.beads, [2, 2])  # A, B | C, D
    np.testing.assert_array_equal(auto.contacts, [3, 1])  # AB, AC, BC | CD
    default = bond_order_profile(_tri())
    assert default.window == 3.0 and default.height_edges.size == 11


# ---------------------------------------------------------------------------- light_cone.py
def test_depth_fit_bootstrap_slopes_use_the_fit_weights_and_the_fitted_depths():
    """The bootstrap slope spread recomputed inline from the same resamples.

    ``light_cone_depths`` resamples realisations (``integers(0, R, size=R)`` per resample,
    from ``default_rng(seed)``), finds the peaks at every depth of each resample, and fits
    each resample with the weights of the full fit, ``1 / x_err^2`` with
    ``x_err = hypot(std of the resampled peaks, h / sqrt12)``, over the depths the full
    sample fitted. Here the peaks are found per resample and depth with
    :func:`light_cone_angle` (checked against exact parabolas in test_estimators_independent)
    and the rest is written out. Depths 4 and 16 have noise 0.01 and 0.05, so their weights
    differ by ~8x and any other weighting (``1/x_err^3``, ``x_err^2``, ``1/x_err``) changes
    the spread; depth 19.2 sits on the near-edge limit: the full sample leaves it out, some
    resamples would not.
    """
    from isostatic.observables.light_cone import light_cone_angle, light_cone_depths

    h = 0.05
    x = np.arange(-240, 241) * h  # -12 .. 12; near-edge limit 0.8 * 12 = 9.6
    depths = np.array([4.0, 16.0, 19.2])
    x0 = np.array([2.0, 8.0, 9.605])
    noise = np.array([0.01, 0.05, 0.01])
    r, n_boot, seed = 60, 30, 7

    def cones(c):
        return -(np.exp(-0.5 * ((x - c) / 0.9) ** 2) + np.exp(-0.5 * ((x + c) / 0.9) ** 2))

    rng = np.random.default_rng(3)
    clean = np.stack([cones(c) for c in x0])
    prof = clean[None] + noise[None, :, None] * rng.standard_normal((r, 3, x.size))
    fit = light_cone_depths(prof, x, depths, seed=seed, n_bootstrap=n_boot)
    assert fit.status == ("two_peaks", "two_peaks", "near_edge")
    used = np.array([True, True, False])
    # The resamples, peak by peak.
    draws = np.random.default_rng(seed)
    boot = np.full((n_boot, 3), np.nan)
    for b in range(n_boot):
        rows = draws.integers(0, r, size=r)
        for j in range(3):
            cone = light_cone_angle(prof[rows, j], x, depths[j], n_bootstrap=0,
                                    orientation="negative")  # fmt: skip
            xp = 0.5 * (abs(cone.x_left) + cone.x_right)
            if cone.status == "two_peaks" and xp <= 0.8 * 12.0:
                boot[b, j] = xp
    assert np.isfinite(boot[:, 2]).any()  # some resamples would fit the near-edge depth
    assert np.isfinite(boot[:, :2]).all()
    x_err = np.hypot(np.nanstd(boot, axis=0, ddof=1), h / np.sqrt(12.0))
    np.testing.assert_allclose(fit.x_peak_error[:2], x_err[:2], rtol=1e-10)
    w = 1.0 / x_err[:2] ** 2
    assert w[0] / w[1] > 4.0  # the weights differ enough to tell weightings apart
    slopes = [np.sum(w * depths[:2] * bb[:2]) / np.sum(w * depths[:2] ** 2) for bb in boot]
    assert fit.slope_bootstrap_std == pytest.approx(float(np.std(slopes, ddof=1)), rel=1e-9)
    # The full fit with the same weights.
    s = np.sum(w * depths[:2] * fit.x_peak[:2]) / np.sum(w * depths[:2] ** 2)
    assert fit.slope == pytest.approx(float(s), rel=1e-12)
    np.testing.assert_array_equal(fit.used, used)


# ---------------------------------------------------------------------------- rank.py
def _low_rank(m: int, n: int, s: np.ndarray, seed: int) -> np.ndarray:
    """U diag(s) V^T with random orthonormal U (m, r), V (n, r): rank r = len(s) by construction."""
    rng = np.random.default_rng(seed)
    u = np.linalg.qr(rng.standard_normal((m, s.size)))[0]
    v = np.linalg.qr(rng.standard_normal((n, s.size)))[0]
    return (u * s) @ v.T


def test_sparse_rank_grows_its_block_to_a_large_null_space():
    import scipy.sparse as sp

    from isostatic.mechanics.rank import RANK_RTOL, rank_analysis

    # 60 x 66 of rank 30: 30 floppy modes + 36 self-stresses = 66 zero eigenvalues of the
    # Jordan-Wielandt matrix, far more than the first block (max(16, |m - n| + 8) = 16).
    a = _low_rank(60, 66, np.linspace(1.0, 2.0, 30), seed=4)
    got = rank_analysis(sp.csc_matrix(a), method="sparse", vectors=True)
    assert (got.n_rows, got.n_columns, got.rank) == (60, 66, 30)
    assert (got.null_space_dimension, got.floppy_mode_count) == (36, 30)
    assert got.method == "sparse" and got.ambiguous is False
    assert got.s_max == pytest.approx(2.0, rel=1e-6)
    assert got.tolerance == pytest.approx(RANK_RTOL * 2.0, rel=1e-6)
    # s_min_nonzero is the true smallest singular value 1, to the method's 1 %.
    assert got.s_min_nonzero == pytest.approx(1.0, rel=1e-2)
    null, left = got.null_space, got.left_null_space
    assert null.shape == (66, 36) and left.shape == (60, 30)
    np.testing.assert_allclose(null.T @ null, np.eye(36), atol=1e-10)
    np.testing.assert_allclose(left.T @ left, np.eye(30), atol=1e-10)
    assert np.abs(a @ null).max() < 1e-10 and np.abs(a.T @ left).max() < 1e-10


def test_sparse_rank_flags_a_singular_value_just_above_the_tolerance():
    import scipy.sparse as sp

    from isostatic.mechanics.rank import RANK_RTOL, rank_analysis

    tiny = 3.0 * RANK_RTOL * 2.0  # in (tol, GAP_FACTOR tol] with s_max = 2
    a = _low_rank(30, 34, np.r_[np.linspace(0.5, 2.0, 27), tiny], seed=5)
    for method in ("dense", "sparse"):
        got = rank_analysis(sp.csc_matrix(a), method=method, vectors=True)
        assert got.rank == 28 and got.ambiguous is True, method
        assert got.s_min_nonzero == pytest.approx(tiny, rel=1e-3), method
    # Full row rank: the floppy basis has 20 rows and no column.
    b = _low_rank(20, 24, np.linspace(1.0, 2.0, 20), seed=6)
    got = rank_analysis(sp.csc_matrix(b), method="sparse", vectors=True)
    assert got.rank == 20 and got.ambiguous is False
    assert got.left_null_space.shape == (20, 0) and got.null_space.shape == (24, 4)


def test_rank_summary_keeps_the_scalars_and_drops_the_bases():
    from isostatic.mechanics.rank import rank_analysis

    got = rank_analysis(_low_rank(6, 8, np.ones(5), seed=1), method="dense", vectors=True)
    s = got.summary()
    assert "null_space" not in s and "left_null_space" not in s
    assert s["rank"] == 5 and s["n_rows"] == 6 and s["n_columns"] == 8
    assert s["null_space_dimension"] == 3 and s["floppy_mode_count"] == 1
    assert s["method"] == "dense" and s["ambiguous"] is False


# ---------------------------------------------------------------------------- stress.py
def test_coarse_grained_stress_reaches_the_far_end_of_a_long_contact():
    from isostatic.observables.stress import coarse_grained_stress

    # One horizontal contact of length 3 from (0, 0) to (3, 0) carrying f = 2 (k = 2 loads:
    # 2 and -1). The disk of radius 0.2 about (2.9, 0.05) holds the chord from
    # 2.9 - sqrt(0.2^2 - 0.05^2) to the bead centre at x = 3, 1.4 away from the midpoint.
    net = _network([(0.0, 0.0), (3.0, 0.0)], [(0, 1)])
    w = 0.2
    chord = 3.0 - (2.9 - np.sqrt(w**2 - 0.05**2))
    expected_xx = 2.0 * chord / (np.pi * w**2)  # f n_x n_x chord / (pi w^2), n = (1, 0)
    one = coarse_grained_stress(net, np.array([2.0]), np.array([[2.9, 0.05]]), w)
    assert one.shape == (1, 2, 2)
    np.testing.assert_allclose(one[0], [[expected_xx, 0.0], [0.0, 0.0]], rtol=1e-12, atol=0)
    two = coarse_grained_stress(net, np.array([[2.0], [-1.0]]), np.array([[2.9, 0.05]]), w)
    np.testing.assert_allclose(two[1, 0, 0, 0], -expected_xx / 2, rtol=1e-12)
    # No evaluation point: empty results of the right shapes.
    assert coarse_grained_stress(net, np.array([2.0]), np.zeros((0, 2)), w).shape == (0, 2, 2)
    empty = coarse_grained_stress(net, np.array([[2.0], [1.0]]), np.zeros((0, 2)), w)
    assert empty.shape == (2, 0, 2, 2)


# ---------------------------------------------------------------------------- moduli.py
def test_effective_moduli_uses_the_requested_solver_method():
    from isostatic.observables.moduli import effective_moduli
    from isostatic.packs.jammed import jammed

    pack = jammed(32, 1.4, seed=3)
    auto = effective_moduli(pack)
    dense = effective_moduli(pack, method="dense")
    assert auto.status == dense.status == "ok" and auto.reason == dense.reason == ""
    assert dense.method == "dense" and auto.method != "dense"
    # The same min-norm forces by two different factorisations.
    for a, b in ((auto.K, dense.K), (auto.G, dense.G), (auto.G_shear, dense.G_shear)):
        assert a == pytest.approx(b, rel=1e-8)


# ---------------------------------------------------------------------------- solvers.py
def _tall() -> ContactNetwork:
    """Free bead P at (0.6, 0.8) touching a fixed bead F at the origin: M is 2 x 1.

    The only load it can carry pushes P towards F, along (-0.6, -0.8), with f = |load|
    (compressive); the perpendicular direction (0.8, -0.6) is its floppy mode.
    """
    return _network([(0.0, 0.0), (0.6, 0.8)], [(1, 0)], fixed=[True, False])


def _load(direction, scale: float = 1.0) -> np.ndarray:
    out = np.zeros((2, 2))
    out[1] = scale * np.asarray(direction, dtype=np.float64)
    return out


_ALONG, _PERP = np.array([-0.6, -0.8]), np.array([0.8, -0.6])


@pytest.mark.parametrize("method", ["auto", "dense", "deflated"])
def test_more_equations_than_contacts_solved_or_refused_by_hand(method):
    from isostatic.errors import InconsistentLoadError
    from isostatic.mechanics.rank import RankAnalysis
    from isostatic.mechanics.solvers import ForceSolver

    solver = ForceSolver(_tall(), method=method)
    sol = solver.solve(_load(_ALONG, 2.5))
    np.testing.assert_allclose(sol.forces, [2.5], rtol=1e-14)
    assert np.ndim(sol.residual) == 0 and np.ndim(sol.backward_error) == 0
    assert sol.max_abs_force == pytest.approx(2.5, rel=1e-14) and sol.iterations is None
    assert (sol.n_equations, sol.n_contacts) == (2, 1)
    assert (sol.matrix_rank, sol.self_stress_count, sol.floppy_mode_count) == (1, 0, 1)
    assert isinstance(sol.rank, RankAnalysis) and sol.rank.rank == 1
    assert sol.solve_seconds >= 0.0 and sol.factor_seconds >= 0.0
    assert solver.floppy_basis().shape == (2, 1)
    stacked = solver.solve(np.stack([_load(_ALONG), _load(_ALONG, 2.0)]))
    np.testing.assert_allclose(stacked.forces, [[1.0], [2.0]], rtol=1e-14)
    assert stacked.residual.shape == (2,) and stacked.max_abs_force.shape == (2,)
    # Consistency is judged load by load (bound 1e-8 of each load's norm): a load with a
    # floppy component of 1.2e-8 is refused even beside a clean one.
    with pytest.raises(InconsistentLoadError):
        solver.solve(np.stack([_load(_ALONG + 1.2e-8 * _PERP), _load(_ALONG)]))
    # The reported projection is that of the worst load: 0.5 / sqrt(1.25).
    with pytest.raises(InconsistentLoadError) as err:
        solver.solve(np.stack([_load(_ALONG + 0.1 * _PERP), _load(_ALONG + 0.5 * _PERP)]))
    assert err.value.projection == pytest.approx(0.5 / np.sqrt(1.25), rel=1e-12)


def test_a_network_without_free_beads_has_no_equations():
    from isostatic.mechanics.solvers import ForceSolver

    net = _network([(0.0, 0.0), (1.0, 0.0)], [(0, 1)], fixed=[True, True])
    sol = ForceSolver(net).solve(np.zeros((2, 2)))
    assert sol.method == "dense" and sol.n_equations == 0
    # Rank 0 is a known rank: one self-stress (the contact), no floppy mode.
    assert (sol.matrix_rank, sol.self_stress_count, sol.floppy_mode_count) == (0, 1, 0)
    np.testing.assert_array_equal(sol.forces, [0.0])


def test_auto_follows_the_rank_rule_on_a_nearly_collinear_bead():
    from isostatic.errors import InconsistentLoadError
    from isostatic.mechanics.matrices import contact_matrix
    from isostatic.mechanics.rank import RANK_RTOL
    from isostatic.mechanics.solvers import ForceSolver

    # A free bead between three fixed ones, all its contacts within 4e-12 rad of horizontal:
    # M (2 x 3) has full structural rank, but s_min / s_max ~ 1e-12 < RANK_RTOL, so by the
    # package's rule it has a floppy (vertical) mode: a vertical load is refused, a horizontal
    # one gets the truncated min-norm forces.
    pos = [(0.0, 0.0), (-1.0, 0.0), (1.0, 1e-12), (-0.5, -2e-12)]
    net = _network(pos, [(0, 1), (0, 2), (0, 3)], fixed=[False, True, True, True])
    dense_m = contact_matrix(net).toarray()
    s = np.linalg.svd(dense_m, compute_uv=False)
    assert s[-1] / s[0] < RANK_RTOL
    solver = ForceSolver(net)
    load = np.zeros((4, 2))
    load[0] = (0.0, -1.0)
    with pytest.raises(InconsistentLoadError):
        solver.solve(load)
    load[0] = (-1.0, 0.0)
    sol = solver.solve(load)
    rhs = dense_m @ sol.forces  # = the applied vector in row layout
    expected = np.linalg.pinv(dense_m, rcond=RANK_RTOL) @ rhs
    np.testing.assert_allclose(sol.forces, expected, rtol=1e-9, atol=1e-12)
    assert sol.floppy_mode_count == 1


@pytest.mark.parametrize("method", ["normal", "deflated"])
def test_corrected_semi_normal_equations_reach_the_min_norm_solution(method):
    import scipy.sparse as sp

    from isostatic.mechanics import solvers
    from isostatic.mechanics.rank import rank_analysis

    # A wide 20 x 30 M of condition number 1e5: one solve of M M^T has a relative error
    # ~1e-7; the correction step brings it to ~1e-12. Reference: the pseudo-inverse.
    rng = np.random.default_rng(8)
    a = _low_rank(20, 30, np.logspace(0, -5, 20), seed=8)
    b = rng.standard_normal((20, 1))
    csr = sp.csr_matrix(a)
    if method == "normal":
        fact = solvers._Normal(csr)
    else:
        fact = solvers._Deflated(csr, rank_analysis(csr, vectors=True))
    f, _ = fact.solve(b)
    ref = np.linalg.pinv(a) @ b
    assert np.linalg.norm(f - ref) / np.linalg.norm(ref) < 1e-9


def test_ensemble_moduli_records_by_closed_form_and_by_direct_calls():
    from isostatic.observables.moduli import effective_moduli, ensemble_moduli
    from isostatic.packs.jammed import jammed
    from isostatic.packs.triangular import periodic_triangular_lattice

    # Triangular spring lattice 8 x 10 (box 8 x 5 sqrt3): affine response, so in the region
    # sigma_yy = -1/2 / Lx (half the unit load goes up), sigma_xx = nu sigma_yy with nu = 1/3,
    # |sigma_xy| = 1/2 / Lx under the shear load; K + G = A sigma_yy^2 / |f|^2.
    lat = periodic_triangular_lattice(8, 10).with_info(pack_index=7)
    (rec,) = ensemble_moduli([lat])  # default margin 0.1
    lx, ly = 8.0, 10 * np.sqrt(3.0) / 2
    assert rec["status"] == "ok" and rec["reason"] == "" and rec["pack"] == 0
    assert rec["pack_index"] == 7 and rec["n_beads"] == 80 and rec["n_contacts"] == 240
    np.testing.assert_allclose(rec["L"], [lx, ly], rtol=1e-15)
    np.testing.assert_allclose(
        rec["sigma_compression"], [[-0.5 / lx / 3, 0.0], [0.0, -0.5 / lx]], rtol=1e-9, atol=1e-15
    )
    assert abs(rec["sigma_shear"][0][1]) == pytest.approx(0.5 / lx, rel=1e-9)
    assert rec["nu"] == pytest.approx(1 / 3, rel=1e-9)
    assert rec["K"] + rec["G"] == pytest.approx(lx * ly * (0.5 / lx) ** 2 / rec["f2"][0], rel=1e-9)
    assert rec["G_shear"] == pytest.approx(lx * ly * (0.5 / lx) ** 2 / rec["f2"][1], rel=1e-9)
    assert max(rec["residual"]) < 1e-12 and rec["seconds"] >= 0.0
    assert rec["n_line_beads"] == effective_moduli(lat).n_line_beads
    # A margin other than the default sets the region height to 1/2 - 2 margin, and the method
    # is passed on.
    pack = jammed(32, 1.4, seed=3)
    (rec,) = ensemble_moduli([pack], margin=0.05, method="dense")
    direct = effective_moduli(pack, margin=0.05, region_height=0.4, method="dense")
    assert rec["method"] == "dense"
    for key in ("K", "G", "nu", "G_shear"):
        assert rec[key] == pytest.approx(getattr(direct, key), rel=1e-12)
    # A pack that cannot be cut is kept, failed, with its reason.
    flat = _network([(0.0, 0.0), (1.0, 0.0)], [(0, 1)])
    (rec,) = ensemble_moduli([flat])
    assert rec["status"] == "failed" and rec["reason"].startswith("InvalidArgumentError: ")
    assert all(rec[k] is None for k in ("K", "G", "nu", "G_shear"))


def test_rank_of_empty_and_zero_matrices_by_hand():
    import scipy.sparse as sp

    from isostatic.mechanics.rank import rank_analysis

    got = rank_analysis(sp.csc_matrix((0, 3)), vectors=True)  # no equation, three contacts
    assert (got.n_rows, got.n_columns, got.rank) == (0, 3, 0)
    assert (got.null_space_dimension, got.floppy_mode_count) == (3, 0)
    assert got.s_max == 0.0 and np.isnan(got.s_min_nonzero) and got.tolerance == 0.0
    assert got.ambiguous is False and got.method == "dense"
    np.testing.assert_array_equal(got.null_space, np.eye(3))
    assert got.left_null_space.shape == (0, 0)
    got = rank_analysis(sp.csc_matrix((4, 0)), vectors=True)  # two free beads, no contact
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (0, 0, 4)
    np.testing.assert_array_equal(got.left_null_space, np.eye(4))
    assert rank_analysis(sp.csc_matrix((4, 0))).left_null_space is None  # vectors off by default
    got = rank_analysis(sp.csc_matrix((3, 4)))  # all zero
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (0, 4, 3)
    assert got.s_max == 0.0 and np.isnan(got.s_min_nonzero) and got.null_space is None
    # The sparse method on a zero matrix (s_max = 0) hands it to the dense SVD, bases and all.
    got = rank_analysis(sp.csc_matrix((30, 40)), method="sparse", vectors=True)
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (0, 40, 30)
    np.testing.assert_array_equal(got.null_space, np.eye(40))
    np.testing.assert_array_equal(got.left_null_space, np.eye(30))


@pytest.mark.parametrize(
    "options,message",
    [
        ({"method": "bogus"}, "method must be"),
        ({"method": 3}, "method must be"),
        ({"rtol": 0.0}, r"rtol must lie in \(0, 1\); got rtol=0.0"),
        ({"rtol": 1.0}, "rtol must lie in"),
        ({"rtol": 1.5}, "rtol must lie in"),
        ({"rtol": "tight"}, "rtol must lie in"),
        ({"max_iterations": 0}, "max_iterations must be an integer >= 1; got max_iterations=0"),
        ({"seed": -1}, "seed must be an integer >= 0; got seed=-1"),
    ],
)
def test_rank_analysis_refuses_bad_options_naming_them(options, message):
    import scipy.sparse as sp

    from isostatic.errors import InvalidArgumentError
    from isostatic.mechanics.rank import rank_analysis

    with pytest.raises(InvalidArgumentError, match=message):
        rank_analysis(sp.identity(3, format="csc"), **options)
    bad = sp.csc_matrix(np.array([[1.0, np.nan], [0.0, 1.0]]))
    with pytest.raises(InvalidArgumentError, match="network_or_matrix contains non-finite entries"):
        rank_analysis(bad)


def test_largest_singular_value_by_hand():
    import scipy.sparse as sp

    from isostatic.mechanics.rank import largest_singular_value

    assert largest_singular_value(sp.csc_matrix([[3.0, 4.0]])) == pytest.approx(5.0, rel=1e-12)
    assert largest_singular_value(sp.csc_matrix([[0.0, 2.0]])) == pytest.approx(2.0, rel=1e-12)
    assert largest_singular_value(sp.csc_matrix([[0.3], [0.4]])) == pytest.approx(0.5, rel=1e-12)
    assert largest_singular_value(sp.csc_matrix((3, 4))) == 0.0
    # Above 64 rows of the Gram matrix ARPACK is used: to ~1e-6 of the dense value.
    a = 0.01 * np.random.default_rng(2).standard_normal((70, 80))
    expected = np.linalg.svd(a, compute_uv=False)[0]
    assert largest_singular_value(sp.csc_matrix(a)) == pytest.approx(expected, rel=1e-6)


def test_auto_rank_method_reproducibility_and_dense_fallback():
    import scipy.sparse as sp

    from isostatic.mechanics.rank import RANK_RTOL, rank_analysis

    assert rank_analysis(_low_rank(20, 24, np.ones(20), seed=1)).method == "dense"
    # m + n = 406 > 400: the sparse method, from the same start block every time.
    a = sp.csc_matrix(_low_rank(200, 206, np.linspace(1.0, 2.0, 200), seed=9))
    one, two = rank_analysis(a, vectors=True), rank_analysis(a, vectors=True)
    assert one.method == "sparse" and one.rank == 200
    assert one.s_min_nonzero == two.s_min_nonzero
    np.testing.assert_array_equal(one.null_space, two.null_space)
    # 69 + 79 zero eigenvalues and a singular value 3x the tolerance: the subspace iteration
    # does not converge (test_sparse_rank_flags_... shows it does with a small null space), so
    # auto falls back to the dense SVD, with the bases that were asked for.
    tiny = 3.0 * RANK_RTOL * 2.0
    b = sp.csc_matrix(_low_rank(210, 220, np.r_[np.linspace(1.0, 2.0, 140), tiny], seed=10))
    got = rank_analysis(b, vectors=True)
    assert got.method == "dense (sparse fallback)" and got.rank == 141 and got.ambiguous
    assert got.null_space.shape == (220, 79) and got.left_null_space.shape == (210, 69)


def test_force_solution_reporting_by_hand():
    from isostatic.errors import InconsistentLoadError
    from isostatic.mechanics.solvers import ForceSolver

    solver = ForceSolver(_tall())
    # A zero load: zero forces, zero residual and backward error (not 0/0).
    zero = solver.solve(np.zeros((2, 2)))
    np.testing.assert_array_equal(zero.forces, [0.0])
    assert zero.residual == 0.0 and zero.backward_error == 0.0 and zero.max_abs_force == 0.0
    sol = solver.solve(_load(_ALONG, 2.5))
    assert np.ndim(sol.max_abs_force) == 0 and 0.0 <= sol.solve_seconds < 60.0
    stacked = solver.solve(np.stack([_load(_ALONG), np.zeros((2, 2))]))
    assert stacked.backward_error.shape == (2,) and stacked.residual[1] == 0.0
    # A floppy component of 0.6e-8 passes the consistency bound (1e-8) but its force-balance
    # residual, 0.6e-8 of the load, fails the residual bound 1e-9: refused as an inconsistent
    # load with that projection (before 2026-12-24: ForceBalanceError), alone or beside 50
    # clean loads (the residual is relative to each load's own norm).
    bad = _load(_ALONG + 0.6e-8 * _PERP)
    with pytest.raises(InconsistentLoadError, match="floppy mode") as err:
        solver.solve(bad)
    assert err.value.projection == pytest.approx(0.6e-8, rel=1e-3)
    with pytest.raises(InconsistentLoadError):
        solver.solve(np.stack([bad] + [_load(_ALONG)] * 50))
    # Below the residual bound it is accepted, with its residual reported.
    ok = solver.solve(_load(_ALONG + 0.6e-9 * _PERP))
    assert ok.residual == pytest.approx(0.6e-9, rel=1e-3)
    # An iterative method does not know the rank: -1 for the counts, iteration counts given.
    it = ForceSolver(_tall(), method="lsqr")
    one = it.solve(_load(_ALONG, 2.5))
    np.testing.assert_allclose(one.forces, [2.5], rtol=1e-9)
    assert (one.matrix_rank, one.self_stress_count, one.floppy_mode_count) == (-1, -1, -1)
    assert isinstance(one.iterations, int) and one.iterations >= 1
    two = it.solve(np.stack([_load(_ALONG), _load(_ALONG, 3.0)]))
    assert np.shape(two.iterations) == (2,)


def test_floppy_basis_of_an_accepted_wide_factorisation_has_one_row_per_equation():
    from isostatic.mechanics.solvers import ForceSolver
    from networks import three_bead_network

    net = three_bead_network()  # M 6 x 6; one more floor contact under bead 3 makes it 6 x 7
    pos = np.vstack([net.positions, net.positions[2] + (0.0, -1.0)])
    wide = _network(pos, np.vstack([net.contacts, [2, 6]]), fixed=np.r_[net.fixed, True])
    solver = ForceSolver(wide)
    assert solver.method == "normal"
    assert solver.floppy_basis().shape == (6, 0)


# ---------------------------------------------------------------------------- third round
# solvers.py outside the core functions, the stacked backward error, the moduli zero-stress
# label and the rank retry above the dense-fallback size (docs/mutation_testing.md).
def _cross() -> ContactNetwork:
    """Free bead at the origin touching fixed beads at (+-1, 0) and (0, +-1): M is 2 x 4.

    Every entry of M is 0 or +-1, ``M M^T = 2 I`` (``|M|_2 = sqrt(2)``), and each opposite
    pair of contacts is a state of self-stress (``M s = 0`` exactly in floating point).
    """
    pos = [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)]
    return _network(pos, [(0, 1), (0, 2), (0, 3), (0, 4)], fixed=[False, True, True, True, True])


def _bead_load(n_beads: int, force) -> np.ndarray:
    out = np.zeros((n_beads, 2))
    out[0] = force
    return out


def test_stacked_backward_error_uses_each_loads_own_forces(monkeypatch):
    from isostatic.errors import ForceBalanceError
    from isostatic.mechanics.matrices import contact_matrix
    from isostatic.mechanics.solvers import ForceSolver

    # The acceptance rule judges the solution it is handed, so the factorisation's output is
    # replaced by a known one: load 0 (along x) gets the exact forces plus eps |F_0| on
    # contact 0, a residual of exactly eps |F_0|; load 1 (along y) gets the exact forces plus
    # c |F_1| (c = 2^40) times the y self-stress (0, 0, 1, 1), which balances it exactly but
    # makes |f_1| ~ 1.6e12 (both proportional to the load, so the solver's exact rescaling of
    # the loads commutes with them). Load 0's backward error is eps / (|M|_2 |f_0| + |F_0|) ~
    # eps / 2; computed with |f| over both loads it would be ~1e12 times smaller and let load
    # 0 through.
    net = _cross()
    dense = contact_matrix(net).toarray()
    loads = np.stack([_bead_load(5, (1.0, 0.0)), _bead_load(5, (0.0, 1.0))])
    c = 2.0**40
    for eps, backward_tol, accepted in ((1e-6, 1e-13, False), (1e-6, 1e-6, True)):
        solver = ForceSolver(net, backward_tol=backward_tol)
        exact = solver.factorisation.solve

        def perturbed(rhs, exact=exact, eps=eps):
            f, its = exact(rhs)
            size = np.linalg.norm(rhs, axis=0)
            f = f.copy()
            f[0, 0] += eps * size[0]
            f[2:, 1] += c * size[1]
            return f, its

        monkeypatch.setattr(solver.factorisation, "solve", perturbed)
        f0 = np.array([0.5 + eps, -0.5, 0.0, 0.0])  # the exact forces are +-1/2 on a pair
        f1 = np.array([0.0, 0.0, 0.5 + c, -0.5 + c])
        np.testing.assert_array_equal(dense @ f1, [0.0, 1.0])  # balances load 1 exactly
        expected_backward = eps / (np.sqrt(2.0) * np.linalg.norm(f0) + 1.0)  # ~ 5e-7
        if not accepted:
            # Residual eps = 1e-6 > 1e-9 and backward error 5e-7 > 1e-13: refused, although the
            # other load of the stack has forces 1e12 times larger.
            with pytest.raises(ForceBalanceError) as err:
                solver.solve(loads)
            assert err.value.residual == pytest.approx(eps, rel=1e-9)
            continue
        # backward_tol = 1e-6 > 5e-7: load 0 passes on its backward error; the reported
        # errors are each load's own.
        sol = solver.solve(loads)
        np.testing.assert_allclose(sol.residual, [eps, 0.0], rtol=1e-9, atol=0.0)
        np.testing.assert_allclose(sol.backward_error, [expected_backward, 0.0], rtol=1e-9)
        np.testing.assert_allclose(sol.forces, [f0, f1], rtol=1e-15)
        np.testing.assert_allclose(sol.max_abs_force, [0.5 + eps, 0.5 + c], rtol=1e-15)


def test_onenorm_condition_estimates_by_hand_and_against_the_dense_inverse():
    from isostatic.mechanics.matrices import contact_matrix
    from isostatic.mechanics.solvers import ForceSolver
    from networks import henneberg

    # Two contacts on one free bead, along (1, 0) and (0.6, 0.8): M = [[1, 0.6], [0, 0.8]] up
    # to column signs, M^-1 = [[1, -0.75], [0, 1.25]]; ||M||_1 = 1.4, ||M^-1||_1 = 2, so
    # kappa_1 = 2.8 (the inf-norms, 1.6 and 1.75, or the entry sum 3 of M^-1 give 3.2, 2.45
    # or 4.2). A 2 x 2 M is inverted column by column, exactly.
    net = _network(
        [(0.0, 0.0), (-1.0, 0.0), (-0.6, -0.8)], [(0, 1), (0, 2)], fixed=[False, True, True]
    )
    solver = ForceSolver(net, method="lu")
    assert solver.condition_estimate == pytest.approx(2.8, rel=1e-12)
    # A 20 x 20 M goes through Higham's estimator, which needs solves with M^T as well as M: a
    # lower bound of kappa_1 that here is exact to round-off (with solves by M only it
    # reaches 0.31 of it).
    big = henneberg(10, seed=1)
    a = contact_matrix(big).toarray()
    kappa_1 = np.abs(a).sum(axis=0).max() * np.abs(np.linalg.inv(a)).sum(axis=0).max()
    est = ForceSolver(big, method="lu").condition_estimate
    assert 0.5 * kappa_1 <= est <= kappa_1 * (1.0 + 1e-9)


def test_dense_method_truncates_by_the_rank_rule():
    from isostatic.mechanics.matrices import contact_matrix
    from isostatic.mechanics.rank import RANK_RTOL
    from isostatic.mechanics.solvers import ForceSolver

    # The nearly collinear bead of test_auto_follows_the_rank_rule_on_a_nearly_collinear_bead:
    # s_min / s_max ~ 1e-12 is zero by the rule, so 'dense' must give the truncated
    # pseudo-inverse (its 1/s_min term would turn a 1e-12 component of the load into O(1)
    # forces) and know the floppy mode.
    pos = [(0.0, 0.0), (-1.0, 0.0), (1.0, 1e-12), (-0.5, -2e-12)]
    net = _network(pos, [(0, 1), (0, 2), (0, 3)], fixed=[False, True, True, True])
    a = contact_matrix(net).toarray()
    solver = ForceSolver(net, method="dense")
    sol = solver.solve(_bead_load(4, (-1.0, 0.0)))
    expected = np.linalg.pinv(a, rcond=RANK_RTOL) @ (a @ sol.forces)
    np.testing.assert_allclose(sol.forces, expected, rtol=1e-9, atol=1e-12)
    rhs = np.array([-1.0, 0.0])  # the row-layout load
    u, s, vt = np.linalg.svd(a, full_matrices=False)
    truncated = vt[:1].T @ (u[:, :1].T @ rhs / s[:1])
    np.testing.assert_allclose(sol.forces, truncated, rtol=1e-9, atol=1e-12)
    assert sol.matrix_rank == 1 and sol.floppy_mode_count == 1
    assert solver.floppy_basis().shape == (2, 1)


@pytest.mark.parametrize("method", ["lsqr", "lsmr"])
def test_iterative_methods_reach_the_pseudo_inverse_forces(method):
    from isostatic.mechanics.matrices import applied_vector
    from isostatic.mechanics.solvers import ForceSolver
    from networks import dense_min_norm, henneberg, hyperstatic

    # A hyperstatic 60 x 70 M: with atol = btol = 1e-12 both solvers stop within ~1e-11 of
    # the min-norm forces; either tolerance left at SciPy's default 1e-6 stops them 1e-7 to
    # 1e-5 away (residual above the 1e-9 bound).
    net = hyperstatic(henneberg(30, seed=2), 10, seed=1)
    load = np.zeros((2, net.n_beads, 2))
    load[1, -1] = (0.0, -1.0)  # load 0 is zero: skipped, the next one still solved
    solver = ForceSolver(net, method=method)
    assert solver.iterative_maxiter == 10 * 70  # the default cap max(10 n, 100)
    sol = solver.solve(load)
    ref = dense_min_norm(net, applied_vector(net, load[1]))
    np.testing.assert_allclose(sol.forces[1], ref, rtol=0, atol=1e-9 * np.abs(ref).max())
    np.testing.assert_array_equal(sol.forces[0], np.zeros(70))
    assert sol.iterations.dtype.kind == "i" and sol.iterations[0] == 0
    assert sol.iterations[1] > 0


def test_solver_options_defaults_and_a_given_rank():
    from isostatic.mechanics.rank import rank_analysis
    from isostatic.mechanics.solvers import ForceSolver, factorize

    net = _tall()
    # The iteration cap: max(10 n, 100) by default, any integer >= 1 accepted.
    assert ForceSolver(net, method="lsqr").iterative_maxiter == 100
    assert ForceSolver(net, method="lsqr", iterative_maxiter=1).iterative_maxiter == 1
    # factorize is ForceSolver: the default method is auto, options are passed on.
    auto = factorize(net)
    assert auto.method == "deflated" and auto.network is net  # M 2 x 1 has a floppy mode
    dense = factorize(net, "dense", residual_tol=1e-7, backward_tol=1e-12)
    assert dense.method == "dense" and dense.network is net
    assert (dense.residual_tol, dense.backward_tol) == (1e-7, 1e-12)
    assert 0.0 <= dense.factor_seconds < 60.0
    np.testing.assert_allclose(dense.solve(_load(_ALONG, 2.5)).forces, [2.5], rtol=1e-14)
    # A given rank analysis with vectors is used as it is, not recomputed ...
    given = rank_analysis(net, method="dense", vectors=True)
    for method in ("dense", "deflated", "auto"):
        assert ForceSolver(net, method=method, rank=given).rank is given
    # ... and one without vectors is completed (deflated needs the floppy basis).
    bare = rank_analysis(net)
    solver = ForceSolver(net, method="deflated", rank=bare)
    assert solver.rank is not bare and solver.rank.left_null_space.shape == (2, 1)
    np.testing.assert_allclose(solver.solve(_load(_ALONG, 2.5)).forces, [2.5], rtol=1e-14)


def test_moduli_of_a_pack_whose_averaging_region_carries_no_stress():
    from isostatic.observables.moduli import effective_moduli

    # Box 4 x 4 with the floor at 0 and the loaded line at y = 2 (floor + Ly/2): one free bead
    # on the line, resting on two fixed beads at +-30 degrees from the vertical, and nothing
    # above it. Both loads are balanced (vertical: f = 1/sqrt(3) per contact, |f|^2 = 2/3;
    # horizontal: f = +-1, |f|^2 = 2), but no contact reaches the averaging region
    # y in [2.4, 3.6): zero stress there, so the moduli are undefined and the pack is failed.
    h = np.sqrt(0.75)
    pos = np.array([(2.0, 2.0), (1.5, 2.0 - h), (2.5, 2.0 - h)])
    net = ContactNetwork(
        pos,
        np.full(3, 0.5),
        np.array([(0, 1), (0, 2)]),
        box=(4.0, 4.0),
        periodic=(True, True),
        fixed=[False, True, True],
        info={"boundary": "floor+ceiling", "floor_height": 0.0},
    )
    for weighting in ("segment", "point"):
        m = effective_moduli(net, weighting=weighting)
        assert m.status == "failed"
        assert m.reason == "zero stress or zero forces in the averaging region"
        assert all(np.isnan(v) for v in (m.K, m.G, m.nu, m.G_shear))
        np.testing.assert_allclose(m.f2, [2.0 / 3.0, 2.0], rtol=1e-12)
        np.testing.assert_array_equal(m.sigma, np.zeros((2, 2, 2)))
        assert m.region == pytest.approx((0.0, 4.0, 2.4, 3.6), abs=1e-12)
        assert m.n_line_beads == 1 and np.all(m.residual < 1e-12)
        assert m.scalars()["status"] == "failed" and m.scalars()["G_shear"] is None
    # With one of the two contacts only, neither load is balanced (a floppy mode): the solve
    # fails, and the record keeps the shapes of a successful one and the requested method.
    one = net.replace(contacts=net.contacts[:1], end_active=net.end_active[:1])
    m = effective_moduli(one, method="dense")
    assert m.status == "failed" and m.reason.startswith("InconsistentLoadError: ")
    assert m.method == "dense" and m.sigma.shape == (2, 2, 2)
    assert m.f2.shape == (2,) and m.residual.shape == (2,)
    assert np.all(np.isnan(m.sigma)) and np.all(np.isnan(m.f2)) and np.all(np.isnan(m.residual))


def _block_matrix():
    """A 40 x 60 block-diagonal matrix (10 random 4 x 6 blocks, 2 of them of rank 2).

    Rank 36: 24 states of self-stress, 4 floppy modes; smallest non-zero singular value 0.3,
    the zero ones below 1e-15 (dense SVD).
    """
    import scipy.sparse as sp

    rng = np.random.default_rng(5)
    blocks = [
        rng.standard_normal((4, 2)) @ rng.standard_normal((2, 6))
        if k in (3, 7)
        else rng.standard_normal((4, 6))
        for k in range(10)
    ]
    return sp.block_diag(blocks, format="csc")


def test_sparse_rank_retry_above_the_dense_fallback_size(monkeypatch):
    import isostatic.mechanics.rank as rank_module

    # The retry of rank_analysis(auto) for matrices too large for the dense fallback, forced
    # cheaply on a small matrix (m + n = 100): auto's dense limit (400) is lowered below it
    # and the fallback limit (8,000) to just below it, and one iteration (max_iterations=1)
    # is too few for this matrix, so the first attempt fails for real and the retry with 5
    # iterations converges.
    a = _block_matrix()
    m, n = a.shape
    calls = []
    real = rank_module._sparse

    def spy(matrix, rtol, vectors, max_iterations, seed):
        calls.append((max_iterations, vectors, seed))
        return real(matrix, rtol, vectors, max_iterations, seed)

    monkeypatch.setattr(rank_module, "_sparse", spy)
    monkeypatch.setattr(rank_module, "_DENSE_AUTO_LIMIT", 50)
    monkeypatch.setattr(rank_module, "_DENSE_FALLBACK_LIMIT", m + n - 1)
    got = rank_module.rank_analysis(a, vectors=True, max_iterations=1, seed=7)
    assert calls == [(1, True, 7), (5, True, 7)]
    assert got.method == "sparse" and got.rank == 36
    # The bases are orthonormal and span the null spaces of the dense SVD.
    u, s, vt = np.linalg.svd(a.toarray())
    assert s[35] > 0.1 and s[36] < 1e-14
    for basis, exact in ((got.null_space, vt[36:].T), (got.left_null_space, u[:, 36:])):
        assert basis.shape == exact.shape
        np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-12)
        np.testing.assert_allclose(exact @ (exact.T @ basis), basis, atol=1e-10)
    # Reproducible with the seed: the same bases to the bit; another seed gives other bases
    # (the null spaces have dimension > 1) of the same spaces.
    again = rank_module.rank_analysis(a, vectors=True, max_iterations=1, seed=7)
    np.testing.assert_array_equal(again.null_space, got.null_space)
    np.testing.assert_array_equal(again.left_null_space, got.left_null_space)
    other = rank_module.rank_analysis(a, vectors=True, max_iterations=1, seed=8)
    assert np.abs(other.null_space - got.null_space).max() > 1e-3
    np.testing.assert_allclose(
        got.null_space @ (got.null_space.T @ other.null_space), other.null_space, atol=1e-10
    )
    # At exactly the limit the dense fallback is taken instead, with the same rank.
    monkeypatch.setattr(rank_module, "_DENSE_FALLBACK_LIMIT", m + n)
    calls.clear()
    dense = rank_module.rank_analysis(a, vectors=True, max_iterations=1, seed=7)
    assert calls == [(1, True, 7)] and dense.method == "dense (sparse fallback)"
    assert dense.rank == 36 and dense.null_space.shape == (60, 24)


# ---------------------------------------------------------------------------- fourth round
# solvers.py after solve_rhs was split into named steps (docs/mutation_testing.md).
def test_largest_force_per_load_sees_tension_and_refuses_underflowing_forces():
    from isostatic.errors import ForceBalanceError, InvalidArgumentError
    from isostatic.mechanics.solvers import ForceSolver

    solver = ForceSolver(_tall())
    # Pulling P away from F along (0.6, 0.8) puts the contact in tension: f = -|load|, and
    # the largest |f| is |load|, not the largest signed force.
    pull = solver.solve(_load(-_ALONG, 2.5))
    np.testing.assert_allclose(pull.forces, [-2.5], rtol=1e-15)
    assert pull.max_abs_force == pytest.approx(2.5, rel=1e-15)
    # Per load of a stack: a tension of 3 beside a compression of 1 gives (3, 1), not the
    # largest over the whole stack.
    pair = solver.solve(np.stack([_load(-_ALONG, 3.0), _load(_ALONG, 1.0)]))
    np.testing.assert_allclose(pair.forces, [[-3.0], [1.0]], rtol=1e-15)
    np.testing.assert_allclose(pair.max_abs_force, [3.0, 1.0], rtol=1e-15)
    # An empty stack gives no forces and no largest force (not an error).
    none = solver.solve(np.zeros((0, 2, 2)))
    assert none.forces.shape == (0, 1) and np.shape(none.max_abs_force) == (0,)
    # _cross: a load (s, 0) on the free bead gives forces (s/2, -s/2, 0, 0). At s = 1e-300
    # they are normal floats and exact; at s = 1e-310 (subnormal) they would lose digits in
    # float64 and are refused. Per unit of the load's power-of-two scale the largest force is
    # below 1 there, so the refusal must not wait for a scaled force above 1.
    cross = ForceSolver(_cross())
    small = cross.solve(_bead_load(5, (1e-300, 0.0)))
    np.testing.assert_array_equal(small.forces, [0.5e-300, -0.5e-300, 0.0, 0.0])
    with pytest.raises(ForceBalanceError, match="underflow float64"):
        cross.solve(_bead_load(5, (1e-310, 0.0)))
    # A flat right-hand side of the wrong length is refused as such.
    with pytest.raises(InvalidArgumentError, match="right-hand side must have shape"):
        cross.solve_rhs(np.zeros(3))
