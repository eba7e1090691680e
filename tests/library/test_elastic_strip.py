"""The elastic strip of paper App. C, checked against the equations it must satisfy.

None of these tests reuses the mode algebra: they check equilibrium, the boundary, continuity and
jump conditions, symmetry, Hooke's law and the uniform-load limit directly on `stress` and
`displacement`.
"""

from __future__ import annotations

import numpy as np
import pytest

from isostatic.observables.elastic_strip import default_modes, disk_average, elastic_strip

W, H, S = 22.0, 22.0, 0.5


@pytest.fixture(scope="module", params=[0.9, 0.0, -0.5])
def strip(request):
    return elastic_strip(request.param, W, H, load_width=S)


def _bulk_points(rng, k, y_min=1.0):
    """Points away from the load line (|y| > y_min) and the walls."""
    x = rng.uniform(-W / 2, W / 2, k)
    y = rng.uniform(y_min, H / 2 - 0.5, k) * rng.choice([-1.0, 1.0], k)
    return np.column_stack([x, y])


def test_bulk_equilibrium(strip):
    # div sigma = 0 by central differences (step 1e-3: truncation ~1e-7 of |sigma| ~ 1e-2).
    pts = _bulk_points(np.random.default_rng(1), 40)
    h = 1e-3
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    dsx = (strip.stress(pts + ex) - strip.stress(pts - ex)) / (2 * h)
    dsy = (strip.stress(pts + ey) - strip.stress(pts - ey)) / (2 * h)
    div = dsx[:, 0, :] + dsy[:, 1, :]
    # Each term is O(1e-2); truncation h^2 / 6 |d^3 sigma| and rounding eps |sigma| / h are tiny.
    terms = np.abs(dsx[:, 0, :]) + np.abs(dsy[:, 1, :])
    assert terms.max() > 1e-3
    assert np.abs(div).max() < 1e-6 * terms.max()


def test_walls_do_not_move(strip):
    x = np.linspace(-W / 2, W / 2, 57)
    for y in (-H / 2, H / 2):
        u = strip.displacement(np.column_stack([x, np.full_like(x, y)]))
        assert np.abs(u).max() < 1e-14
    # ... while the interior does (the test is not vacuous).
    assert np.abs(strip.displacement(np.array([[0.0, 0.0]]))).max() > 1e-3


def test_continuity_and_jump_across_load_line(strip):
    n = 2200
    x = -W / 2 + W * np.arange(n) / n
    eps = 1e-10
    below = np.column_stack([x, np.full(n, -eps)])
    above = np.column_stack([x, np.full(n, eps)])
    ub, ua = strip.displacement(below), strip.displacement(above)
    sb, sa = strip.stress(below), strip.stress(above)
    assert np.abs(ub - ua).max() < 1e-8
    assert np.abs(sb[:, 0, 1] - sa[:, 0, 1]).max() < 1e-8
    jump = sb[:, 1, 1] - sa[:, 1, 1]  # compression-positive: below minus above = p(x) >= 0
    # Rectangle rule on a periodic smooth integrand: exact to rounding.
    assert jump.sum() * W / n == pytest.approx(1.0, abs=1e-12)
    # The jump is the Gaussian line load itself (peak 1 / (sqrt(2 pi) s)).
    gauss = np.exp(-0.5 * (x / S) ** 2) / (np.sqrt(2 * np.pi) * S)
    assert np.abs(jump - gauss).max() < 1e-10  # peak 0.8; offsets of 1e-10 in y cost ~1e-11
    # Far from the source the line carries no load: sigma_yy is continuous there.
    far = np.abs(x) > 8 * S
    assert np.abs(jump[far]).max() < 1e-11


def test_sign_convention_compression_positive():
    strip = elastic_strip(0.3, W, H, load_width=S)
    # Below the load the strip is compressed, above it hangs from the ceiling (tension). Every
    # horizontal line below carries the part of the unit load that goes to the floor, every line
    # above minus the part held by the ceiling; the walls are mirror images, so both are 1/2.
    n = 1100
    x = -W / 2 + W * np.arange(n) / n
    for y, expected in ((-3.0, 0.5), (-9.0, 0.5), (3.0, -0.5), (9.0, -0.5)):
        s = strip.stress(np.column_stack([x, np.full(n, y)]))
        assert s[:, 1, 1].sum() * W / n == pytest.approx(expected, abs=1e-12)
        # and no net horizontal traction on any line (symmetric load)
        assert abs(s[:, 0, 1].sum() * W / n) < 1e-13
    assert strip.stress(np.array([[0.0, -1.0]]))[0, 1, 1] > 0
    assert strip.displacement(np.array([[0.0, 0.0]]))[0, 1] < 0


