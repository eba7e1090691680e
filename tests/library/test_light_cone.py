"""Light-cone estimators: median profiles, fits over several depths, resolution, heavy tails."""

import math

import numpy as np
import pytest

from isostatic.observables.light_cone import (
    angular_resolution,
    light_cone_angle,
    light_cone_depths,
    response_tail,
)

H = 0.5  # bin width
X = np.arange(-40, 41) * H  # bin centres, one centred on x = 0
W = 0.5  # peak width (Gaussian standard deviation)
A = 1.0 / (2.0 * math.sqrt(2.0 * math.pi) * W)  # each peak carries half of the unit force


def cones(x_left, x_right):
    """G_y of two Gaussian light cones at x_left < 0 < x_right (integral -1)."""
    return -A * (np.exp(-0.5 * ((X - x_left) / W) ** 2) + np.exp(-0.5 * ((X - x_right) / W) ** 2))


def test_asymmetric_noise_free_peaks_give_the_mean_half_distance():
    # Peaks at -x1 and +x2 on bin centres: phi = atan((x1 + x2) / 2 / depth), not the angle of
    # either peak alone (a "right peak only" estimate would give atan(x2 / depth)).
    x1, x2, depth = 2.0, 3.0, 5.0
    rows = np.tile(cones(-x1, x2), (4, 1))
    expected = math.degrees(math.atan((x1 + x2) / 2 / depth))
    for statistic in ("mean", "median"):
        cone = light_cone_angle(rows, X, depth, n_bootstrap=0, statistic=statistic)
        assert cone.status == "two_peaks"
        assert cone.phi == pytest.approx(expected, abs=1e-9)
        assert cone.phi_left == pytest.approx(math.degrees(math.atan(x1 / depth)), abs=1e-9)
        assert cone.phi_right == pytest.approx(math.degrees(math.atan(x2 / depth)), abs=1e-9)
    # Several depths with asymmetric slopes a, b: the fitted slope is (a + b) / 2.
    depths = np.array([4.0, 6.0, 8.0, 10.0])
    a, b = 0.5, 1.0
    prof = np.stack([cones(-a * d, b * d) for d in depths])[None].repeat(3, axis=0)
    fit = light_cone_depths(prof, X, depths, n_bootstrap=0)
    assert fit.slope == pytest.approx((a + b) / 2, abs=1e-9)
    assert fit.phi == pytest.approx(math.degrees(math.atan(0.75)), abs=1e-9)


def test_angular_resolution_matches_hand_derivation():
    # phi = atan(x / d): a bin of width h spans d phi = atan((x + h/2)/d) - atan((x - h/2)/d)
    # ~ h cos^2(phi) / d; a uniform error over it has standard deviation (d phi) / sqrt(12).
    for phi_deg, depth in ((30.0, 5.0), (45.0, 5.0), (60.0, 12.0)):
        x = depth * math.tan(math.radians(phi_deg))
        span = math.atan((x + H / 2) / depth) - math.atan((x - H / 2) / depth)
        by_hand = math.degrees(span / math.sqrt(12.0))
        assert angular_resolution(phi_deg, H, depth) == pytest.approx(by_hand, rel=5e-3)
    # The single-depth estimate reports exactly this resolution at its angle.
    cone = light_cone_angle(np.tile(cones(-3.0, 3.0), (2, 1)), X, 5.0, n_bootstrap=0)
    assert cone.resolution == pytest.approx(angular_resolution(cone.phi, H, 5.0), rel=1e-12)
    assert cone.resolution == pytest.approx(
        math.degrees(H * math.cos(math.radians(cone.phi)) ** 2 / (math.sqrt(12) * 5.0))
    )


def test_multi_depth_fit_recovers_known_slope_from_noisy_profiles():
    # Peaks on bin centres (slope 0.75, depths 2..12 step 2), so the only error is the noise.
    slope, sigma, r = 0.75, 0.3, 400
    depths = np.arange(2.0, 13.0, 2.0)
    rng = np.random.default_rng(11)
    clean = np.stack([cones(-slope * d, slope * d) for d in depths])
    prof = clean[None] + rng.normal(0.0, sigma, size=(r, depths.size, X.size))
    fit = light_cone_depths(prof, X, depths, n_bootstrap=50, seed=2)
    assert fit.used.all() and fit.status == ("two_peaks",) * depths.size
    # Noise level -> tolerance. A parabola through the peak bin and its neighbours moves by
    # h (dy0 - dy2) / (2 |c|) with c = y0 - 2 y1 + y2 = -2 A (1 - exp(-h^2 / 2 w^2)); the mean
    # profile has noise sigma / sqrt(R) per bin, so one peak moves by h sigma_m / (sqrt2 |c|),
    # the average of two by 1/sqrt2 of that, and the slope through the origin by that over
    # sqrt(sum d^2).
    sigma_m = sigma / math.sqrt(r)
    c = 2.0 * A * (1.0 - math.exp(-(H**2) / (2 * W**2)))
    dx = H * sigma_m / (math.sqrt(2.0) * c) / math.sqrt(2.0)
    ds = dx / math.sqrt(np.sum(depths**2))
    assert abs(fit.slope - slope) < 5 * ds
    assert fit.phi == pytest.approx(math.degrees(math.atan(slope)), abs=5 * ds * 180 / math.pi)


