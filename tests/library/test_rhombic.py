"""Rhombic lattices: bond angle, isostatic count, a point load carried down the two bond lines."""

import numpy as np
import pytest

from isostatic.errors import InvalidArgumentError
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.solvers import solve_forces
from isostatic.observables.angles import contact_angles
from isostatic.packs.lattices import lattice
from isostatic.packs.rhombic import rhombic_lattice, rhombic_shape


@pytest.mark.parametrize("theta", [20.0, 30.0, 45.0, 60.0, 70.0])
def test_every_bond_makes_the_bond_angle_and_m_is_square(theta):
    net = rhombic_lattice(theta, 300)
    np.testing.assert_allclose(np.degrees(contact_angles(net)), theta, atol=1e-9)
    d = net.contact_vectors()
    np.testing.assert_allclose(np.hypot(d[:, 0], d[:, 1]), 1.0, atol=1e-12)
    m = contact_matrix(net).toarray()
    assert m.shape[0] == m.shape[1]
    assert np.linalg.matrix_rank(m) == m.shape[0]


def test_45_degrees_is_the_diagonal_lattice():
    rows, columns = rhombic_shape(45.0, 200)
    a = rhombic_lattice(45.0, 200)
    b = lattice("diagonal", rows=rows, columns=columns)
    np.testing.assert_allclose(a.positions, b.positions, atol=1e-12)
    np.testing.assert_array_equal(a.contacts, b.contacts)


@pytest.mark.parametrize("theta", [30.0, 55.0])
def test_a_top_load_travels_down_the_two_bond_lines(theta):
    net = rhombic_lattice(theta, 400, width=30.0)
    top = int(np.argmax(net.positions[:, 1] - 1e-6 * net.positions[:, 0]))
    load = np.zeros((net.positions.shape[0], 2))
    load[top, 1] = -1.0
    f = solve_forces(net, load).forces
    loaded = np.abs(f) > 1e-9
    # Each loaded contact lies on one of the two lines from the forced bead at +-theta.
    # Contact points by minimum image (a bond may cross the periodic edge).
    loc = net.positions[net.contacts[:, 0]] + 0.5 * net.contact_vectors()
    dx = loc[:, 0] - net.positions[top, 0]
    dx = dx - net.box[0] * np.round(dx / net.box[0])
    dy = net.positions[top, 1] - loc[:, 1]
    on_line = np.isclose(np.abs(dx), dy * np.tan(np.radians(theta)), atol=1e-6)
    # Above the depth where the two lines meet again across the periodic edge.
    near = dy * np.tan(np.radians(theta)) < 0.5 * net.box[0] - 0.5
    assert np.count_nonzero(loaded & near) >= 8
    assert np.all(on_line[loaded & near])
    # Vertical balance: every loaded row of bonds carries the unit load, 1/(2 cos theta) each.
    np.testing.assert_allclose(f[loaded], 1.0 / (2.0 * np.cos(np.radians(theta))), rtol=1e-9)


def test_disorder_is_seeded_and_bad_arguments_are_refused():
    a = rhombic_lattice(40.0, 200, 0.2, seed=3)
    b = rhombic_lattice(40.0, 200, 0.2, seed=3)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert abs(np.degrees(contact_angles(a)).mean() - 40.0) < 1.0
    with pytest.raises(InvalidArgumentError, match="bond_angle"):
        rhombic_lattice(85.0, 200)
    with pytest.raises(InvalidArgumentError, match="seed"):
        rhombic_lattice(40.0, 200, 0.2)