def test_symmetry_in_x(strip):
    pts = _bulk_points(np.random.default_rng(2), 30, y_min=0.1)
    mirror = pts * np.array([-1.0, 1.0])
    s, sm = strip.stress(pts), strip.stress(mirror)
    u, um = strip.displacement(pts), strip.displacement(mirror)
    tol = 1e-14
    assert np.abs(s[:, 0, 0] - sm[:, 0, 0]).max() < tol
    assert np.abs(s[:, 1, 1] - sm[:, 1, 1]).max() < tol
    assert np.abs(s[:, 0, 1] + sm[:, 0, 1]).max() < tol
    assert np.abs(u[:, 0] + um[:, 0]).max() < tol
    assert np.abs(u[:, 1] - um[:, 1]).max() < tol
    # periodic in x
    shifted = pts + np.array([W, 0.0])
    assert np.abs(strip.stress(shifted) - s).max() < 1e-13
    assert np.allclose(s, np.swapaxes(s, 1, 2))


def test_convergence_in_modes():
    nu = 0.9
    full = elastic_strip(nu, W, H, load_width=S)
    assert full.modes == default_modes(W, S) == 60
    pts = np.array([[0.0, -0.3], [2.0, 0.4], [5.0, -4.0], [-10.0, 7.0], [0.7, 0.0]])
    ref = full.stress(pts)
    errs = [
        np.abs(elastic_strip(nu, W, H, S, modes=m).stress(pts) - ref).max() for m in (5, 15, 30, 45)
    ]
    assert errs[0] > errs[1] > errs[2] > errs[3]
    # Off the line the modes decay like exp(-q |y|); on it (the last point) like the Gaussian,
    # exp(-(q_45 s)^2 / 2) ~ 1e-9.
    assert errs[3] < 1e-7
    # More modes than the default change nothing: the Gaussian factor is below 1e-16.
    more = elastic_strip(nu, W, H, S, modes=120).stress(pts)
    assert np.abs(more - ref).max() < 1e-14


def test_hookes_law_from_displacement(strip):
    # stress = lambda tr(e) I + 2 G e from finite-difference strain of `displacement`, G = 1.
    pts = _bulk_points(np.random.default_rng(3), 25)
    h = 1e-4
    ex, ey = np.array([h, 0.0]), np.array([0.0, h])
    dux = (strip.displacement(pts + ex) - strip.displacement(pts - ex)) / (2 * h)
    duy = (strip.displacement(pts + ey) - strip.displacement(pts - ey)) / (2 * h)
    exx, eyy = dux[:, 0], duy[:, 1]
    exy = 0.5 * (duy[:, 0] + dux[:, 1])
    nu = strip.nu
    k_mod, g_mod = (1 + nu) / (1 - nu), 1.0
    assert strip.bulk_modulus == pytest.approx(k_mod)
    lam = k_mod - g_mod
    tau = np.empty((pts.shape[0], 2, 2))
    tau[:, 0, 0] = lam * (exx + eyy) + 2 * exx
    tau[:, 1, 1] = lam * (exx + eyy) + 2 * eyy
    tau[:, 0, 1] = tau[:, 1, 0] = 2 * exy
    s = strip.stress(pts)
    assert np.abs(-tau - s).max() < 1e-7 * max(1.0, lam)


