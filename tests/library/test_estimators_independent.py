"""Light-cone estimators against independent expectations (issue 17; mutation-checked).

Profiles are built from **exact parabolas** ``A (1 - ((x - x0) / w)^2)`` (zero outside
``|x - x0| < w``) with ``w`` wider than one and a half bins, so the three bins around each maximum
lie on one parabola and the estimator's three-point refinement must return ``x0`` to round-off
wherever ``x0`` sits between bin centres. Every expected number below is computed in the test
from ``x0``, the depth and the bin width: ``phi = atan(((|x_left| + x_right) / 2) / depth)``, the
bin resolution ``h cos^2(phi) / (sqrt(12) depth)``, the weighted line through the origin and its
propagated errors. The bootstrap error is compared with the spread of many independent synthetic
ensembles of known noise and with a linear propagation of that noise written out here.

See docs/mutation_testing.md for the mutants these tests were written to kill.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.observables.light_cone import (
    angular_resolution,
    light_cone_angle,
    light_cone_depths,
    response_tail,
)

H = 0.5
X = np.arange(-20, 21) * H  # bin centres -10 .. 10, one on x = 0
W = 1.6  # parabola half-width: > 1.5 bins, so the refinement is exact


def parabola(x0: float, amplitude: float = 1.0, w: float = W) -> np.ndarray:
    return amplitude * np.clip(1.0 - ((X - x0) / w) ** 2, 0.0, None)


def rows(profile: np.ndarray, r: int = 3) -> np.ndarray:
    return np.tile(profile, (r, 1))


def deg_atan(v: float) -> float:
    return math.degrees(math.atan(v))


# ------------------------------------------------------------------------------ one depth
@pytest.mark.parametrize("statistic", ["mean", "median"])
@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_off_grid_asymmetric_peaks_are_located_exactly(statistic, sign):
    # Peaks 0.2 and 0.35 bins off the grid, at different distances from x = 0.
    x1, x2, depth = 2.6, 3.675, 5.0
    prof = sign * (parabola(-x1) + parabola(x2))
    cone = light_cone_angle(rows(prof), X, depth, n_bootstrap=0, statistic=statistic)
    assert cone.status == "two_peaks"
    assert cone.x_left == pytest.approx(-x1, abs=1e-12)
    assert cone.x_right == pytest.approx(x2, abs=1e-12)
    assert cone.phi == pytest.approx(deg_atan((x1 + x2) / 2 / depth), abs=1e-10)
    assert cone.phi_left == pytest.approx(deg_atan(x1 / depth), abs=1e-10)
    assert cone.phi_right == pytest.approx(deg_atan(x2 / depth), abs=1e-10)
    # Resolution by hand at the measured angle; no bootstrap, so it is the whole error.
    c2 = math.cos(math.radians(cone.phi)) ** 2
    assert cone.resolution == pytest.approx(math.degrees(H * c2 / (math.sqrt(12) * depth)))
    assert cone.phi_error == cone.resolution and cone.bootstrap_std == 0.0
    assert cone.n_realisations == 3 and cone.n_bootstrap == 0
    assert cone.single_peak_fraction == 0.0


def test_explicit_orientation_picks_maxima_or_minima():
    # Positive bumps at +-2.6 and negative dips at +-6.0 (no overlap): "positive" sees the
    # bumps, "negative" the dips, "auto" follows the sign of the sum (here the dips dominate).
    prof = parabola(-2.6) + parabola(2.6) - 2.0 * (parabola(-6.0) + parabola(6.0))
    pos = light_cone_angle(rows(prof), X, 4.0, n_bootstrap=0, orientation="positive")
    neg = light_cone_angle(rows(prof), X, 4.0, n_bootstrap=0, orientation="negative")
    auto = light_cone_angle(rows(prof), X, 4.0, n_bootstrap=0)
    assert pos.phi == pytest.approx(deg_atan(2.6 / 4.0), abs=1e-9)
    assert neg.phi == pytest.approx(deg_atan(6.0 / 4.0), abs=1e-9)
    assert auto.phi == neg.phi


def test_single_central_peak_gives_the_angle_of_its_refined_position():
    # One peak at x = 0.7 (0.4 bins off the grid): no dip, so a single peak whose position is
    # refined like any other: phi = atan(0.7 / depth), not that of the nearest bin (0.5).
    cone = light_cone_angle(rows(-parabola(0.7)), X, 5.0, n_bootstrap=0)
    assert cone.status == "single_peak"
    assert cone.phi == pytest.approx(deg_atan(0.7 / 5.0), abs=1e-10)
    assert math.isnan(cone.x_left) and math.isnan(cone.phi_left)
    # Refinement also applies at the second bin of the grid (neighbours inside the grid).
    edge = light_cone_angle(rows(-parabola(-9.6)), X, 5.0, n_bootstrap=0)
    assert edge.status == "single_peak"
    assert edge.phi == pytest.approx(deg_atan(9.6 / 5.0), abs=1e-10)


def test_peaks_at_the_grid_edge_and_at_the_window_edge():
    # Left peak on the second bin of the grid: refined with its in-grid neighbours.
    prof = parabola(-9.6) + parabola(9.6)
    cone = light_cone_angle(rows(prof), X, 8.0, n_bootstrap=0)
    assert cone.x_left == pytest.approx(-9.6, abs=1e-12)
    assert cone.x_right == pytest.approx(9.6, abs=1e-12)
    # Peaks whose maxima fall on the last bin before the central window (x = -2, window 1.5):
    # the neighbour inside the window is not used, so x stays at the bin centre.
    prof = parabola(-1.8) + parabola(1.8)
    cone = light_cone_angle(rows(prof), X, 5.0, n_bootstrap=0, central_window=0.3)
    assert cone.status == "two_peaks"
    assert (cone.x_left, cone.x_right) == (-2.0, 2.0)
    assert cone.phi == pytest.approx(deg_atan(2.0 / 5.0), abs=1e-12)


def test_the_central_bin_and_window_belong_to_neither_side():
    # A one-bin spike at x = 0 far above two side cones: with no window, x = 0 is excluded
    # from both sides, so phi comes from the cones.
    spike = np.where(X == 0.0, 5.0, 0.0)
    prof = spike + parabola(-3.2) + parabola(3.2)
    cone = light_cone_angle(rows(prof), X, 5.0, n_bootstrap=0)
    assert cone.status == "two_peaks"
    assert cone.phi == pytest.approx(deg_atan(3.2 / 5.0), abs=1e-10)
    # A wide central peak (kagome-like) is skipped by a central window of 0.2 depth.
    prof = parabola(0.0, 3.0) + parabola(-3.2) + parabola(3.2)
    cone = light_cone_angle(rows(prof), X, 5.0, n_bootstrap=0, central_window=0.2)
    assert cone.status == "two_peaks"
    assert cone.phi == pytest.approx(deg_atan(3.2 / 5.0), abs=1e-10)


def test_a_grid_with_no_bins_on_one_side_is_a_single_peak():
    x = np.arange(0, 21) * H  # 0 .. 10: nothing left of x = 0
    prof = np.clip(1.0 - ((x - 3.2) / W) ** 2, 0.0, None)
    cone = light_cone_angle(np.tile(prof, (3, 1)), x, 5.0, n_bootstrap=0)
    assert cone.status == "single_peak"
    assert cone.phi == pytest.approx(deg_atan(3.2 / 5.0), abs=1e-10)


def test_resolution_is_the_arctan_derivative_not_one_over_depth():
    # d phi / d x = cos^2(phi) / depth: at 60 degrees a quarter of h / depth.
    assert angular_resolution(60.0, 0.5, 5.0) == pytest.approx(
        math.degrees(0.25 * 0.5 / (math.sqrt(12) * 5.0)), rel=1e-12
    )
    assert angular_resolution(0.0, 0.5, 5.0) == pytest.approx(
        math.degrees(0.5 / (math.sqrt(12) * 5.0)), rel=1e-12
    )


# ------------------------------------------------------------------------------ bootstrap
def _gauss_cones(x0: float, w: float = 0.8) -> np.ndarray:
    return np.exp(-0.5 * ((X - x0) / w) ** 2) + np.exp(-0.5 * ((X + x0) / w) ** 2)


def _linear_phi_sigma(x0: float, sigma_m: float, depth: float, w: float = 0.8) -> float:
    """Standard deviation of phi (degrees) for white noise sigma_m per bin of the mean
    profile, propagated linearly through the three-point vertex of each peak."""
    y = np.exp(-0.5 * ((X - x0) / w) ** 2)
    k = int(np.argmax(np.where(X > 0, y, -1.0)))
    y0, y1, y2 = y[k - 1 : k + 2]
    c = y0 - 2 * y1 + y2
    # offset = (y0 - y2) / (2 c): gradient in (y0, y1, y2), times h for x.
    grad = np.array(
        [(c - (y0 - y2)) / (2 * c * c), (y0 - y2) / (c * c), (-c - (y0 - y2)) / (2 * c * c)]
    )
    sx = H * sigma_m * float(np.linalg.norm(grad)) / math.sqrt(2.0)  # mean of two peaks
    phi = math.atan(x0 / depth)
    return math.degrees(sx * math.cos(phi) ** 2 / depth)


def test_bootstrap_error_matches_the_spread_of_independent_ensembles():
    depth, x0, r, noise = 5.0, 3.1, 200, 0.15
    expected = _linear_phi_sigma(x0, noise / math.sqrt(r), depth)
    rng = np.random.default_rng(12)
    clean = _gauss_cones(x0)
    phis, boots = [], []
    for e in range(80):
        prof = clean + noise * rng.standard_normal((r, X.size))
        cone = light_cone_angle(prof, X, depth, seed=e, n_bootstrap=100 if e < 8 else 0)
        assert cone.status == "two_peaks"
        phis.append(cone.phi)
        if e < 8:
            boots.append(cone.bootstrap_std)
            assert cone.phi_error == pytest.approx(math.hypot(cone.bootstrap_std, cone.resolution))
    spread = float(np.std(phis, ddof=1))
    # 80 ensembles give the spread to 8 % (1 sigma); 8 x 100 resamples the bootstrap mean to
    # about 4 %; the linear propagation is exact to first order in the noise (small here).
    assert spread == pytest.approx(expected, rel=0.3)
    assert float(np.mean(boots)) == pytest.approx(expected, rel=0.3)
    assert float(np.mean(boots)) == pytest.approx(spread, rel=0.3)


def test_single_peak_fraction_counts_bootstrap_resamples():
    prof = -parabola(0.7)
    noisy = prof + 0.01 * np.random.default_rng(1).standard_normal((50, X.size))
    cone = light_cone_angle(noisy, X, 5.0, seed=3, n_bootstrap=20)
    assert cone.status == "single_peak" and cone.single_peak_fraction == 1.0
    assert cone.n_bootstrap == 20 and cone.bootstrap_std > 0.0
    two = light_cone_angle(noisy - parabola(-4.0) - parabola(4.0) - prof, X, 5.0, seed=3,
                           n_bootstrap=20)  # fmt: skip
    assert two.status == "two_peaks" and two.single_peak_fraction == 0.0


# ------------------------------------------------------------------------------ several depths
def _depth_profiles(x_peaks, r=3, sign=-1.0):
    return np.stack([sign * (parabola(-xp) + parabola(xp)) for xp in x_peaks])[None].repeat(r, 0)


def test_depth_fit_and_its_errors_by_hand_without_bootstrap():
    depths = np.array([3.0, 5.0, 7.0, 9.0])
    # Off-grid peaks that are not exactly on a line: x = 0.6 d + e.
    e = np.array([0.07, -0.11, 0.13, -0.04])
    xp = 0.6 * depths + e
    fit = light_cone_depths(_depth_profiles(xp), X, depths, n_bootstrap=0)
    assert fit.status == ("two_peaks",) * 4 and fit.used.all()
    np.testing.assert_allclose(fit.x_peak, xp, atol=1e-12)
    np.testing.assert_allclose(fit.phi_by_depth, np.degrees(np.arctan(xp / depths)), atol=1e-10)
    q = H / math.sqrt(12)
    np.testing.assert_allclose(fit.x_peak_error, q, rtol=1e-12)
    # Equal weights: least squares through the origin.
    s = float(np.sum(depths * xp) / np.sum(depths**2))
    assert fit.slope == pytest.approx(s, rel=1e-12)
    assert fit.phi == pytest.approx(deg_atan(s), abs=1e-10)
    assert fit.slope_resolution == pytest.approx(q / math.sqrt(np.sum(depths**2)), rel=1e-12)
    assert fit.slope_bootstrap_std == 0.0 and fit.slope_error == fit.slope_resolution
    # d atan(s) = ds / (1 + s^2).
    assert fit.phi_error == pytest.approx(math.degrees(fit.slope_error / (1 + s * s)), rel=1e-12)
    chi2 = float(np.sum((xp - s * depths) ** 2) / q**2 / (depths.size - 1))
    assert fit.chi2_dof == pytest.approx(chi2, rel=1e-10)
    assert fit.n_realisations.tolist() == [3, 3, 3, 3] and fit.statistic == "mean"
    assert fit.n_bootstrap == 0
    np.testing.assert_array_equal(fit.depths, depths)


def test_depth_fit_weights_noisier_depths_less():
    depths = np.array([2.0, 4.0, 6.0, 8.0])
    xp = 0.7 * depths + np.array([0.05, -0.1, 0.08, 0.0])
    noise = np.array([0.02, 0.02, 1.0, 0.02])  # the third depth is fifty times noisier
    rng = np.random.default_rng(4)
    prof = _depth_profiles(xp, r=60) + noise[None, :, None] * rng.standard_normal((60, 4, X.size))
    fit = light_cone_depths(prof, X, depths, seed=1, n_bootstrap=40)
    assert fit.used.all()
    q = H / math.sqrt(12)
    err = fit.x_peak_error
    assert np.all(err >= q) and err[2] > 1.2 * max(err[0], err[1], err[3])
    # The fit is the weighted line through the origin with w = 1 / x_err^2; its resolution part
    # propagates q through the same weights; the errors add in quadrature.
    w = 1.0 / err**2
    s = float(np.sum(w * depths * fit.x_peak) / np.sum(w * depths**2))
    assert fit.slope == pytest.approx(s, rel=1e-12)
    s_res = q * math.sqrt(np.sum(w**2 * depths**2)) / np.sum(w * depths**2)
    assert fit.slope_resolution == pytest.approx(s_res, rel=1e-12)
    assert fit.slope_error == pytest.approx(math.hypot(fit.slope_bootstrap_std, s_res), rel=1e-12)
    assert fit.slope_bootstrap_std > 0
    assert fit.phi_error == pytest.approx(math.degrees(fit.slope_error / (1 + s * s)), rel=1e-12)
    chi2 = float(np.sum(w * (fit.x_peak - s * depths) ** 2) / 3)
    assert fit.chi2_dof == pytest.approx(chi2, rel=1e-10)


def test_depth_fit_orientation_edge_and_window():
    depths = np.array([3.0, 6.0, 12.0])
    # At depth 12 the cones (x = 9.6) lie beyond 0.8 of the half-range 10: "near_edge".
    xp = 0.8 * depths
    fit = light_cone_depths(_depth_profiles(xp, sign=1.0), X, depths, n_bootstrap=0)
    assert fit.status == ("two_peaks", "two_peaks", "near_edge")
    assert fit.used.tolist() == [True, True, False]
    assert fit.slope == pytest.approx(0.8, abs=1e-12)
    # edge_fraction = 1 keeps it.
    whole = light_cone_depths(
        _depth_profiles(xp, sign=1.0), X, depths, n_bootstrap=0, edge_fraction=1.0
    )
    assert whole.used.all() and whole.slope == pytest.approx(0.8, abs=1e-12)
    # Explicit orientation: dips found with "negative" on a positive-sum profile (bumps at
    # 0.35 d, dips at d, at least two half-widths apart).
    prof = np.stack(
        [parabola(-0.35 * d, 3.0) + parabola(0.35 * d, 3.0) - parabola(-d) - parabola(d)
         for d in (6.0, 7.5)]
    )[None].repeat(3, 0)  # fmt: skip
    neg = light_cone_depths(prof, X, [6.0, 7.5], n_bootstrap=0, orientation="negative")
    pos = light_cone_depths(prof, X, [6.0, 7.5], n_bootstrap=0, orientation="positive")
    auto = light_cone_depths(prof, X, [6.0, 7.5], n_bootstrap=0)
    assert neg.slope == pytest.approx(1.0, abs=1e-12)
    assert pos.slope == pytest.approx(0.35, abs=1e-12)
    assert auto.slope == pos.slope
    # A central window scaled by each depth: a wide central peak skipped at both depths.
    prof = np.stack([-(parabola(0.0, 3.0) + parabola(-0.6 * d) + parabola(0.6 * d))
                     for d in (6.0, 9.0)])[None].repeat(3, 0)  # fmt: skip
    win = light_cone_depths(prof, X, [6.0, 9.0], n_bootstrap=0, central_window=0.25)
    assert win.status == ("two_peaks", "two_peaks")
    assert win.slope == pytest.approx(0.6, abs=1e-12)


# ------------------------------------------------------------------------------ tails
def test_response_tail_on_a_known_pareto_sample():
    # Per-realisation magnitudes sum |G| dx: profiles that are constant c_i over the bins, so
    # the magnitude is c_i * nbins * h exactly. c_i Pareto with exponent 1.5 (mean exists,
    # variance does not).
    rng = np.random.default_rng(8)
    r = 2500
    c = (1.0 - rng.random(r)) ** (-1.0 / 1.5)
    prof = c[:, None] * np.ones((r, X.size))
    tail = response_tail(prof, H)
    m = np.sort(c * X.size * H)[::-1]
    k = round(math.sqrt(r))
    hill = 1.0 / np.mean(np.log(m[:k] / m[k]))
    assert tail.k == k
    assert tail.alpha == pytest.approx(hill, rel=1e-9)
    # Hill's estimator has relative standard error 1 / sqrt(k) = 2 %: within 10 % of 1.5.
    assert tail.alpha == pytest.approx(1.5, rel=0.1)
    top = m[: max(1, round(0.01 * r))].sum() / m.sum()
    assert tail.top_share == pytest.approx(top, rel=1e-9)
    assert tail.dominated  # exponent below 2
    # A thin tail (exponent 4): not dominated, and the criterion names both limits.
    c4 = (1.0 - rng.random(r)) ** (-1.0 / 4.0)
    thin = response_tail(c4[:, None] * np.ones((r, X.size)), H)
    assert thin.alpha == pytest.approx(4.0, rel=0.15) and not thin.dominated
    assert thin.n == r and thin.top_fraction == 0.01
    assert "0.5" in thin.criterion and "< 2" in thin.criterion


# ------------------------------------------------------------------------------ edge cases
def test_component_choice_nan_refusal_and_small_positive_profiles():
    prof = -(parabola(-2.6) + parabola(3.675))
    expected = deg_atan((2.6 + 3.675) / 2 / 5.0)
    # (R, nbins, 2): G_y by default, G_x with component=0 (here a different cone).
    other = -(parabola(-1.3) + parabola(1.3))
    stacked = np.stack([rows(other), rows(prof)], axis=-1)
    assert light_cone_angle(stacked, X, 5.0, n_bootstrap=0).phi == pytest.approx(expected)
    assert light_cone_angle(stacked, X, 5.0, n_bootstrap=0, component=0).phi == pytest.approx(
        deg_atan(1.3 / 5.0)
    )
    # A failed realisation must not reach the estimator as NaN (it is refused, loudly).
    with_nan = rows(prof, 4)
    with_nan[1] = np.nan
    with pytest.raises(ValueError, match="finite"):
        light_cone_angle(with_nan, X, 5.0, n_bootstrap=0)
    # "auto" orientation follows the sign of the sum, however small the profile.
    tiny = 1e-3 * (parabola(-2.6) + parabola(3.675))
    assert light_cone_angle(rows(tiny), X, 5.0, n_bootstrap=0).phi == pytest.approx(expected)


def test_bootstrap_draws_every_realisation():
    # Two realisations with different cones: resamples must mix both (a bootstrap that never
    # draws row 0 would always return the second one and a zero spread).
    two = np.stack([-(parabola(-2.6) + parabola(2.6)), -(parabola(-3.6) + parabola(3.6))])
    cone = light_cone_angle(two, X, 5.0, seed=1, n_bootstrap=40)
    assert cone.bootstrap_std > 0.5
    prof = two[:, None, :].repeat(2, axis=1)
    fit = light_cone_depths(prof, X, [5.0, 6.0], seed=1, n_bootstrap=40)
    assert fit.slope_bootstrap_std > 0.05 and np.all(fit.x_peak_error > H / math.sqrt(12) + 0.1)


def test_depth_fit_continues_after_a_depth_with_too_few_realisations():
    depths = np.array([3.0, 6.0, 9.0])
    prof = _depth_profiles(0.5 * depths, r=4)
    prof[1:, 0] = np.nan  # one realisation at the first depth only
    fit = light_cone_depths(prof, X, depths, n_bootstrap=0)
    assert fit.status == ("too_few_realisations", "two_peaks", "two_peaks")
    assert fit.slope == pytest.approx(0.5, abs=1e-12)
    # (R, D, nbins, 2): G_y by default.
    stacked = np.stack([np.zeros_like(prof), prof], axis=-1)
    assert light_cone_depths(stacked, X, depths, n_bootstrap=0).slope == fit.slope


def test_response_tail_options_and_components():
    rng = np.random.default_rng(2)
    r = 900
    c = (1.0 - rng.random(r)) ** (-1.0 / 1.5)
    prof = c[:, None] * np.ones((r, X.size))
    m = np.sort(c * X.size * H)[::-1]
    tail = response_tail(prof, H, k=10, top_fraction=0.05)
    assert tail.k == 10
    assert tail.alpha == pytest.approx(1.0 / np.mean(np.log(m[:10] / m[10])), rel=1e-9)
    assert tail.alpha_error == pytest.approx(tail.alpha / math.sqrt(10), rel=1e-12)
    assert tail.top_share == pytest.approx(m[:45].sum() / m.sum(), rel=1e-9)
    assert tail.rule == "k given" and "5%" in tail.criterion
    # (R, nbins, 2): the G_y component by default, G_x on request.
    stacked = np.stack([np.ones_like(prof), prof], axis=-1)
    assert response_tail(stacked, H, k=10).alpha == pytest.approx(tail.alpha)
    with pytest.raises(ValueError, match="values are all equal"):
        response_tail(stacked, H, k=10, component=0)


def test_mean_and_median_profiles_differ_where_one_realisation_is_off():
    # Two realisations with cones at +-2.6 and one at +-3.6: the bin-wise median is the first
    # profile exactly (peaks at 2.6), the mean is not (its peaks move out by ~0.1).
    prof = np.stack([-(parabola(-2.6) + parabola(2.6))] * 2 + [-(parabola(-3.6) + parabola(3.6))])
    median = light_cone_angle(prof, X, 5.0, n_bootstrap=0, statistic="median")
    mean = light_cone_angle(prof, X, 5.0, n_bootstrap=0)
    assert median.x_right == pytest.approx(2.6, abs=1e-12)
    assert mean.x_right > 2.65
    by_depth = prof[:, None, :].repeat(2, axis=1)
    fit_median = light_cone_depths(by_depth, X, [5.0, 6.0], n_bootstrap=0, statistic="median")
    fit_mean = light_cone_depths(by_depth, X, [5.0, 6.0], n_bootstrap=0)
    np.testing.assert_allclose(fit_median.x_peak, 2.6, atol=1e-12)
    assert np.all(fit_mean.x_peak > 2.65)
    assert fit_mean.statistic == "mean" and fit_median.statistic == "median"
