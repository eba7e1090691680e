"""Isostatic lattices on a fixed floor (paper Sec. VI, Fig. IsostaticLattices)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.mechanics.matrices import contact_matrix
from isostatic.observables.angles import angle_distribution, contact_angles
from isostatic.packs.lattices import LATTICE_KINDS, lattice, lattice_shape

#: The paper's three isostatic lattices (the open-line kagome is hyperstatic by design).
ISOSTATIC_KINDS = tuple(k for k in LATTICE_KINDS if k != "kagome_horizontal_open")

SQRT3 = math.sqrt(3.0)
COLUMN_WIDTH = {"diagonal": math.sqrt(2.0), "kagome_horizontal": 2.0, "kagome_vertical": 2 * SQRT3}
# Bond angles with the vertical (degrees) and how many bonds of each per (row, column),
# floor bonds included.
BOND_ANGLES = {
    "diagonal": {45.0: 2},
    "kagome_horizontal": {90.0: 2, 30.0: 4},
    "kagome_vertical": {0.0: 2, 60.0: 4},
}


def singular_values(network):
    """Dense singular values of M, descending, and the rank tolerance relative to the largest."""
    m = contact_matrix(network).toarray()
    s = np.linalg.svd(m, compute_uv=False)
    return s, s[0] * max(m.shape) * np.finfo(np.float64).eps


# ---------------------------------------------------------------------------- perfect lattices
@pytest.mark.parametrize("kind", ISOSTATIC_KINDS)
@pytest.mark.parametrize(("rows", "columns"), [(3, 2), (4, 5)])
def test_perfect_lattice_geometry(kind, rows, columns):
    net = lattice(kind, rows=rows, columns=columns)
    n_free = int(np.count_nonzero(~net.fixed))
    per_cell = 1 if kind == "diagonal" else 3
    assert n_free == per_cell * rows * columns == net.info["n_free"]
    # Square M: exactly two bonds per free bead.
    assert net.n_contacts == 2 * n_free
    assert contact_matrix(net).shape == (2 * n_free, 2 * n_free)
    # Equal radii 0.5, mean diameter 1, minimum-image bond length exactly 1.
    np.testing.assert_array_equal(net.radii, 0.5)
    assert net.mean_diameter == 1.0
    np.testing.assert_allclose(net.contact_lengths(), 1.0, rtol=0, atol=1e-13)
    # Periodic in x with a whole number of columns; some bonds wrap across the side.
    assert net.periodic == (True, False)
    assert net.box[0] == pytest.approx(columns * COLUMN_WIDTH[kind], abs=1e-12)
    raw = net.positions[net.contacts[:, 1]] - net.positions[net.contacts[:, 0]]
    assert np.any(np.abs(raw[:, 0]) > net.box[0] / 2)
    assert np.all((net.positions[:, 0] >= 0) & (net.positions[:, 0] < net.box[0]))
    # The floor: fixed beads below every free bead, never bonded to each other, at y = 0.
    assert not np.any(net.fixed[net.contacts].all(axis=1))
    assert net.positions[net.fixed, 1].max() < net.positions[~net.fixed, 1].min()
    assert net.positions[net.fixed, 1].min() == pytest.approx(0.0, abs=1e-12)
    # Exact bond angles with the vertical, in the right proportions.
    theta = np.degrees(contact_angles(net))
    for angle, per in BOND_ANGLES[kind].items():
        assert np.count_nonzero(np.abs(theta - angle) < 1e-9) == per * rows * columns
    assert sum(BOND_ANGLES[kind].values()) * rows * columns == net.n_contacts


@pytest.mark.parametrize("kind", ISOSTATIC_KINDS)
def test_perfect_lattice_coordination(kind):
    rows, columns = 6, 4
    net = lattice(kind, rows=rows, columns=columns)
    z = net.coordination()
    y = np.round(net.positions[:, 1], 9)
    free = ~net.fixed
    levels = np.unique(y[free])
    top, bottom = levels[-1], levels[0]
    # Bulk: Z = 4 everywhere below the top surface, including the bottom row.
    if kind == "kagome_vertical":
        # The top surface is two layers: struts (Z = 3) and in-between beads (Z = 2).
        below_top = free & (y < levels[-2])
        np.testing.assert_array_equal(z[free & (y == levels[-2])], 3)
        np.testing.assert_array_equal(z[free & (y == top)], 2)
        floor_z = np.sort(z[net.fixed])
        np.testing.assert_array_equal(floor_z, [1] * 2 * columns + [2] * columns)
    else:
        below_top = free & (y < top)
        np.testing.assert_array_equal(z[free & (y == top)], 2)
        np.testing.assert_array_equal(z[net.fixed], 2)
        assert net.fixed.sum() == columns
    np.testing.assert_array_equal(z[below_top], 4)
    assert np.all(z[free & (y == bottom)] == 4)


def test_every_free_bead_rests_on_two_bonds():
    # Each free bead owns exactly two bonds: down, or (horizontal bonds) to the right.
    for kind in ISOSTATIC_KINDS:
        net = lattice(kind, rows=5, columns=3)
        v = net.contact_vectors()
        first_is_owner = (v[:, 1] < -1e-9) | ((np.abs(v[:, 1]) <= 1e-9) & (v[:, 0] > 0))
        owner = np.where(first_is_owner, net.contacts[:, 0], net.contacts[:, 1])
        owned = np.bincount(owner, minlength=net.n_beads)
        np.testing.assert_array_equal(owned[~net.fixed], 2)
        np.testing.assert_array_equal(owned[net.fixed], 0)
    n = lattice("diagonal", rows=5, columns=3).contact_normals()
    np.testing.assert_allclose(np.abs(n), math.sqrt(0.5), atol=1e-14)


# ---------------------------------------------------------------------------- rank of M
@pytest.mark.parametrize(("rows", "columns"), [(3, 2), (5, 4), (8, 6)])
def test_diagonal_M_invertible(rows, columns):
    for beta in (0.0, 0.2):
        net = lattice("diagonal", rows=rows, columns=columns, beta=beta, seed=11)
        s, tol = singular_values(net)
        assert np.count_nonzero(s <= tol) == 0
        assert s[-1] > 1e-3 * s[0]
        # Invertible: a solve reproduces the load to round-off.
        m = contact_matrix(net).toarray()
        load = np.random.default_rng(0).normal(size=m.shape[0])
        f = np.linalg.solve(m, load)
        assert np.linalg.norm(m @ f - load) < 1e-10 * np.linalg.norm(load)


@pytest.mark.parametrize(("rows", "columns"), [(2, 2), (3, 2), (5, 4), (6, 3), (3, 7)])
def test_kagome_horizontal_nullity_equals_rows(rows, columns):
    net = lattice("kagome_horizontal", rows=rows, columns=columns)
    s, tol = singular_values(net)
    assert np.count_nonzero(s <= tol) == rows
    # A clean gap: the smallest non-zero singular value is far above the tolerance.
    assert s[-rows - 1] > 1e-2 * s[0]
    # The null vectors are uniform tension along each periodic horizontal line of bonds.
    m = contact_matrix(net)
    theta = np.degrees(contact_angles(net))
    y_bond = net.positions[net.contacts[:, 0], 1]
    horizontal = np.abs(theta - 90.0) < 1e-9
    for y in np.unique(np.round(y_bond[horizontal], 9)):
        f = (horizontal & (np.abs(y_bond - y) < 1e-9)).astype(float)
        assert f.sum() == 2 * columns
        assert np.abs(m @ f).max() < 1e-14
    # Disorder removes every null mode.
    s, tol = singular_values(
        lattice("kagome_horizontal", rows=rows, columns=columns, beta=0.2, seed=3)
    )
    assert np.count_nonzero(s <= tol) == 0
    assert s[-1] > 1e-6 * s[0]


@pytest.mark.parametrize(("rows", "columns"), [(2, 1), (3, 2), (5, 4), (6, 3), (11, 3)])
def test_kagome_vertical_full_rank(rows, columns):
    # Its straight lines of bonds all run from the floor to the free top, so no line can hold
    # a self-stress and, on a floor, M is of full rank even without disorder.
    for beta in (0.0, 0.2):
        net = lattice("kagome_vertical", rows=rows, columns=columns, beta=beta, seed=5)
        s, tol = singular_values(net)
        assert np.count_nonzero(s <= tol) == 0
        assert s[-1] > 1e-4 * s[0]


# ---------------------------------------------------------------------------- disorder
def test_disorder_statistics_and_determinism():
    beta = 0.2
    ideal = lattice("kagome_horizontal", 2340)
    a = lattice("kagome_horizontal", 2340, beta, seed=2012)
    b = lattice("kagome_horizontal", 2340, beta, seed=2012)
    c = lattice("kagome_horizontal", 2340, beta, seed=2013)
    np.testing.assert_array_equal(a.positions, b.positions)
    assert not np.array_equal(a.positions, c.positions)
    np.testing.assert_array_equal(a.contacts, ideal.contacts)
    d = a.positions - ideal.positions
    d[:, 0] -= a.box[0] * np.round(d[:, 0] / a.box[0])
    # Width beta * R in x and y, independent; 2 x 2366 draws give ~1.5% relative error.
    assert np.std(d[:, 0]) == pytest.approx(beta * 0.5, rel=0.06)
    assert np.std(d[:, 1]) == pytest.approx(beta * 0.5, rel=0.06)
    assert abs(np.corrcoef(d[:, 0], d[:, 1])[0, 1]) < 0.06
    assert a.info["beta"] == beta and a.info["n_free"] == 2340


def test_perturb_fixed_false_keeps_floor_and_free_draws():
    on = lattice("diagonal", rows=6, columns=4, beta=0.3, seed=7)
    off = lattice("diagonal", rows=6, columns=4, beta=0.3, seed=7, perturb_fixed=False)
    ideal = lattice("diagonal", rows=6, columns=4)
    np.testing.assert_allclose(off.positions[off.fixed], ideal.positions[ideal.fixed], atol=1e-14)
    np.testing.assert_array_equal(off.positions[~off.fixed], on.positions[~on.fixed])
    assert not np.allclose(on.positions[on.fixed], ideal.positions[ideal.fixed])


def test_seed_forms_are_equivalent():
    seq = np.random.SeedSequence(42)
    a = lattice("kagome_vertical", rows=4, columns=2, beta=0.2, seed=np.random.SeedSequence(42))
    b = lattice(
        "kagome_vertical",
        rows=4,
        columns=2,
        beta=0.2,
        seed=np.random.Generator(np.random.PCG64(seq)),
    )
    np.testing.assert_array_equal(a.positions, b.positions)


@pytest.mark.parametrize(("kind", "peak"), [("kagome_horizontal", 30.0), ("kagome_vertical", 60.0)])
def test_kagome_angle_peaks(kind, peak):
    # Paper Fig. KagomeAngles: beta = 0.2, N = 2340; non-axis peaks at 30.0 +- 1.4 degrees
    # (horizontal bonds) and 59.8 +- 2.9 degrees (vertical bonds).
    packs = [lattice(kind, 2340, 0.2, seed=s) for s in range(3)]
    assert packs[0].info["n_free"] == 2340
    dist = angle_distribution(packs, bins=36)  # 5-degree bins
    centres = np.degrees(0.5 * (dist.edges[1:] + dist.edges[:-1]))
    window = (centres > 15) & (centres < 75)  # away from the 0 and 90 degree bond families
    assert abs(centres[window][np.argmax(dist.density[window])] - peak) <= 5.0
    # The mirror peak at 180 - peak (end-resolved symmetry).
    mirror = (centres > 105) & (centres < 165)
    assert abs(centres[mirror][np.argmax(dist.density[mirror])] - (180 - peak)) <= 5.0
    # Mean folded angle of the tilted bonds (the perfect lattice says which they are).
    tilted = np.abs(np.degrees(contact_angles(lattice(kind, 2340))) - peak) < 1e-9
    theta = np.degrees(np.concatenate([contact_angles(p)[tilted] for p in packs]))
    assert np.mean(theta) == pytest.approx(peak, abs=0.5)


# ---------------------------------------------------------------------------- sizing
def test_paper_size_is_reproduced_exactly():
    assert lattice_shape("kagome_horizontal", 2340) == (30, 26)
    assert lattice_shape("kagome_vertical", 2340) == (52, 15)
    for kind in ("kagome_horizontal", "kagome_vertical"):
        net = lattice(kind, 2340)
        assert net.info["n_free"] == 2340
        # Roughly square: box 52 x 52 within a bead diameter or so.
        assert abs(net.box[0] - net.box[1]) < 1.5


@pytest.mark.parametrize("kind", LATTICE_KINDS)
@pytest.mark.parametrize("n", [1, 10, 100, 999, 5000])
def test_n_beads_rule(kind, n):
    rows, columns = lattice_shape(kind, n)
    net = lattice(kind, n)
    assert (net.info["rows"], net.info["columns"]) == (rows, columns)
    assert net.info["n_free"] == int(np.count_nonzero(~net.fixed))
    if n >= 100:
        assert abs(net.info["n_free"] - n) / n < 0.1
        height = net.positions[:, 1].max()
        assert 0.75 < height / net.box[0] < 1.33


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"kind": "square"}, "kind"),
        ({"kind": 3}, "kind"),
        ({"n_beads": 0}, "n_beads"),
        ({"n_beads": 2.5}, "n_beads"),
        ({"n_beads": True}, "n_beads"),
        ({"beta": -0.1, "seed": 1}, "beta"),
        ({"beta": float("nan"), "seed": 1}, "beta"),
        ({"beta": 0.2}, "seed"),
        ({"beta": 0.2, "seed": -1}, "seed"),
        ({"n_beads": None, "rows": 0, "columns": 3}, "rows"),
        ({"n_beads": None, "rows": 3, "columns": 0}, "columns"),
        ({"n_beads": None, "rows": 3, "columns": 1}, "columns"),
        ({"n_beads": None, "rows": 3}, "columns"),
        ({"n_beads": None}, "n_beads"),
        ({"n_beads": 100, "rows": 3, "columns": 3}, "n_beads"),
        ({"perturb_fixed": "yes"}, "perturb_fixed"),
    ],
)
def test_bad_parameters_are_named(kwargs, name):
    args = {"kind": "diagonal", "n_beads": 50}
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        lattice(**args)


def test_kagome_vertical_single_column_allowed_and_huge_beta_refused():
    net = lattice("kagome_vertical", rows=3, columns=1)
    np.testing.assert_allclose(net.contact_lengths(), 1.0, atol=1e-13)
    with pytest.raises(ValueError, match="beta"):
        lattice("kagome_vertical", rows=3, columns=1, beta=8.0, seed=0)


def near_null_pair(rows, columns, seed):
    """sigma_min / sigma_max, the floppy-mode weight per row of beads, the self-stress per row."""
    net = lattice("kagome_horizontal", rows=rows, columns=columns, beta=0.2, seed=seed)
    u, s, vt = np.linalg.svd(contact_matrix(net).toarray())
    free = np.flatnonzero(~net.fixed)
    bead_row = np.round(net.positions[free, 1] / SQRT3 - 0.5)  # bottom line layer: row 0
    contact_row = np.round(net.positions[net.contacts].min(axis=1)[:, 1] / SQRT3 - 0.5)
    floppy = u[0::2, -1] ** 2 + u[1::2, -1] ** 2
    return s[-1] / s[0], floppy, bead_row, vt[-1] ** 2, contact_row, net


def test_kagome_horizontal_near_null_pair_is_surface_localised():
    # Measured fact (see the module docstring): with disorder, the near-null pair of M is a
    # floppy mode at the free top and a self-stress at the floor, so sigma_min is tiny.
    ratio, floppy, bead_row, stress, contact_row, net = near_null_pair(12, 8, seed=1)
    assert ratio < 1e-5
    assert floppy[bead_row >= 10].sum() > 0.9
    assert stress[contact_row <= 2].sum() > 0.9
    assert "ill conditioned" in net.info["conditioning"]


@pytest.mark.slow
def test_kagome_horizontal_conditioning_falls_with_height():
    # The numbers quoted in the module docstring (15 columns, seed 1).
    low = near_null_pair(6, 15, seed=1)[0]
    high = near_null_pair(18, 15, seed=1)[0]
    assert 1e-5 < low < 1e-3
    assert high < 1e-8


@pytest.mark.parametrize("beta", [0.0, 0.2])
@pytest.mark.parametrize(("rows", "columns"), [(2, 2), (4, 5), (6, 3)])
def test_open_kagome_constraint_count(rows, columns, beta):
    # One bead per horizontal line is pinned (fixed): N_free = 3 rows columns - rows; every bond
    # of the closed-line lattice stays except the bottom pinned bead's single bond to the floor
    # (fixed-fixed), so n = 6 rows columns - 1. M (2 N_free x n) has full row rank (every load
    # balanceable, no floppy mode) and n - 2 N_free = 2 rows - 1 states of self-stress.
    net = lattice("kagome_horizontal_open", rows=rows, columns=columns, beta=beta, seed=3)
    n_free = int(np.count_nonzero(~net.fixed))
    assert n_free == 3 * rows * columns - rows == net.info["n_free"]
    assert net.n_contacts == 6 * rows * columns - 1
    assert not net.fixed[net.contacts].all(axis=1).any()
    pinned = np.asarray(net.info["pinned_beads"])
    assert pinned.size == rows and net.fixed[pinned].all()
    # Pinned beads are the x = 0 bead of each horizontal line (one line per row; floor-bead
    # centres at y = 0, lines at (k + 1/2) sqrt(3)).
    ideal = lattice("kagome_horizontal_open", rows=rows, columns=columns)
    assert np.allclose(ideal.positions[pinned], np.column_stack([np.zeros(rows),
                       (np.arange(rows) + 0.5) * np.sqrt(3.0)]))  # fmt: skip
    m = contact_matrix(net).toarray()
    assert m.shape == (2 * n_free, net.n_contacts)
    rank = np.linalg.matrix_rank(m)
    assert rank == 2 * n_free
    assert net.n_contacts - rank == 2 * rows - 1