def test_uniform_load_limit_gives_poisson_ratio():
    for nu in (0.9, 0.25, -0.4):
        strip = elastic_strip(nu, W, H, load_width=50 * W)
        assert strip.modes == 0
        pts = _bulk_points(np.random.default_rng(4), 20)
        s = strip.stress(pts)
        np.testing.assert_allclose(s[:, 0, 0] / s[:, 1, 1], nu, rtol=1e-13)
        np.testing.assert_allclose(np.abs(s[:, 1, 1]), 0.5 / W, rtol=1e-13)
        assert np.abs(s[:, 0, 1]).max() == 0.0
    # A wide but not infinitely wide load tends to the same ratio.
    s = elastic_strip(0.9, W, H, load_width=3 * W).stress(np.array([[4.0, -5.0], [-7.0, 6.0]]))
    np.testing.assert_allclose(s[:, 0, 0] / s[:, 1, 1], 0.9, rtol=1e-6)


def test_disk_average_quadrature():
    # Exact for polynomials: mean of x^2 over a disk of radius r about 0 is r^2 / 4.
    pts = np.array([[0.0, 0.0], [1.0, 2.0]])
    r = 1.5
    avg = disk_average(lambda p: p[:, 0] ** 2, pts, r)
    np.testing.assert_allclose(avg, [r**2 / 4, 1.0 + r**2 / 4], rtol=1e-14)
    # The trace of the stress is harmonic off the load, so its disk mean is its centre value.
    strip = elastic_strip(0.9, W, H, load_width=S)
    centres = np.array([[8.0, 3.0], [-6.0, -5.0], [11.0, 1.5]])
    mean = strip.averaged_stress(centres, 4.0)
    trace = np.trace(mean, axis1=1, axis2=2)
    np.testing.assert_allclose(trace, np.trace(strip.stress(centres), axis1=1, axis2=2), rtol=1e-8)


def test_argument_validation():
    with pytest.raises(ValueError, match="nu"):
        elastic_strip(1.0, W, H)
    with pytest.raises(ValueError, match="nu"):
        elastic_strip(float("nan"), W, H)
    with pytest.raises(ValueError, match="width"):
        elastic_strip(0.5, -1.0, H)
    with pytest.raises(ValueError, match="height"):
        elastic_strip(0.5, W, float("inf"))
    with pytest.raises(ValueError, match="load_width"):
        elastic_strip(0.5, W, H, load_width=0.0)
    with pytest.raises(ValueError, match="modes"):
        elastic_strip(0.5, W, H, modes=-1)
    strip = elastic_strip(0.5, W, H)
    with pytest.raises(ValueError, match="points"):
        strip.stress(np.zeros((3, 3)))
    with pytest.raises(ValueError, match="points"):
        strip.displacement(np.array([[0.0, H]]))
    with pytest.raises(ValueError, match="radius"):
        strip.averaged_stress(np.array([[0.0, H / 2 - 1.0]]), 2.0)


def test_averaged_stress_matches_brute_force_quadrature():
    # Exact chord integrals + Gauss in y against a plain product quadrature of `stress`.
    strip = elastic_strip(0.9, W, H, load_width=S)
    clear = np.array([[8.0, 3.0], [-5.0, -6.0], [11.0, 1.5]])  # disks away from the source
    straddle = np.array([[2.0, 1.0], [0.0, 0.0]])  # disks over the loaded part of y = 0
    ref = disk_average(strip.stress, clear, 4.0, radial_nodes=40, angular_nodes=80)
    np.testing.assert_allclose(strip.averaged_stress(clear, 4.0), ref, rtol=0, atol=1e-13)
    # Brute force sees the jump of sigma_yy inside the disk and converges only algebraically
    # (relative error ~3e-4 at 120 x 240 nodes); the chord method integrates the jump exactly.
    ref = disk_average(strip.stress, straddle[:1], 4.0, radial_nodes=120, angular_nodes=240)
    got = strip.averaged_stress(straddle, 4.0)
    assert np.abs(got[:1] - ref).max() < 1e-3 * np.abs(got).max()
    # The disk centred on the source averages odd-in-y components to zero.
    assert np.abs(got[1]).max() < 1e-15
    # Spectral convergence in the number of Gauss nodes.
    fine = strip.averaged_stress(straddle, 4.0, nodes=64)
    assert np.abs(strip.averaged_stress(straddle, 4.0, nodes=16) - fine).max() < 1e-9
    assert np.abs(got - fine).max() < 1e-14
    # A disk under the load carries, on average, the compression of the column below it.
    assert strip.averaged_stress(np.array([[0.0, -5.0]]), 4.0)[0, 1, 1] > 0
