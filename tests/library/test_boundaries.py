"""Floor cut, hard ceiling and hyperstatic comparison packs (isostatic.floors.cuts)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from isostatic import contact_matrix, rank_analysis
from isostatic.floors.cuts import floor_cut, hard_ceiling, straight_floor_beads, top_surface_beads
from isostatic.mechanics.matrices import bead_rows
from isostatic.network import ContactNetwork
from isostatic.packs.hyperstatic import nearest_neighbour_contacts
from isostatic.packs.jammed import jammed
from isostatic.packs.sequential import sequential
from isostatic.packs.triangular import periodic_triangular_lattice

H = math.sqrt(3.0) / 2.0


@pytest.fixture(scope="module")
def jammed64() -> ContactNetwork:
    net = jammed(64, 1.4, seed=1)
    assert net.info["status"] == "isostatic"
    return net


@pytest.fixture(scope="module")
def jammed128() -> ContactNetwork:
    net = jammed(128, 1.4, seed=2)
    assert net.info["status"] == "isostatic"
    return net


def _expected_cut(net: ContactNetwork, height: float) -> np.ndarray:
    """end_active of the floor cut, computed independently, contact by contact."""
    ly = net.box[1]
    expected = np.ones((net.n_contacts, 2), dtype=bool)
    for c, (i, j) in enumerate(net.contacts):
        dy = {}
        for b in (i, j):
            d = net.positions[b, 1] - height
            dy[b] = d - ly * round(d / ly)
        bi, bj = abs(dy[i]) < net.radii[i], abs(dy[j]) < net.radii[j]
        if bi and not bj and dy[j] > 0:
            expected[c, 0] = False
        if bj and not bi and dy[i] > 0:
            expected[c, 1] = False
    return expected


# ------------------------------------------------------------------ straight floor beads
def test_straight_floor_beads_lattice_row():
    lat = periodic_triangular_lattice(6, 8)
    # A line through the centres of row 2 crosses that row only (neighbouring rows are
    # sqrt(3)/2 > 1/2 away).
    beads = straight_floor_beads(lat, 2.5 * H)
    np.testing.assert_array_equal(beads, np.arange(12, 18))
    # Between rows 0 and 1 the line crosses both rows (each sqrt(3)/4 < 1/2 away); across the
    # periodic boundary it crosses rows 0 and 7.
    np.testing.assert_array_equal(straight_floor_beads(lat, H), np.arange(0, 12))
    np.testing.assert_array_equal(
        straight_floor_beads(lat, 0.0), np.concatenate([np.arange(6), np.arange(42, 48)])
    )


def test_straight_floor_beads_minimum_image(jammed64):
    net = jammed64
    ly = net.box[1]
    for h in (0.0, 0.37 * ly, ly - 0.1):
        beads = straight_floor_beads(net, h)
        shifted = straight_floor_beads(net, h + 3 * ly)
        np.testing.assert_array_equal(beads, shifted)
        dy = net.positions[:, 1] - h
        dy -= ly * np.round(dy / ly)
        np.testing.assert_array_equal(beads, np.flatnonzero(np.abs(dy) < net.radii))
        assert beads.size > 0


# ------------------------------------------------------------------ floor cut
@pytest.mark.parametrize("height", [0.0, 2.3, 5.9])
def test_floor_cut_changes_only_intended_entries(jammed64, height):
    net = jammed64
    cut = floor_cut(net, height)
    assert cut.n_beads == net.n_beads and cut.n_contacts == net.n_contacts
    np.testing.assert_array_equal(cut.contacts, net.contacts)
    np.testing.assert_array_equal(cut.radii, net.radii)
    assert cut.periodic == (True, True) and cut.box == net.box
    np.testing.assert_array_equal(cut.end_active, _expected_cut(net, height))
    assert (~cut.end_active).sum() > 0
    # Contact vectors are the same in the cut frame (minimum image across the cut).
    np.testing.assert_allclose(cut.contact_vectors(), net.contact_vectors(), atol=1e-12)
    m0 = contact_matrix(net).toarray()
    m1 = contact_matrix(cut).toarray()
    assert m0.shape == m1.shape == (2 * net.n_beads, net.n_contacts)
    rows = bead_rows(net)
    intended = np.zeros_like(m0, dtype=bool)
    for c, k in zip(*np.nonzero(~cut.end_active), strict=True):
        b = net.contacts[c, k]
        intended[rows[b] : rows[b] + 2, c] = True
    # Entry by entry: unchanged outside the cut ends (up to the round-off of unwrapping y into
    # the cut frame, same sparsity), zero at them (and nonzero before).
    np.testing.assert_allclose(m1[~intended], m0[~intended], rtol=0, atol=1e-13)
    np.testing.assert_array_equal(m1[~intended] != 0, m0[~intended] != 0)
    assert np.all(m1[intended] == 0.0)
    assert np.all(np.abs(m0[intended]).reshape(-1, 2).sum(axis=1) > 0)
    # The cut ends belong to boundary beads only.
    boundary = set(cut.info["boundary_beads"])
    for c, k in zip(*np.nonzero(~cut.end_active), strict=True):
        assert net.contacts[c, k] in boundary
        assert net.contacts[c, 1 - k] not in boundary


def test_floor_cut_frame_and_info(jammed64):
    net = jammed64
    h = 1.7
    cut = floor_cut(net, h)
    assert cut.info["boundary"] == "floor"
    assert cut.info["floor_height"] == h
    boundary = np.zeros(net.n_beads, dtype=bool)
    boundary[cut.info["boundary_beads"]] = True
    np.testing.assert_array_equal(np.flatnonzero(boundary), straight_floor_beads(net, h))
    rel = cut.positions[:, 1] - h
    r = cut.radii
    assert np.all(np.abs(rel[boundary]) < r[boundary])
    assert np.all(rel[~boundary] >= r[~boundary])
    assert np.all(rel[~boundary] <= net.box[1] - r[~boundary])
    np.testing.assert_array_equal(cut.positions[:, 0], net.positions[:, 0])
    # The builder's info survives.
    assert cut.info["builder"] == "jammed"


def test_floor_cut_of_jammed_pack_is_square(jammed128):
    cut = floor_cut(jammed128, 0.0)
    m = contact_matrix(cut)
    assert m.shape[0] == m.shape[1] == 2 * jammed128.n_beads


def test_null_space_counts_sparse_match_dense(jammed128):
    for h in (0.0, 3.1):
        cut = floor_cut(jammed128, h)
        # 2N + n > 400: the auto method is the sparse one.
        sparse = rank_analysis(cut, method="sparse")
        dense = rank_analysis(cut, method="dense")
        assert sparse.rank == dense.rank
        assert sparse.null_space_dimension == dense.null_space_dimension
        assert sparse.floppy_mode_count == dense.floppy_mode_count
        assert not dense.ambiguous
        ceil = hard_ceiling(cut)
        s2, d2 = rank_analysis(ceil, method="sparse"), rank_analysis(ceil, method="dense")
        assert s2.null_space_dimension == d2.null_space_dimension
        assert s2.floppy_mode_count == d2.floppy_mode_count


def test_lattice_cut_through_a_row():
    lat = periodic_triangular_lattice(6, 8)
    cut = floor_cut(lat, 0.5 * H)  # through row 0
    assert cut.info["boundary_beads"] == list(range(6))
    # Each row-0 bead has two neighbours in row 1 above (cut) and two in row 7 below (kept).
    cut_ends = np.count_nonzero(~cut.end_active)
    assert cut_ends == 12
    ceil = hard_ceiling(cut)
    # Lattice with floor and ceiling: 42 free beads, 84 rows, 144 contacts; no floppy modes.
    ra = rank_analysis(ceil, method="dense")
    assert ra.n_rows == 84 and ra.floppy_mode_count == 0


def test_floor_cut_rejects_bad_input(jammed64):
    with pytest.raises(ValueError, match="periodic"):
        floor_cut(jammed64.replace(periodic=(True, False)), 0.0)
    with pytest.raises(ValueError, match="height"):
        floor_cut(jammed64, float("nan"))
    cut = floor_cut(jammed64, 0.0)
    with pytest.raises(ValueError, match="boundary"):
        floor_cut(cut, 1.0)


# ------------------------------------------------------------------ hard ceiling
def test_ceiling_removes_exactly_the_boundary_rows(jammed64):
    cut = floor_cut(jammed64, 2.0)
    ceil = hard_ceiling(cut)
    assert ceil.info["boundary"] == "floor+ceiling"
    assert ceil.info["ceiling_beads"] == cut.info["boundary_beads"]
    np.testing.assert_array_equal(ceil.end_active, cut.end_active)
    np.testing.assert_array_equal(np.flatnonzero(ceil.fixed), cut.info["boundary_beads"])
    m_cut = contact_matrix(cut).toarray()
    m_ceil = contact_matrix(ceil).toarray()
    rows = bead_rows(cut)
    keep = np.ones(m_cut.shape[0], dtype=bool)
    for b in cut.info["boundary_beads"]:
        keep[rows[b] : rows[b] + 2] = False
    np.testing.assert_array_equal(m_ceil, m_cut[keep])
    assert m_ceil.shape == (m_cut.shape[0] - 2 * len(cut.info["boundary_beads"]), cut.n_contacts)


def test_ceiling_needs_a_boundary(jammed64):
    with pytest.raises(ValueError, match="floor-cut"):
        hard_ceiling(jammed64)
    with pytest.raises(ValueError, match="kind"):
        hard_ceiling(floor_cut(jammed64, 0.0), kind="roof")


def test_sequential_ceiling_fixes_the_top_layer():
    pack = sequential(300, 12.0, 1.4, seed=5)
    ceil = hard_ceiling(pack)
    top = np.asarray(ceil.info["ceiling_beads"])
    assert ceil.info["boundary"] == "floor+ceiling"
    assert top.size >= 8  # at least about one bead per diameter of width
    np.testing.assert_array_equal(ceil.fixed, pack.fixed | np.isin(np.arange(pack.n_beads), top))
    # The highest bead and every bead within a diameter of the global top are in the layer.
    y_top = pack.positions[:, 1] + pack.radii
    assert int(np.argmax(y_top)) in top
    assert np.all(np.isin(np.flatnonzero(y_top > y_top.max() - 1.0), top))
    # Nothing from the bottom half.
    assert np.all(pack.positions[top, 1] > 0.5 * y_top.max())
    np.testing.assert_array_equal(top, top_surface_beads(pack))
    # Exactly the ceiling beads' rows are gone.
    m0, m1 = contact_matrix(pack), contact_matrix(ceil)
    assert m1.shape == (m0.shape[0] - 2 * top.size, m0.shape[1])


def _dense_top_surface(net, depth=1.0):
    """The top layer by all pairs (the definition of top_surface_beads, written out)."""
    x, r = net.positions[:, 0], net.radii
    top = net.positions[:, 1] + r
    dx = x[None, :] - x[:, None]
    if net.periodic[0]:
        dx -= net.box[0] * np.floor(dx / net.box[0] + 0.5)
    local = np.max(np.where(np.abs(dx) < r[:, None] + r[None, :], top[None, :], -np.inf), 1)
    return np.flatnonzero((top >= local - depth) & ~net.fixed)


@pytest.mark.parametrize(
    "case", ["sequential", "sequential_narrow", "polydisperse", "floor_cut", "open_x"]
)
def test_top_surface_beads_equals_the_all_pairs_definition(case, jammed64):
    if case == "sequential":
        net = sequential(600, 14.0, 1.4, seed=3)
    elif case == "sequential_narrow":  # x folded into the narrowest box a network allows
        pack = sequential(200, 8.0, 2.0, seed=4)
        pos = pack.positions.copy()
        pos[:, 0] = np.mod(pos[:, 0], 2.7)
        net = dataclasses.replace(pack, positions=pos, box=np.array([2.7, pack.box[1]]))
    elif case == "polydisperse":
        net = sequential(400, 10.0, 3.0, dispersity="polydisperse", seed=6)
    elif case == "floor_cut":
        net = floor_cut(jammed64, 0.0)
    else:  # not periodic along x, beads near both side walls
        pack = sequential(300, 12.0, 1.4, seed=7)
        net = dataclasses.replace(pack, periodic=(False, False))
    for depth in (0.3, 1.0, 2.5):
        np.testing.assert_array_equal(
            top_surface_beads(net, depth=depth), _dense_top_surface(net, depth)
        )


# ------------------------------------------------------------------ hyperstatic packs
def test_nearest_neighbour_contacts_jammed(jammed64):
    net = jammed64
    hyp = nearest_neighbour_contacts(net, factor=1.4)
    np.testing.assert_array_equal(hyp.contacts[: net.n_contacts], net.contacts)
    z = 2 * hyp.n_contacts / hyp.n_beads
    assert 5.3 < z < 6.0  # paper: 5.6-5.7
    d = hyp.contact_lengths()
    rsum = hyp.radii[hyp.contacts].sum(axis=1)
    assert np.all(d[net.n_contacts :] < 1.4 * rsum[net.n_contacts :])
    # Every pair within the threshold is a contact (brute force).
    n = net.n_beads
    ii, jj = np.triu_indices(n, 1)
    v = hyp.positions[jj] - hyp.positions[ii]
    v -= np.array(net.box) * np.round(v / np.array(net.box))
    close = np.hypot(v[:, 0], v[:, 1]) < 1.4 * (net.radii[ii] + net.radii[jj])
    pairs = {tuple(p) for p in np.sort(hyp.contacts, axis=1).tolist()}
    assert {(int(a), int(b)) for a, b in zip(ii[close], jj[close], strict=True)} == pairs
    # More contacts: M is hyperstatic with full row rank once floor and ceiling are added.
    ceil = hard_ceiling(floor_cut(hyp, 0.0))
    ra = rank_analysis(ceil, method="dense")
    assert ra.floppy_mode_count == 0 and ra.null_space_dimension > 0.2 * net.n_contacts
    assert hyp.info["added_contacts"] == hyp.n_contacts - net.n_contacts


def test_nearest_neighbour_contacts_lattice_and_cut():
    lat = periodic_triangular_lattice(5, 6)
    assert nearest_neighbour_contacts(lat, factor=1.5).n_contacts == lat.n_contacts
    # Adding contacts after the floor cut applies the cut rule to the new contacts too.
    net = jammed(64, 1.4, seed=4)
    cut = floor_cut(net, 1.0)
    a = nearest_neighbour_contacts(cut, factor=1.3)
    b = floor_cut(nearest_neighbour_contacts(net, factor=1.3), 1.0)
    np.testing.assert_array_equal(a.contacts, b.contacts)
    np.testing.assert_array_equal(a.end_active, b.end_active)
    with pytest.raises(ValueError, match="factor"):
        nearest_neighbour_contacts(net, factor=0.9)


def test_triangular_lattice_geometry():
    lat = periodic_triangular_lattice(7, 6)
    np.testing.assert_allclose(lat.contact_lengths(), 1.0, atol=1e-12)
    np.testing.assert_array_equal(lat.coordination(), 6)
    with pytest.raises(ValueError, match="rows"):
        periodic_triangular_lattice(7, 5)
