"""Contact swaps toward a target P(theta) (paper Sec. VI, Fig. FixContactAngles).

Every accepted move is replayed and checked independently: the dense SVD of the new M (full row
rank under the package's rule), the distance recomputed from numpy histograms of the folded
angles, the contact count and the frozen boundary contacts.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic import contact_matrix, floor_cut, hard_ceiling
from isostatic.mechanics.rank import RANK_RTOL
from isostatic.network import ContactNetwork
from isostatic.packs import jammed, nearest_neighbour_contacts, sequential
from isostatic.packs.contact_swaps import (
    _Basis,
    angle_distance,
    flat_target,
    folded_density,
    neighbour_pairs,
    swap_contacts,
)

BINS = 30


@pytest.fixture(scope="module")
def seq_pack() -> ContactNetwork:
    return sequential(64, 8.0, 1.4, seed=11)


@pytest.fixture(scope="module")
def iso_ceiling() -> ContactNetwork:
    return hard_ceiling(floor_cut(jammed(64, 1.4, seed=5), height=0.0))


def independent_distance(network: ContactNetwork, target: np.ndarray) -> float:
    """L2 density distance from numpy's histogram of arccos(|n_y|) (not the module's code)."""
    n = network.contact_normals()
    keep = ~network.fixed[network.contacts].any(axis=1)
    theta = np.arccos(np.clip(np.abs(n[keep, 1]), 0.0, 1.0))
    h = 0.5 * np.pi / target.size
    counts, _ = np.histogram(theta, bins=np.linspace(0, 0.5 * np.pi, target.size + 1))
    p = counts / (counts.sum() * h)
    t = target / (target.sum() * h)
    return math.sqrt(h * np.sum((p - t) ** 2))


def replay(network: ContactNetwork, moves: np.ndarray):
    """Networks after each accepted move, rebuilt from the recorded moves."""
    contacts = np.array(network.contacts)
    for k, oi, oj, ni, nj in moves:
        assert tuple(contacts[k]) == (oi, oj)
        contacts[k] = (ni, nj)
        yield network.replace(contacts=contacts.copy())


def assert_full_row_rank(network: ContactNetwork) -> None:
    a = contact_matrix(network).toarray()
    s = np.linalg.svd(a, compute_uv=False)
    assert s.size == a.shape[0]
    assert s[-1] > RANK_RTOL * s[0], f"singular M: s_min / s_max = {s[-1] / s[0]:.3g}"


def check_run(network, new, record, target):
    # Contact count, beads and boundary flags unchanged.
    assert new.n_contacts == network.n_contacts
    np.testing.assert_array_equal(new.positions, network.positions)
    np.testing.assert_array_equal(new.fixed, network.fixed)
    np.testing.assert_array_equal(new.end_active, network.end_active)
    # Frozen contacts (touching a fixed bead or a cut end) never move.
    frozen = network.fixed[network.contacts].any(axis=1) | ~network.end_active.all(axis=1)
    np.testing.assert_array_equal(new.contacts[frozen], network.contacts[frozen])
    assert not np.any(np.isin(record.moves[:, 3:], np.flatnonzero(network.fixed)))
    # Distances strictly decrease and match an independent recomputation after every move.
    assert np.all(np.diff(record.distance) < 0)
    assert record.distance[0] == pytest.approx(independent_distance(network, target), abs=1e-12)
    last = network
    for step, net in enumerate(replay(network, record.moves), start=1):
        assert_full_row_rank(net)
        assert record.distance[step] == pytest.approx(independent_distance(net, target), abs=1e-12)
        last = net
    np.testing.assert_array_equal(last.contacts, new.contacts)
    assert record.acceptances == record.moves.shape[0] == record.distance.size - 1
    assert record.attempts == (
        record.acceptances + record.rejected_distance + record.rejected_singular
    )


def test_sequential_to_flat(seq_pack):
    target = flat_target(BINS)
    new, rec = swap_contacts(seq_pack, target, seed=3, window=200)
    assert rec.acceptances > 20
    assert rec.final_distance < 0.7 * rec.initial_distance
    check_run(seq_pack, new, rec, target)
    # The stop rule: fewer than 1 % of the last 200 attempts accepted.
    assert rec.stop_reason == "rate"
    tail = np.count_nonzero(rec.accepted_at > rec.attempts - 200)
    assert tail < 0.01 * 200
    assert rec.final_acceptance_rate == pytest.approx(tail / 200)
    ends, rate = rec.acceptance_curve(100)
    assert ends[-1] == rec.attempts
    sizes = np.diff(np.concatenate([[0], ends]))
    assert np.sum(rate * sizes) == pytest.approx(rec.acceptances)
    assert new.info["contact_swaps"]["acceptances"] == rec.acceptances


def test_isotropic_ceiling_to_peaked(seq_pack, iso_ceiling):
    """Wide M (hard ceiling): accepted moves keep full row rank; boundary beads stay out."""
    m, n = contact_matrix(iso_ceiling).shape
    assert m < n
    target = folded_density(seq_pack, BINS).density
    new, rec = swap_contacts(iso_ceiling, target, seed=1, window=200)
    assert rec.acceptances > 10
    check_run(iso_ceiling, new, rec, target)
    boundary = np.asarray(iso_ceiling.info["boundary_beads"])
    assert not np.any(np.isin(rec.moves[:, 3:], boundary))


def test_hyperstatic_to_peaked(seq_pack):
    hyper = nearest_neighbour_contacts(seq_pack, factor=1.3)
    target = folded_density(seq_pack, BINS).density
    new, rec = swap_contacts(hyper, target, seed=2, neighbours=1.6, window=200)
    assert rec.acceptances > 10
    check_run(hyper, new, rec, target)


def test_fixed_seed_reproducible(seq_pack):
    target = flat_target(BINS)
    a_net, a = swap_contacts(seq_pack, target, seed=7, window=200)
    b_net, b = swap_contacts(seq_pack, target, seed=7, window=200)
    np.testing.assert_array_equal(a.moves, b.moves)
    np.testing.assert_array_equal(a.distance, b.distance)
    np.testing.assert_array_equal(a_net.contacts, b_net.contacts)
    _, c = swap_contacts(seq_pack, target, seed=8, window=200)
    assert not np.array_equal(a.moves, c.moves)


def test_basis_product_form_against_dense():
    """Eta updates solve like the dense matrix; a dependent column is rejected exactly."""
    rng = np.random.default_rng(0)
    m = 12
    dense = rng.normal(size=(m, m)) + 4 * np.eye(m)
    rows4 = np.full((m, 4), -1, np.int64)
    vals4 = np.zeros((m, 4))
    # Columns with up to 4 entries: sparse columns of a banded matrix.
    band = np.zeros((m, m))
    for j in range(m):
        idx = [(j + o) % m for o in range(4)]
        rows4[j] = idx
        vals4[j] = dense[idx, j]
        band[idx, j] = dense[idx, j]
    basis = _Basis(rows4, vals4, m, np.arange(m), refactor_every=100)
    for _ in range(6):
        k = int(rng.integers(m))
        idx = rng.choice(m, 4, replace=False)
        vals = rng.normal(size=4)
        ok, how = basis.try_replace(k, idx, vals)
        assert ok
        rows4[k], vals4[k] = idx, vals
        band[:, k] = 0.0
        band[idx, k] = vals
        b = rng.normal(size=m)
        np.testing.assert_allclose(basis.solve(b), np.linalg.solve(band, b), rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(
            basis.solve_t(b), np.linalg.solve(band.T, b), rtol=1e-9, atol=1e-9
        )
    # Column 0 replaced by a copy of column 1 (4 entries): exactly singular.
    ok, how = basis.try_replace(0, rows4[1].copy(), vals4[1].copy())
    assert not ok and how == "singular"


def test_refuses_singular_network():
    periodic = jammed(64, 1.4, seed=5)  # two translational floppy modes
    with pytest.raises(ValueError, match="full row rank"):
        swap_contacts(periodic, flat_target(BINS), seed=0)
    cut = floor_cut(periodic, height=0.0)  # floor cut without a ceiling: null modes
    with pytest.raises(ValueError, match="full row rank"):
        swap_contacts(cut, flat_target(BINS), seed=0)


@pytest.mark.parametrize(
    "target, message",
    [
        (np.zeros(5), "not all zero"),
        (np.array([1.0, -1.0]), "non-negative"),
        (np.ones((2, 2)), "1-d"),
    ],
)
def test_bad_target(seq_pack, target, message):
    with pytest.raises(ValueError, match=message):
        swap_contacts(seq_pack, target, seed=0)


def test_bad_arguments(seq_pack):
    with pytest.raises(ValueError, match="stop_rate"):
        swap_contacts(seq_pack, flat_target(), seed=0, stop_rate=0.0)
    with pytest.raises(ValueError, match="window"):
        swap_contacts(seq_pack, flat_target(), seed=0, window=0)
    with pytest.raises(ValueError, match="neighbours factor"):
        swap_contacts(seq_pack, flat_target(), seed=0, neighbours=0.5)


def test_own_distribution_is_reached_at_once(seq_pack):
    own = folded_density(seq_pack, BINS)
    new, rec = swap_contacts(seq_pack, own, seed=0)
    assert rec.stop_reason == "target_reached" and rec.attempts == 0
    np.testing.assert_array_equal(new.contacts, seq_pack.contacts)
    assert angle_distance(seq_pack, own.density) < 1e-12


def test_folded_density_and_neighbours(seq_pack):
    dist = folded_density(seq_pack, BINS)
    assert np.sum(dist.density * np.diff(dist.edges)) == pytest.approx(1.0)
    pairs = neighbour_pairs(seq_pack, 1.2)
    d = seq_pack.positions[pairs[:, 1]] - seq_pack.positions[pairs[:, 0]]
    d[:, 0] -= seq_pack.box[0] * np.round(d[:, 0] / seq_pack.box[0])
    r = seq_pack.radii
    assert np.all(np.hypot(d[:, 0], d[:, 1]) < 1.2 * (r[pairs[:, 0]] + r[pairs[:, 1]]))
    # Every touching contact is a neighbour pair at factor 1 + a little.
    have = {tuple(p) for p in neighbour_pairs(seq_pack, 1.01).tolist()}
    assert all(tuple(sorted(c)) in have for c in seq_pack.contacts.tolist())


def test_quick_path_agrees_with_exact_fallback(seq_pack, iso_ceiling, monkeypatch):
    """With the quick accept disabled every basis change is settled by a fresh SuperLU
    factorisation; the accepted moves must be the same as with the product-form test."""
    import isostatic.packs.contact_swaps as cs

    cases = [
        (seq_pack, flat_target(BINS)),
        (iso_ceiling, folded_density(seq_pack, BINS).density),
    ]
    fast = [swap_contacts(net, t, seed=4, window=200)[1] for net, t in cases]
    monkeypatch.setattr(cs, "QUICK_ACCEPT", 0.0)
    exact = [swap_contacts(net, t, seed=4, window=200)[1] for net, t in cases]
    for a, b in zip(fast, exact, strict=True):
        assert b.fallback_checks > 0 and b.fallback_checks >= a.fallback_checks
        np.testing.assert_array_equal(a.moves, b.moves)
