"""Bad input to the engine gets the package's own error, naming the field (issue 13)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import isostatic as iso
from isostatic.floors.cuts import floor_cut

POS = [[0.0, 0.0], [1.0, 0.0], [0.5, 0.8]]
RADII = [0.5, 0.5, 0.5]
CONTACTS = [[0, 1], [1, 2]]


def _net(**changes):
    kwargs = dict(positions=POS, radii=RADII, contacts=CONTACTS, box=(4.0, 4.0))
    kwargs.update(changes)
    return iso.ContactNetwork(**kwargs)


@pytest.mark.parametrize(
    "periodic", ["no", "yes", "", (True,), (True, False, True), 1, None, (1, 0), ("no", "no")]
)
def test_periodic_must_be_two_bools(periodic):
    with pytest.raises(iso.NetworkValidationError, match="periodic"):
        _net(periodic=periodic)


def test_periodic_accepts_bools_and_numpy_bools():
    assert _net(periodic=(True, False)).periodic == (True, False)
    assert _net(periodic=np.array([False, True])).periodic == (False, True)
    assert _net(periodic=[np.bool_(True), np.bool_(True)]).periodic == (True, True)


@pytest.mark.parametrize(
    "box", [5.0, (1.0, 1.0, 1.0), (1.0,), "ab", (1.0, np.nan), (1.0, -1.0), (0.0, 1.0),
            ("a", 1.0), (True, 1.0), (1.0, np.inf)],
)  # fmt: skip
def test_box_must_be_two_finite_positive_lengths(box):
    with pytest.raises(iso.NetworkValidationError, match="box"):
        _net(box=box)


def test_box_accepts_arrays_and_none():
    assert _net(box=np.array([2.0, 3.0])).box == (2.0, 3.0)
    assert _net(box=None).box is None


@pytest.mark.parametrize(
    "contacts",
    [
        [["a", "b"]],
        "01",
        [[0, 1, 2]],
        [0, 1],
        [[0, 1], [1]],
        [[0.5, 1.0]],
        [[0, np.nan]],
        [[0, 1e300]],
        [[None, 1]],
    ],
)
def test_contacts_of_the_wrong_kind_are_refused_by_name(contacts):
    with pytest.raises(iso.NetworkValidationError, match="contacts"):
        _net(contacts=contacts)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("positions", "abc"),
        ("positions", [[0.0, "x"], [1.0, 0.0], [0.5, 0.8]]),
        ("positions", [[0.0, 0.0], [1.0]]),
        ("radii", ["r", "r", "r"]),
        ("fixed", ["no", "no", "no"]),
        ("fixed", [0.0, 1.0, 0.0]),
        ("fixed", [0, 2, 0]),
        ("end_active", [["yes", "no"], ["yes", "no"]]),
        ("info", ["not", "a", "mapping"]),
    ],
)
def test_other_fields_are_refused_by_name(field, value):
    with pytest.raises(iso.NetworkValidationError, match=field):
        _net(**{field: value})


def test_integer_zero_one_masks_are_still_accepted():
    net = _net(fixed=[0, 1, 0], end_active=[[1, 1], [1, 0]])
    assert net.fixed.tolist() == [False, True, False]
    assert net.end_active.tolist() == [[True, True], [True, False]]


def test_every_validation_error_is_a_package_error_and_a_value_error():
    with pytest.raises(iso.IsostaticError):
        _net(box=5.0)
    with pytest.raises(ValueError):
        _net(periodic="no")


# ----------------------------------------------------------------------------- floor_cut heights
def _jammed64():
    from isostatic.packs import jammed

    return jammed(64, 1.4, seed=3)


@pytest.fixture(scope="module")
def pack64():
    return _jammed64()


@pytest.mark.parametrize("k", [1e14, 1e15, 1e17, -3e16])
def test_floor_cut_at_a_huge_height_is_the_cut_at_its_remainder(pack64, k):
    ly = pack64.box[1]
    height = k + 0.3 * ly
    reduced = math.fmod(height, ly) % ly
    big = floor_cut(pack64, height)
    ref = floor_cut(pack64, reduced)
    assert 0.0 <= big.info["floor_height"] < ly
    assert big.info["floor_height"] == ref.info["floor_height"]
    assert big.info["boundary_beads"] == ref.info["boundary_beads"]
    assert 0 < len(big.info["boundary_beads"]) < pack64.n_beads // 4
    np.testing.assert_array_equal(big.positions, ref.positions)
    np.testing.assert_array_equal(big.end_active, ref.end_active)
    # The frame keeps its documented span: the floor line sits at the reduced height.
    assert big.positions[:, 1].max() <= reduced + ly + 1e-12


def test_floor_cut_heights_in_the_box_are_used_as_given(pack64):
    h = 0.25 * pack64.box[1]
    assert floor_cut(pack64, h).info["floor_height"] == h
    # One period up is the same line, reported at the same reduced height.
    up = floor_cut(pack64, h + pack64.box[1])
    assert up.info["boundary_beads"] == floor_cut(pack64, h).info["boundary_beads"]


@pytest.mark.parametrize("height", [np.nan, np.inf, -np.inf, "1.0x", None, True])
def test_floor_cut_rejects_non_finite_or_non_numeric_heights(pack64, height):
    with pytest.raises(iso.InvalidArgumentError, match="height"):
        floor_cut(pack64, height)


def test_solver_inputs_of_the_wrong_kind_are_refused_by_name():
    from isostatic.mechanics.solvers import ForceSolver

    net = _net(fixed=[False, True, True], box=None)
    with pytest.raises(iso.NetworkValidationError, match="applied force"):
        iso.solve_forces(net, [["a", "b"], ["c", "d"], ["e", "f"]])
    with pytest.raises(iso.InvalidArgumentError, match="network"):
        ForceSolver("not a network")
    with pytest.raises(iso.InvalidArgumentError, match="right-hand side"):
        ForceSolver(net).solve_rhs(["x", "y"])
    with pytest.raises(iso.InvalidArgumentError, match="right-hand side"):
        ForceSolver(net).solve_rhs(np.zeros(5))
