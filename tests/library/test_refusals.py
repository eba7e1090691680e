"""Issue 28: the library refuses, with its own errors, inputs that gave silently wrong numbers.

28.7 a load on a fixed bead, 28.8 a periodic box shorter than twice a contact, 28.13 positions
whose contact lengths overflow, and the error type of bad arguments (IsostaticError and
ValueError at once).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import isostatic as iso
from isostatic.errors import (
    InvalidArgumentError,
    IsostaticError,
    NetworkValidationError,
)
from isostatic.seeding import derive_rng
from networks import three_bead_network

SQ3 = math.sqrt(3.0)


def _arch(**changes) -> iso.ContactNetwork:
    net = three_bead_network()
    return net.replace(**changes) if changes else net


# ------------------------------------------------------------------ 28.7 load on a fixed bead
def test_a_load_on_a_fixed_bead_is_refused_naming_the_bead():
    net = _arch()
    load = np.zeros((net.n_beads, 2))
    load[4] = (0.0, -1.0)  # floor bead E: before, solve_forces returned all-zero forces
    with pytest.raises(InvalidArgumentError, match=r"fixed bead\(s\) 4\b"):
        iso.solve_forces(net, load)
    # A mixed load is refused too (before: its fixed part was dropped without a word).
    load[0] = (0.0, -1.0)
    with pytest.raises(InvalidArgumentError, match="fixed bead"):
        iso.applied_vector(net, load)
    stacked = np.zeros((3, net.n_beads, 2))
    stacked[2, 5] = (1.0, 0.0)
    with pytest.raises(InvalidArgumentError, match=r"fixed bead\(s\) 5 \(load 2\)"):
        iso.applied_vector(net, stacked)


def test_a_load_on_free_beads_only_still_solves_the_paper_example():
    # The paper's Eqn SampleM: a unit downward force on bead 1 gives f_AB = f_AC = 1 / sqrt(3).
    net = _arch()
    load = np.zeros((net.n_beads, 2))
    load[0] = (0.0, -1.0)
    sol = iso.solve_forces(net, load)
    np.testing.assert_allclose(sol.forces[:2], [1.0 / SQ3, 1.0 / SQ3], rtol=1e-12)


# ------------------------------------------------------------------ 28.8 box shorter than a contact
def test_a_periodic_box_shorter_than_twice_a_contact_is_refused():
    # Before: box (0.6, 0.6) wrapped the unit contacts to other images; f_AB came out 0.534.
    with pytest.raises(NetworkValidationError, match=r"L[xy] = 0\.6 .* r_i \+ r_j = 1 "):
        _arch(box=(0.6, 0.6), periodic=(True, True))
    # Contact E (bead 1 on floor bead 4, straight down, length 1) needs Ly >= 2.
    with pytest.raises(NetworkValidationError, match=r"Ly = 1\.9 .* contact 4 .*length 0\.9\)"):
        _arch(box=(5.0, 1.9), periodic=(False, True))
    # Contact BC is horizontal: Lx = 2 is enough, 1.99 is not.
    _arch(box=(2.0, 5.0), periodic=(True, False))
    with pytest.raises(NetworkValidationError, match=r"Lx = 1\.99 .* contact 2 "):
        _arch(box=(1.99, 5.0), periodic=(True, False))
    # A bond 25 degrees from the vertical (as in a narrow rhombic lattice) reaches
    # sin(25 deg) = 0.4226 in x: a box of 0.85 > 2 x 0.4226 reads it right, 0.84 does not.
    s25, c25 = math.sin(math.radians(25.0)), math.cos(math.radians(25.0))
    tilted = dict(positions=[[0.0, 0.0], [s25, c25]], radii=[0.5, 0.5], contacts=[[0, 1]],
                  fixed=[True, False], periodic=(True, False))  # fmt: skip
    iso.ContactNetwork(**tilted, box=(0.85, 3.0))
    with pytest.raises(NetworkValidationError, match=r"Lx = 0\.84 .*next image \(length 1\)"):
        iso.ContactNetwork(**tilted, box=(0.84, 3.0))
    # Twice the contact length is enough: the arch's forces are the paper's again.
    net = _arch(box=(2.0, 2.0), periodic=(True, True))
    load = np.zeros((net.n_beads, 2))
    load[0] = (0.0, -1.0)
    np.testing.assert_allclose(
        iso.solve_forces(net, load).forces[:2], [1.0 / SQ3, 1.0 / SQ3], rtol=1e-12
    )
    # A non-periodic axis needs no box length.
    _arch(box=(0.6, 0.6), periodic=(False, False))


# ------------------------------------------------------------------ 28.13 overflowing lengths
@pytest.mark.parametrize("scale", [1e155, 1e200, 1e300])
def test_positions_whose_contact_lengths_overflow_are_refused(scale):
    # Before: |R|^2 overflowed, the normals became 0 and M was reported to have 2 floppy modes.
    net = _arch()
    with pytest.raises(NetworkValidationError, match="non-finite length") as info:
        iso.ContactNetwork(net.positions * scale, net.radii * scale, net.contacts, fixed=net.fixed)
    assert f"{np.max(np.abs(net.positions)) * scale:.3g}" in str(info.value)


def test_large_but_representable_positions_keep_their_forces():
    # 1e150: |R|^2 ~ 1e300 is still finite, so the geometry (and the forces) are exact.
    net = _arch()
    big = iso.ContactNetwork(net.positions * 1e150, net.radii * 1e150, net.contacts,
                             fixed=net.fixed)  # fmt: skip
    load = np.zeros((net.n_beads, 2))
    load[0] = (0.0, -1.0)
    np.testing.assert_allclose(
        iso.solve_forces(big, load).forces[:2], [1.0 / SQ3, 1.0 / SQ3], rtol=1e-12
    )


# ------------------------------------------------------------------ error types
def test_bad_arguments_raise_the_package_error_which_is_also_a_value_error():
    x = np.arange(-10.0, 10.01, 0.5)
    with pytest.raises(InvalidArgumentError, match="no contact in the strip") as info:
        iso.light_cone_angle(np.zeros((20, x.size)), x, depth=5.0)
    assert isinstance(info.value, IsostaticError) and isinstance(info.value, ValueError)
    with pytest.raises(InvalidArgumentError, match="alpha must be"):
        iso.sequential(50, 10.0, 0.5, seed=1)
    with pytest.raises(InvalidArgumentError, match="seed must be"):
        derive_rng(-1, "x")
    with pytest.raises(InvalidArgumentError, match="n_bootstrap"):
        iso.fit_power_law([64, 128], [1.0, 0.5], n_bootstrap=3)


def test_no_library_module_raises_a_bare_value_error():
    # Every argument check of the library raises InvalidArgumentError (or a subclass of it).
    import ast
    from pathlib import Path

    src = Path(iso.__file__).parent
    layers = ("workflow", "plotting", "experiments")
    offenders = []
    for path in sorted(src.rglob("*.py")):
        if path.relative_to(src).parts[0] in layers:
            continue
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Raise) and node.exc is not None:
                call = node.exc.func if isinstance(node.exc, ast.Call) else node.exc
                if isinstance(call, ast.Name) and call.id in ("ValueError", "TypeError"):
                    offenders.append(f"{path.relative_to(src)}:{node.lineno}")
    assert not offenders, offenders


def test_the_fixed_bead_refusal_names_the_beads_and_the_load_exactly():
    """The message a user acts on: the beads (ten at most, then an ellipsis), the load of a
    stack, the reason. Pinned to the letter: it is the only trace of the refused load."""
    import numpy as np

    from isostatic.errors import InvalidArgumentError
    from isostatic.mechanics.matrices import applied_vector
    from isostatic.packs.lattices import lattice

    net = lattice("diagonal", rows=4, columns=12)
    fixed = np.flatnonzero(net.fixed)
    assert fixed.size >= 11
    tail = (": a fixed bead has no force-balance rows, so this load would be dropped; apply it "
            "to free beads")  # fmt: skip
    one = np.zeros((net.n_beads, 2))
    one[fixed[0], 1] = -1.0
    with pytest.raises(InvalidArgumentError) as err:
        applied_vector(net, one)
    assert str(err.value) == f"applied force on fixed bead(s) {fixed[0]}{tail}"
    ten = np.zeros((net.n_beads, 2))
    ten[fixed[:10], 0] = 1.0
    with pytest.raises(InvalidArgumentError) as err:
        applied_vector(net, ten)
    assert (
        str(err.value) == f"applied force on fixed bead(s) {', '.join(map(str, fixed[:10]))}{tail}"
    )
    many = np.zeros((3, net.n_beads, 2))
    many[2, fixed[:11], 1] = 1.0
    with pytest.raises(InvalidArgumentError) as err:
        applied_vector(net, many)
    listed = ", ".join(map(str, fixed[:10]))
    assert str(err.value) == f"applied force on fixed bead(s) {listed}, ... (load 2){tail}"
    rows = applied_vector(net, np.zeros((net.n_beads, 2)))
    assert rows.dtype == np.float64 and rows.shape == (2 * np.count_nonzero(~net.fixed),)
    from isostatic.mechanics.matrices import bead_rows

    assert bead_rows(net).dtype == np.int64  # row indices, used for indexing and stored
