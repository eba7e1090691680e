"""Null-stress analysis: sampling rule, fits against known laws, zero-shear branches."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.observables.elastic_strip import elastic_strip
from isostatic.observables.null_stress import (
    fit_null_stress,
    sample_locations,
    stress_ratio_sample,
    stress_ratios,
    zero_shear_branches,
)

BOX = {"x_range": (-11.0, 11.0), "y_range": (-11.0, 11.0), "period": 22.0}


def _null_stress_field(eta):
    """A smooth stress field obeying sigma_xx = eta sigma_yy exactly (mu = 0)."""

    def field(p):
        x, y = p[:, 0], p[:, 1]
        syy = 1.0 + 0.6 * np.cos(2 * np.pi * x / 22.0) * np.exp(-np.abs(y) / 6.0)
        out = np.empty((p.shape[0], 2, 2))
        out[:, 1, 1] = syy
        out[:, 0, 0] = eta * syy
        out[:, 0, 1] = out[:, 1, 0] = 0.4 * np.sin(2 * np.pi * x / 22.0) * np.tanh(y)
        return out

    return field


def test_sampling_rule():
    w = 4.0
    pts = sample_locations(7, 3000, coarse_graining_radius=w, **BOX)
    assert pts.shape == (3000, 2)
    dx = pts[:, 0] - 22.0 * np.round(pts[:, 0] / 22.0)
    assert np.hypot(dx, pts[:, 1]).min() >= w + 1.0  # default: w + 1 from the source
    assert np.abs(pts[:, 1]).max() <= 11.0 - w  # default: w from floor and ceiling
    assert np.abs(pts[:, 0]).max() <= 11.0
    # the periodic image of the source at x = +-22 counts: a source at the window edge
    edge = sample_locations(7, 2000, source=(11.0, 0.0), coarse_graining_radius=w, **BOX)
    dxe = edge[:, 0] - 11.0
    dxe -= 22.0 * np.round(dxe / 22.0)
    assert np.hypot(dxe, edge[:, 1]).min() >= w + 1.0
    assert (np.abs(edge[:, 0]) < 1.0).sum() > 0  # the far side is sampled
    # reproducible from the seed, different for another seed
    np.testing.assert_array_equal(pts, sample_locations(7, 3000, coarse_graining_radius=w, **BOX))
    assert not np.array_equal(pts, sample_locations(8, 3000, coarse_graining_radius=w, **BOX))
    # uniform on the allowed region: the fraction near the source column matches its area
    strip = np.abs(pts[:, 0]) < 2.0
    area_allowed = 22.0 * 14.0 - np.pi * 5.0**2
    # |x| < 2 minus the part of the source disk in it: integral 2 sqrt(25 - x^2) dx on [-2, 2]
    excluded = 2.0 * (2.0 * math.sqrt(21.0) + 25.0 * math.asin(0.4))
    expected = (4.0 * 14.0 - excluded) / area_allowed
    assert abs(strip.mean() - expected) < 3 * math.sqrt(expected / 3000)


def test_sampling_rejects_impossible_regions():
    with pytest.raises(ValueError, match="wall_margin"):
        sample_locations(1, 10, x_range=(0, 10), y_range=(0, 6), coarse_graining_radius=3.0)
    with pytest.raises(ValueError, match="min_source_distance"):
        sample_locations(
            1, 10, x_range=(-1, 1), y_range=(-1, 1), wall_margin=0.0, min_source_distance=5.0
        )
    with pytest.raises(ValueError, match="n_points"):
        sample_locations(1, 0, **BOX)
    with pytest.raises(ValueError, match="x_range"):
        sample_locations(1, 5, x_range=(1.0, 1.0), y_range=(-11, 11))


def test_exact_null_stress_law_recovered():
    eta = 0.49
    smp = stress_ratio_sample(_null_stress_field(eta), 3, 500, **BOX)
    assert smp.n_dropped == 0  # sigma_yy >= 0.4 everywhere
    fit = fit_null_stress(smp.ratio_xx, smp.ratio_xy)
    assert fit.n == 500
    assert abs(fit.eta - eta) < 1e-12
    assert fit.relative_spread < 1e-12 and fit.max_relative_deviation < 1e-12
    assert abs(fit.mu_free_mu) < 1e-12 and abs(fit.mu_free_eta - eta) < 1e-12
    assert fit.speed_of_light == pytest.approx(0.7, abs=1e-12)
    assert fit.light_cone_angle == pytest.approx(math.degrees(math.atan(0.7)), abs=1e-10)
    branches = zero_shear_branches(smp.ratio_xx, smp.ratio_xy, tol=0.05)
    assert len(branches) == 1
    assert branches[0].median == pytest.approx(eta, abs=1e-12)


def test_noisy_fit_within_analytic_standard_error():
    rng = np.random.default_rng(11)
    n, eta, mu, noise = 400, 0.6, 0.3, 0.05
    rxy = rng.uniform(-0.5, 0.5, n)
    # mu = 0 law with noise: eta within 4 analytic standard errors noise / sqrt(n)
    rxx = eta + noise * rng.standard_normal(n)
    fit = fit_null_stress(rxx, rxy)
    se = noise / math.sqrt(n)
    assert abs(fit.eta - eta) < 4 * se
    assert fit.eta_stderr == pytest.approx(se, rel=0.15)  # sample std scatters ~1/sqrt(2n)
    assert fit.relative_spread == pytest.approx(noise / eta, rel=0.15)
    # d phi / d eta = 1 / (2 sqrt(eta) (1 + eta))
    dphi = math.degrees(se / (2 * math.sqrt(eta) * (1 + eta)))
    assert fit.light_cone_angle_stderr == pytest.approx(dphi, rel=0.15)
    assert abs(fit.light_cone_angle - math.degrees(math.atan(math.sqrt(eta)))) < 4 * dphi
    # mu-free law: sigma_xx / sigma_yy = mu sigma_xy / sigma_yy + eta, with OLS standard errors
    rxx = mu * rxy + eta + noise * rng.standard_normal(n)
    fit = fit_null_stress(rxx, rxy)
    sxx = float(((rxy - rxy.mean()) ** 2).sum())
    se_mu = noise / math.sqrt(sxx)
    se_eta = noise * math.sqrt(1 / n + rxy.mean() ** 2 / sxx)
    assert abs(fit.mu_free_mu - mu) < 4 * se_mu
    assert abs(fit.mu_free_eta - eta) < 4 * se_eta
    assert fit.mu_free_mu_stderr == pytest.approx(se_mu, rel=0.15)
    assert fit.mu_free_eta_stderr == pytest.approx(se_eta, rel=0.15)
    assert fit.residual_std == pytest.approx(noise, rel=0.15)


def test_drop_small_sigma_yy():
    rng = np.random.default_rng(5)
    sigma = rng.standard_normal((200, 2, 2))
    sigma[:, 1, 0] = sigma[:, 0, 1]
    sigma[:10, 1, 1] = 1e-6  # near-zero sigma_yy: ratios would be huge
    rxx, rxy, keep = stress_ratios(sigma, 0.01)
    expected = np.abs(sigma[:, 1, 1]) >= 0.01 * np.abs(sigma[:, 1, 1]).max()
    np.testing.assert_array_equal(keep, expected)
    assert not keep[:10].any()
    np.testing.assert_allclose(rxx, sigma[keep, 0, 0] / sigma[keep, 1, 1])
    np.testing.assert_allclose(rxy, sigma[keep, 0, 1] / sigma[keep, 1, 1])
    with pytest.raises(ValueError, match="min_sigma_yy_fraction"):
        stress_ratios(sigma, 1.0)
    with pytest.raises(ValueError, match="sigma"):
        stress_ratios(sigma[:, 0])


def test_elastic_strip_has_two_zero_shear_branches():
    # The paper's comparison: nu = 0.9, a 22 d x 22 d box, w = 4 d disks.
    strip = elastic_strip(0.9, 22.0, 22.0, load_width=0.5)
    w = 4.0
    smp = stress_ratio_sample(lambda p: strip.averaged_stress(p, w), 2, 800, **BOX)
    assert smp.n_dropped > 0  # the line y = 0 far from the source has sigma_yy ~ 0
    branches = zero_shear_branches(smp.ratio_xx, smp.ratio_xy, tol=0.1)
    assert len(branches) == 2
    low, high = branches
    # below/above the source (x = 0): ~0.3-0.4; half a period away (x = +-11): several
    assert 0.25 < low.minimum and low.maximum < 0.45
    assert high.minimum > 3.0
    # and the law sigma_xx = eta sigma_yy fails badly: the ratio spreads over a decade
    fit = fit_null_stress(smp.ratio_xx, smp.ratio_xy)
    assert fit.relative_spread > 0.5


def test_fit_validation():
    with pytest.raises(ValueError, match="at least 3"):
        fit_null_stress([1.0, 2.0], [0.1, 0.2])
    with pytest.raises(ValueError, match="ratio_xy is constant"):
        fit_null_stress([1.0, 2.0, 3.0], [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="finite"):
        fit_null_stress([1.0, np.nan, 3.0], [0.0, 0.1, 0.2])
    with pytest.raises(ValueError, match="gap_factor"):
        zero_shear_branches([1.0], [0.0], gap_factor=1.0)
    # a negative eta has no light cone
    fit = fit_null_stress([-0.5, -0.4, -0.6], [0.0, 0.1, 0.2])
    assert math.isnan(fit.light_cone_angle) and math.isnan(fit.speed_of_light)
