"""Density of states of D = M M^T."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic import ContactNetwork, RankDeterminationError, dynamical_matrix
from isostatic.observables.spectrum import density_of_states

H3 = np.sqrt(3.0) / 2


def ring(n: int) -> ContactNetwork:
    """n beads on a periodic line, nearest-neighbour contacts along x."""
    pos = np.column_stack([np.arange(n) + 0.5, np.full(n, 2.0)])
    contacts = np.column_stack([np.arange(n), (np.arange(n) + 1) % n])
    return ContactNetwork(
        pos, np.full(n, 0.5), contacts, box=(float(n), 10.0), periodic=(True, False)
    )


def square_lattice(width: int, height: int) -> ContactNetwork:
    pos = np.array([(c, r) for r in range(height) for c in range(width)], dtype=float)
    contacts = []
    for r in range(height):
        for c in range(width):
            i = r * width + c
            contacts += [(i, r * width + (c + 1) % width), (i, ((r + 1) % height) * width + c)]
    return ContactNetwork(
        pos, np.full(len(pos), 0.5), np.array(contacts), box=(width, height), periodic=(True, True)
    )


def triangular_lattice(width: int, rows: int) -> ContactNetwork:
    pos = np.array(
        [(c + 0.5 * (r % 2), H3 * r) for r in range(rows) for c in range(width)], dtype=float
    )
    contacts = []
    for r in range(rows):
        for c in range(width):
            i = r * width + c
            contacts.append((i, r * width + (c + 1) % width))
            for cu in (c - 1, c) if r % 2 == 0 else (c, c + 1):
                contacts.append((i, ((r + 1) % rows) * width + cu % width))
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.5),
        np.array(contacts),
        box=(width, H3 * rows),
        periodic=(True, True),
    )


def diagonal_lattice_on_floor(width: int, height: int, noise: float, seed: int):
    s = 1 / np.sqrt(2)
    rows = height + 1
    pos = np.array([(2 * s * c + s * (r % 2), s * r) for r in range(rows) for c in range(width)])
    pos += noise * np.random.default_rng(seed).normal(size=pos.shape)
    contacts = []
    for r in range(1, rows):
        for c in range(width):
            for cb in (c, c + 1) if r % 2 else (c - 1, c):
                contacts.append((r * width + c, (r - 1) * width + cb % width))
    fixed = np.zeros(len(pos), bool)
    fixed[:width] = True
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.5),
        np.array(contacts),
        box=(2 * s * width, s * rows + 2),
        periodic=(True, False),
        fixed=fixed,
    )


def test_ring_spectrum_closed_form():
    n = 12
    dos = density_of_states(ring(n), bins=10)
    expected = np.sort(np.concatenate([4 * np.sin(np.pi * np.arange(n) / n) ** 2, np.zeros(n)]))
    np.testing.assert_allclose(dos.eigenvalues, expected, atol=1e-12)
    assert dos.n_modes == 2 * n
    assert dos.n_zero_modes == n + 1  # n transverse modes and one translation along x
    np.testing.assert_allclose(dos.frequencies, np.sqrt(dos.eigenvalues))
    np.testing.assert_allclose(np.sum(dos.density * np.diff(dos.bin_edges)), 1.0)
    assert dos.counts[0] >= n + 1


def test_square_lattice_floppy_modes():
    w, h = 6, 5
    dos = density_of_states(square_lattice(w, h), bins=20)
    p, q = np.meshgrid(np.arange(w), np.arange(h), indexing="ij")
    expected = np.sort(
        np.concatenate(
            [4 * np.sin(np.pi * p.ravel() / w) ** 2, 4 * np.sin(np.pi * q.ravel() / h) ** 2]
        )
    )
    np.testing.assert_allclose(dos.eigenvalues, expected, atol=1e-12)
    assert dos.n_zero_modes == w + h  # one floppy row/column shear per line of the lattice


def test_triangular_lattice_matches_bloch_spectrum():
    w, rows = 6, 4
    dos = density_of_states(triangular_lattice(w, rows), bins=30)
    directions = np.array([[1.0, 0.0], [0.5, H3], [-0.5, H3]])
    eig = []
    for p in range(w):
        for q in range(rows):
            k = np.array([2 * np.pi * p / w, 4 * np.pi * q / (rows * np.sqrt(3.0))])
            dk = sum(2 * (1 - np.cos(k @ d)) * np.outer(d, d) for d in directions)
            eig.extend(np.linalg.eigvalsh(dk))
    np.testing.assert_allclose(dos.eigenvalues, np.sort(eig), atol=1e-10)
    assert dos.n_zero_modes == 2  # rigid translations
    np.testing.assert_allclose(np.sum(dos.density) * (dos.bin_edges[1] - dos.bin_edges[0]), 1.0)


def test_trace_and_independent_eigvalsh_on_network_with_cut_ends():
    net = diagonal_lattice_on_floor(6, 5, noise=0.05, seed=2)
    rng = np.random.default_rng(3)
    ends = np.ones((net.n_contacts, 2), bool)
    ends[rng.choice(net.n_contacts, 5, replace=False), 0] = False
    net = net.replace(end_active=ends)
    dos = density_of_states(net, bins=25)
    active_free_ends = sum(
        np.count_nonzero(ends[:, e] & ~net.fixed[net.contacts[:, e]]) for e in (0, 1)
    )
    np.testing.assert_allclose(dos.eigenvalues.sum(), active_free_ends, rtol=1e-12)
    ref = np.linalg.eigvalsh(dynamical_matrix(net).toarray())
    np.testing.assert_allclose(dos.eigenvalues, np.clip(ref, 0, None), atol=1e-12)


def test_isostatic_network_minus_contacts_has_that_many_zero_modes():
    net = diagonal_lattice_on_floor(6, 5, noise=0.05, seed=4)
    assert density_of_states(net).n_zero_modes == 0
    keep = np.sort(
        np.random.default_rng(5).choice(net.n_contacts, net.n_contacts - 3, replace=False)
    )
    cut = net.replace(contacts=net.contacts[keep], end_active=None)
    dos = density_of_states(cut)
    assert dos.n_zero_modes == 3
    assert np.all(dos.eigenvalues[:3] == 0) and dos.eigenvalues[3] > 1e-6


def test_omega_max_and_limits():
    net = ring(10)
    dos = density_of_states(net, bins=8, omega_max=1.0)
    assert dos.bin_edges[-1] == 1.0
    below = np.count_nonzero(dos.frequencies <= 1.0)
    np.testing.assert_allclose(np.sum(dos.density) * 1.0 / 8 * dos.n_modes, below)
    with pytest.raises(ValueError, match="max_rows"):
        density_of_states(net, max_rows=10)
    assert density_of_states(net, max_rows=10, force=True).n_modes == 20
    with pytest.raises(ValueError, match="bins"):
        density_of_states(net, bins=0)


@pytest.mark.parametrize(("height", "zero_modes"), [(0.0, 1), (1e-3, 0), (1e-10, None)])
def test_zero_mode_tolerance_and_ambiguity(height, zero_modes):
    # A free bead between two fixed ones: its vertical stiffness vanishes as the bonds align.
    net = ContactNetwork(
        [[-1.0, 0.0], [0.0, height], [1.0, 0.0]],
        [0.5, 0.5, 0.5],
        [[1, 0], [1, 2]],
        fixed=[True, False, True],
    )
    if zero_modes is None:
        with pytest.raises(RankDeterminationError, match="ambiguous"):
            density_of_states(net)
    else:
        assert density_of_states(net).n_zero_modes == zero_modes
