"""Coarse-grained and region-averaged stress."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic import ContactNetwork, contact_matrix
from isostatic.observables.stress import chord_length, coarse_grained_stress, region_average_stress
from networks import dense_forces

H3 = np.sqrt(3.0) / 2


def triangular_lattice(width: int, rows: int, *, floor: bool, noise: float = 0.0, seed: int = 0):
    """Triangular lattice, spacing 1, radii 1/2, periodic in x (and in y unless ``floor``).

    With ``floor`` row 0 is fixed and the top row has no bonds above it (a hyperstatic pack on a
    floor); otherwise the lattice is periodic in y too (``rows`` even).
    """
    pos = np.array(
        [(c + 0.5 * (r % 2), H3 * r) for r in range(rows) for c in range(width)], dtype=float
    )
    if noise:
        pos += noise * np.random.default_rng(seed).normal(size=pos.shape)
    contacts = []
    for r in range(rows):
        for c in range(width):
            i = r * width + c
            if not (floor and r == 0):
                contacts.append((i, r * width + (c + 1) % width))
            if floor and r == rows - 1:
                continue
            up = (c - 1, c) if r % 2 == 0 else (c, c + 1)
            for cu in up:
                contacts.append((i, ((r + 1) % rows) * width + cu % width))
    fixed = np.zeros(len(pos), bool)
    if floor:
        fixed[:width] = True
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.5),
        np.array(contacts),
        box=(float(width), H3 * rows + (2.0 if floor else 0.0)),
        periodic=(True, not floor),
        fixed=fixed,
    )


# ---------------------------------------------------------------------------- chord lengths
def test_chord_length_matches_brute_force_quadrature():
    rng = np.random.default_rng(0)
    m = 100
    a = rng.uniform(-2, 2, size=(m, 2))
    b = a + rng.uniform(-2, 2, size=(m, 2))
    c = rng.uniform(-2, 2, size=(m, 2))
    w = 1.3
    exact = chord_length(c, a, b, w)
    s = (np.arange(100_000) + 0.5) / 100_000
    for k in range(m):
        pts = a[k] + s[:, None] * (b[k] - a[k])
        inside = np.hypot(*(pts - c[k]).T) < w
        brute = inside.mean() * np.hypot(*(b[k] - a[k]))
        assert abs(exact[k] - brute) < 1e-4
    assert np.count_nonzero(exact) > 20  # the sample exercises real intersections
    # Limits: segment through the centre, tangent, and entirely inside.
    np.testing.assert_allclose(chord_length([0, 0], [-5, 0], [5, 0], 2.0), 4.0)
    np.testing.assert_allclose(chord_length([0, 0], [-5, 2], [5, 2], 2.0), 0.0)
    np.testing.assert_allclose(
        chord_length([0, 0], [-0.5, 0.1], [0.3, -0.2], 2.0), np.hypot(0.8, 0.3)
    )


def test_coarse_grained_stress_single_contact_through_periodic_edge():
    # One contact crossing x = 0 of a periodic box; compare with brute-force kernel quadrature.
    box = (6.0, 5.0)
    net = ContactNetwork(
        [[5.7, 2.0], [0.5, 2.6]], [0.5, 0.5], [[0, 1]], box=box, periodic=(True, True)
    )
    f = np.array([1.7])
    w = 0.9
    pts = np.array([[0.1, 2.2], [5.9, 2.3], [6.3, 2.2], [-5.9, 2.2], [3.0, 2.0], [0.2, 7.3]])
    sig = coarse_grained_stress(net, f, pts, w)
    vec = net.contact_vectors()[0]
    n = vec / np.hypot(*vec)
    s = (np.arange(100_000) + 0.5) / 100_000
    seg = net.positions[0] + s[:, None] * vec
    for p, sp in zip(pts, sig, strict=True):
        total = 0.0
        for ix in (-2, -1, 0, 1, 2):
            for iy in (-1, 0, 1):
                d = seg + np.array([ix * box[0], iy * box[1]]) - p
                total += np.mean(np.hypot(d[:, 0], d[:, 1]) < w) / (np.pi * w * w)
        expected = f[0] * np.hypot(*vec) * np.outer(n, n) * total
        np.testing.assert_allclose(sp, expected, atol=2e-4)
    # Points that differ by a box vector see the same stress; the far point sees none.
    np.testing.assert_allclose(sig[0], sig[2], atol=1e-14)
    np.testing.assert_allclose(sig[0], sig[3], atol=1e-14)
    assert np.all(sig[4] == 0)
    assert np.any(sig[5] != 0)


# ---------------------------------------------------------------------------- physics checks
@pytest.mark.parametrize("force", [(0.0, -1.0), (0.3, -1.0)])
def test_line_integral_of_stress_equals_transmitted_force(force):
    width, rows = 8, 7
    net = triangular_lattice(width, rows, floor=True, noise=0.06, seed=1)
    assert net.n_contacts > 2 * (~net.fixed).sum()  # hyperstatic: min-norm forces
    bead = (rows - 1) * width + 3
    applied = np.zeros((net.n_beads, 2))
    applied[bead] = force
    f = dense_forces(net, applied)
    w = 1.0
    dx = 0.01
    xs = (np.arange(int(width / dx)) + 0.5) * dx
    for y0 in (2.3, 2.9, 3.6):  # [y0 - w, y0 + w] lies between floor centres and the forced bead
        pts = np.column_stack([xs, np.full_like(xs, y0)])
        sig = coarse_grained_stress(net, f, pts, w)
        np.testing.assert_array_equal(sig[:, 0, 1], sig[:, 1, 0])
        line = sig.sum(axis=0) * dx
        np.testing.assert_allclose(line[1, 1], -force[1], atol=2e-3)
        np.testing.assert_allclose(line[0, 1], -force[0], atol=2e-3)
    # Stacked forces.
    both = coarse_grained_stress(net, np.stack([f, -2 * f]), pts[::50], w)
    np.testing.assert_allclose(both[1], -2 * coarse_grained_stress(net, f, pts[::50], w))


def test_uniform_compression_of_triangular_lattice():
    width, rows = 10, 8
    net = triangular_lattice(width, rows, floor=False)
    f = np.ones(net.n_contacts)  # a self-stress: every bead is balanced by symmetry
    assert np.max(np.abs(contact_matrix(net) @ f)) < 1e-12
    expected = np.sqrt(3.0) * np.eye(2)  # 3 bonds per bead, sum n n = 3/2 I, area sqrt3/2
    for weighting in ("point", "segment"):
        full = region_average_stress(net, f, (0, net.box[0], 0, net.box[1]), weighting=weighting)
        np.testing.assert_allclose(full, expected, atol=1e-12)
    # The kernel integrates to 1, so the box average of the coarse-grained field is exact.
    nx, ny = 80, 64
    gx = (np.arange(nx) + 0.5) * net.box[0] / nx
    gy = (np.arange(ny) + 0.5) * net.box[1] / ny
    grid = np.column_stack([np.repeat(gx, ny), np.tile(gy, nx)])
    sig = coarse_grained_stress(net, f, grid, 2.5)
    np.testing.assert_allclose(sig.mean(axis=0), expected, atol=5e-3)
    # Pointwise it is uniform up to the lattice's discreteness (measured: 4.8% at w = 2.5).
    np.testing.assert_allclose(sig, np.broadcast_to(expected, sig.shape), atol=0.07 * np.sqrt(3))


def test_region_average_of_hand_configuration():
    pos = [[0, 0], [1, 0], [5, 0], [5, 1], [9.5, 3], [0.5, 3]]
    net = ContactNetwork(
        pos, np.full(6, 0.5), [[0, 1], [2, 3], [4, 5]], box=(10.0, 10.0), periodic=(True, False)
    )
    f = np.array([2.0, 3.0, 1.0])
    sxx = np.array([[1.0, 0], [0, 0]])
    syy = np.array([[0, 0], [0, 1.0]])
    r = region_average_stress
    np.testing.assert_allclose(r(net, f, (0.25, 2, -1, 1)), 2 * sxx / 3.5)
    np.testing.assert_allclose(
        r(net, f, (0.25, 2, -1, 1), weighting="segment"), 2 * 0.75 * sxx / 3.5
    )
    np.testing.assert_allclose(r(net, f, (4.5, 6, 0.25, 0.5)), 0 * syy)
    np.testing.assert_allclose(
        r(net, f, (4.5, 6, 0.25, 0.5), weighting="segment"), 3 * 0.25 * syy / (1.5 * 0.25)
    )
    # The third contact crosses the periodic edge x = 10 = 0; its contact point is at x = 10.
    np.testing.assert_allclose(r(net, f, (9.0, 10.0, 2, 4)), 0 * sxx)
    np.testing.assert_allclose(r(net, f, (9.0, 10.0, 2, 4), weighting="segment"), 0.5 * sxx / 2)
    np.testing.assert_allclose(r(net, f, (9.75, 10.25, 2, 4)), sxx / 1.0)
    np.testing.assert_allclose(r(net, f, (-0.25, 0.25, 2, 4), weighting="segment"), 0.5 * sxx)
    stacked = r(net, np.stack([f, 2 * f]), (0.25, 2, -1, 1))
    np.testing.assert_allclose(stacked[1], 4 * sxx / 3.5)
    with pytest.raises(ValueError, match="region"):
        r(net, f, (1, 0, 0, 1))
    with pytest.raises(ValueError, match="exceeds"):
        r(net, f, (0, 11, 0, 1))


def test_coarse_grained_stress_rejects_bad_input():
    net = triangular_lattice(4, 4, floor=False)
    f = np.ones(net.n_contacts)
    with pytest.raises(ValueError, match="width"):
        coarse_grained_stress(net, f, [[0.0, 0.0]], 0.0)
    with pytest.raises(ValueError, match="forces"):
        coarse_grained_stress(net, f[:-1], [[0.0, 0.0]], 1.0)
    with pytest.raises(ValueError, match="points"):
        coarse_grained_stress(net, f, [0.0, 0.0], 1.0)