def test_multi_depth_fit_skips_missing_realisations_and_single_peaks():
    depths = np.array([3.0, 6.0, 9.0])
    prof = np.stack([cones(-0.5 * d, 0.5 * d) for d in depths])[None].repeat(5, axis=0)
    prof[:, 0] = -A * np.exp(-0.5 * (X / W) ** 2)  # one central peak at the first depth
    prof[:4, 2] = np.nan  # only one realisation reaches the deepest line
    fit = light_cone_depths(prof, X, depths, n_bootstrap=0)
    assert fit.status == ("single_peak", "two_peaks", "too_few_realisations")
    assert fit.n_realisations.tolist() == [5, 5, 1]
    assert math.isnan(fit.phi)  # one usable depth cannot fix a line
    assert fit.x_peak[1] == pytest.approx(3.0)
    # Peaks beyond 80 % of the half span (periodic images overlap there) are left out.
    far = np.stack([cones(-d, d) for d in (4.0, 8.0, 17.0)])[None].repeat(3, axis=0)
    edge = light_cone_depths(far, X, [4.0, 8.0, 17.0], n_bootstrap=0)
    assert edge.status == ("two_peaks", "two_peaks", "near_edge")
    assert edge.slope == pytest.approx(1.0, abs=1e-9)


def test_median_resists_a_few_huge_realisations_and_tail_flags_them():
    rng = np.random.default_rng(5)
    r = 400
    prof = cones(-3.0, 3.0)[None] + rng.normal(0.0, 0.05, size=(r, X.size))
    # 1 % of the realisations carry a huge spurious response at x = +8 (a heavy tail).
    for i in range(4):
        prof[i] += -1e4 * np.exp(-0.5 * ((X - 8.0) / W) ** 2)
    mean_cone = light_cone_angle(prof, X, 5.0, n_bootstrap=0)
    median_cone = light_cone_angle(prof, X, 5.0, n_bootstrap=0, statistic="median")
    assert mean_cone.x_right == pytest.approx(8.0, abs=H)
    assert median_cone.phi == pytest.approx(math.degrees(math.atan(3.0 / 5.0)), abs=0.2)
    tail = response_tail(prof, H)
    assert tail.dominated and tail.top_share > 0.5
    clean = response_tail(prof[4:], H)
    assert not clean.dominated and clean.alpha > 2
    with pytest.raises(ValueError, match="statistic"):
        light_cone_angle(prof, X, 5.0, statistic="mode")


def test_noise_function_one_realisation_per_pack_restores_inverse_sqrt():
    from isostatic.observables.noise import noise_function, noise_slope

    # 256 packs x 8 forcings whose profiles are identical within a pack (perfectly correlated).
    # One per pack gives independent Gaussian noise on a fixed signal, for which
    # c = <|e1 - e2|> / <|2 s|> ~ sigma sqrt(2 / N_R) sqrt(2 / pi) / (2 |s|): slope -1/2.
    rng = np.random.default_rng(9)
    signal = cones(-3.0, 3.0) - 0.3  # no bin with zero signal
    per_pack = signal[None] + rng.normal(0.0, 0.2, size=(256, X.size))
    profiles = np.repeat(per_pack, 8, axis=0)
    groups = np.repeat(np.arange(256), 8)
    sizes = [1, 2, 4, 8, 16, 32, 64, 128]
    one = noise_slope(noise_function(profiles, sizes, seed=1, groups=groups, one_per_group=True))
    # Noise of the estimate: each c averages |noise| over 81 bins (relative spread ~ 0.75 / 9),
    # 25 splits cut that to ~1.7 % per point; over ln(128) = 4.9 the slope is good to ~0.01.
    assert one.slope == pytest.approx(-0.5, abs=0.05)
    # Every set of a one-per-pack split holds distinct packs: at N_R = 128 the two sets use all
    # 256 packs, so c equals that of the pack profiles themselves split in halves.
    c128 = noise_function(profiles, [128], seed=2, groups=groups, one_per_group=True).values
    ref = noise_function(per_pack, [128], seed=3).values
    assert np.mean(c128) == pytest.approx(np.mean(ref), rel=0.05)
    with pytest.raises(ValueError, match="n_groups"):
        noise_function(profiles, [200], groups=groups, one_per_group=True)


def test_median_of_sparse_realisations_is_reported_zero_not_an_angle():
    # Each realisation carries its response in one bin of its own (a force chain): the bin-wise
    # median vanishes everywhere; the estimator must say so instead of returning
    # atan(first bin / depth) (65.6 deg here).
    r = X.size
    prof = np.zeros((r, X.size))
    prof[np.arange(r), np.arange(r)] = -1.0 / H
    cone = light_cone_angle(prof, X, 5.0, statistic="median", n_bootstrap=20)
    assert cone.status == "zero_everywhere" and math.isnan(cone.phi)
    fit = light_cone_depths(prof[:, None, :].repeat(2, axis=1), X, [4.0, 6.0], statistic="median")
    assert fit.status == ("zero_everywhere",) * 2 and math.isnan(fit.phi)
    # The mean of the same realisations is flat, not zero: it is classified, never NaN.
    assert light_cone_angle(prof, X, 5.0, n_bootstrap=0).status == "single_peak"
