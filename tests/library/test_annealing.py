"""Floors from paths, the exact fast null-space count and the annealing of floors."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic import ContactNetwork
from isostatic.floors.annealing import (
    _BandGraph,
    _propose,
    anneal_floor,
    choose_floor,
    lowest_eigenvalues,
    shortest_floor_path,
)
from isostatic.floors.cuts import floor_cut
from isostatic.floors.null_count import FloorNullCounter, upper_null_dimension
from isostatic.floors.paths import (
    band_beads,
    canonical_path,
    floor_from_path,
    floor_key,
    path_band,
    path_winding,
)
from isostatic.mechanics.matrices import bead_rows, contact_matrix, dynamical_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.packs.jammed import jammed
from isostatic.packs.triangular import periodic_triangular_lattice


@pytest.fixture(scope="module")
def good_pack():
    """A pack whose band around y = 1 holds zero-null-space floors (found by annealing)."""
    net = jammed(128, 1.4, 4)
    assert net.info["status"] == "isostatic"
    return net


@pytest.fixture(scope="module")
def pack():
    net = jammed(128, 1.4, 3)
    assert net.info["status"] == "isostatic"
    return net


def _dense_dim(network: ContactNetwork) -> int:
    ra = rank_analysis(network, method="dense")
    assert not ra.ambiguous
    return ra.null_space_dimension


def _perturbed_lattice(columns=6, rows=8, amplitude=0.04, seed=0):
    lat = periodic_triangular_lattice(columns, rows)
    rng = np.random.default_rng(seed)
    return lat.replace(
        positions=lat.positions + rng.uniform(-amplitude, amplitude, (lat.n_beads, 2))
    )


# --------------------------------------------------------------------------- floors from paths
@pytest.mark.parametrize("row", [0, 3, 6])
def test_row_path_reproduces_floor_cut(row):
    lat = _perturbed_lattice()
    columns = 6
    path = np.arange(row * columns, (row + 1) * columns)
    path = path[np.argsort(lat.positions[path, 0])]
    height = float(np.mean(lat.positions[path, 1]))
    cut = floor_cut(lat, height)
    assert sorted(cut.info["boundary_beads"]) == sorted(path.tolist())
    floor = floor_from_path(lat, path)
    np.testing.assert_array_equal(floor.end_active, cut.end_active)
    # Each row bead of a triangular lattice has two contacts above (up-left, up-right).
    assert int((~floor.end_active).sum()) == 2 * columns
    assert floor.info["boundary"] == "floor"
    assert floor.info["floor_path"] == path.tolist()


def test_floor_from_path_changes_only_intended_entries(pack):
    path = shortest_floor_path(pack, 4.0)
    floor = floor_from_path(pack, path)
    m0 = contact_matrix(pack).toarray()
    m1 = contact_matrix(floor).toarray()
    assert m0.shape == m1.shape == (2 * pack.n_beads, pack.n_contacts)
    on_path = np.zeros(pack.n_beads, bool)
    on_path[path] = True
    rows = bead_rows(pack)
    expected = np.zeros_like(m0, dtype=bool)
    vec = pack.contact_vectors()
    pos = {int(b): k for k, b in enumerate(path)}
    for c, (a, b) in enumerate(pack.contacts):
        for bead, other, v in ((a, b, vec[c]), (b, a, -vec[c])):
            if not on_path[bead] or on_path[other]:
                continue
            k = pos[int(bead)]
            nxt, prv = path[(k + 1) % len(path)], path[k - 1]
            d_n = pack.contact_vectors()[_contact(pack, bead, nxt)] * _sign(pack, bead, nxt)
            d_p = pack.contact_vectors()[_contact(pack, bead, prv)] * _sign(pack, bead, prv)
            t_n, t_p, t_c = (np.arctan2(d[1], d[0]) for d in (d_n, d_p, v))
            if (t_c - t_n) % (2 * np.pi) < (t_p - t_n) % (2 * np.pi):
                expected[rows[bead] : rows[bead] + 2, c] = True
    changed = m0 != m1
    np.testing.assert_array_equal(changed, expected & (m0 != 0))
    assert np.all(m1[expected] == 0.0)
    assert changed.any()
    # Every contact keeps at least its other end: no column vanishes.
    assert np.all(np.abs(m1).sum(axis=0) > 0)


def _contact(net, a, b):
    hit = np.flatnonzero(
        ((net.contacts[:, 0] == a) & (net.contacts[:, 1] == b))
        | ((net.contacts[:, 0] == b) & (net.contacts[:, 1] == a))
    )
    return int(hit[0])


def _sign(net, a, b):
    return 1.0 if net.contacts[_contact(net, a, b), 0] == a else -1.0


def test_floor_from_path_rejects_bad_paths(pack):
    path = shortest_floor_path(pack, 4.0)
    with pytest.raises(ValueError, match="not in contact"):
        floor_from_path(pack, path[::2])
    with pytest.raises(ValueError, match="repeats a bead"):
        floor_from_path(pack, np.concatenate([path, path]))
    with pytest.raises(ValueError, match="winding"):
        floor_from_path(pack, [path[0], path[1]])
    with pytest.raises(ValueError, match="boundary"):
        floor_from_path(floor_from_path(pack, path), path)


# --------------------------------------------------------------------------- exact fast count
def _random_floors(net, height, half_width, count, seed):
    res = anneal_floor(
        net,
        steps=6 * count,
        seed=seed,
        height=height,
        band_half_width=half_width,
        temperature=50.0,
        record_paths=True,
        confine=True,
    )
    seen, paths = set(), []
    for p in res.visited:
        key = tuple(sorted(p.tolist()))
        if key not in seen:
            seen.add(key)
            paths.append(p)
    return paths[:count]


@pytest.mark.parametrize("seed,height", [(0, 2.0), (1, 6.5)])
def test_fast_count_equals_dense_svd(pack, seed, height):
    band = band_beads(pack, height, 2.0)
    counter = FloorNullCounter(pack, band)
    paths = _random_floors(pack, height, 2.0, 25, seed)
    assert len(paths) >= 15
    dims = []
    for p in paths:
        fast = counter.count_detail(p)
        dims.append(fast.dimension)
        assert fast.dimension == _dense_dim(floor_from_path(pack, p))
    assert counter.n_reduced >= 0.9 * len(paths)
    assert len(set(dims)) >= 2  # the floors really differ


def test_fast_count_on_second_pack_and_lattice():
    net = jammed(64, 1.4, 11)
    band = band_beads(net, 1.0, 1.5)
    counter = FloorNullCounter(net, band)
    for p in _random_floors(net, 1.0, 1.5, 10, 5):
        assert counter.count(p) == _dense_dim(floor_from_path(net, p))
    lat = _perturbed_lattice(8, 10, 0.05, 3)
    row = np.arange(3 * 8, 4 * 8)
    row = row[np.argsort(lat.positions[row, 0])]
    h = float(lat.positions[row, 1].mean())
    counter = FloorNullCounter(lat, band_beads(lat, h, 0.7))
    assert counter.count(row) == _dense_dim(floor_from_path(lat, row))


def test_counter_rejects_path_outside_band(pack):
    counter = FloorNullCounter(pack, band_beads(pack, 2.0, 1.0))
    far = shortest_floor_path(pack, 7.0, band_half_width=1.5)
    with pytest.raises(ValueError, match="band"):
        counter.count(far)


def test_path_band_follows_the_path(pack):
    path = shortest_floor_path(pack, 3.0, band_half_width=1.5)
    band = path_band(pack, path, 1.0)
    assert band[path].all()
    # Every band bead is within 1 of the path's piecewise-linear height at its x, and beads
    # well away from the path are not in the band.
    pos = pack.positions
    ly = pack.box[1]
    dy = np.abs(((pos[:, 1] - 3.0) + 0.5 * ly) % ly - 0.5 * ly)
    far = dy > 1.0 + dy[path].max()
    assert not band[far].any()
    assert 0 < band.sum() < pack.n_beads // 2
    wide = path_band(pack, path, 2.0)
    assert np.all(wide[band]) and wide.sum() > band.sum()
    with pytest.raises(ValueError, match="half_width"):
        path_band(pack, path, 0.5 * pack.box[1])


def test_unconfined_annealing_counts_exactly_where_the_floor_migrates(pack):
    res = anneal_floor(pack, steps=300, seed=3, height=2.0, band_half_width=1.0, record_paths=True)
    start_band = band_beads(pack, 2.0, 1.0)
    distinct = {tuple(p.tolist()): p for p in res.visited}
    left = [p for p in distinct.values() if not start_band[p].all()]
    assert left, "the floor never left its starting band"
    assert res.counters_built >= 2
    # Energies of the recorded floors (several counters answered) equal a dense SVD.
    for t in np.flatnonzero(res.accepted)[:12]:
        p = res.visited[t]
        assert res.energies[t + 1] == _dense_dim(floor_from_path(pack, p))
    for p in left[:4]:
        assert path_winding(pack, p) == (1, 0)
    confined = anneal_floor(
        pack, steps=300, seed=3, height=2.0, band_half_width=1.0, record_paths=True, confine=True
    )
    assert confined.counters_built == 1
    assert all(start_band[p].all() for p in confined.visited)


# --------------------------------------------------------------------------- annealing
def _three_rings(m=8):
    """Bottom ring b, top rings t and u; the only detour from b0 to b2 wraps x twice."""
    b = [(k, 10.0) for k in range(m)]
    t = [(k + 0.5, 10.6) for k in range(m)]
    u = [(k + 0.25, 11.2) for k in range(m)]
    pos = np.array(b + t + u)
    ib, it, iu = (lambda k: k % m), (lambda k: m + k % m), (lambda k: 2 * m + k % m)
    contacts = [(ib(k), ib(k + 1)) for k in range(m)]
    contacts += [(it(k), it(k + 1)) for k in range(m)]
    contacts += [(iu(k), iu(k + 1)) for k in range(m)]
    contacts += [(ib(0), it(0)), (it(3), iu(4)), (iu(1), ib(2))]
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.25),
        np.array(contacts),
        box=(float(m), 24.0),
        periodic=(True, True),
    )


def test_proposal_that_wraps_twice_is_rejected():
    net = _three_rings()
    band = band_beads(net, 10.6, 1.0)
    assert band.all()
    graph = _BandGraph(net, band)
    path = list(range(8))
    assert path_winding(net, path) == (1, 0)
    candidate, reason = _propose(graph, path, 0, 2, max_stretch=100.0)
    assert candidate is None and reason == "wraps"
    # With the default stretch limit the detour (length ~11) is "much longer": no path.
    candidate, reason = _propose(graph, path, 0, 2, max_stretch=3.0)
    assert candidate is None and reason == "no_path"


def test_annealing_never_accepts_a_double_wrap():
    net = _three_rings()
    res = anneal_floor(
        net,
        steps=60,
        seed=4,
        start=list(range(8)),
        band_half_width=1.3,
        max_stretch=100.0,
        max_span=3,
        temperature=100.0,
        record_paths=True,
    )
    assert res.rejections["wraps"] > 0
    for p in res.visited:
        assert path_winding(net, p) == (1, 0)
        floor_from_path(net, p)  # a valid floor path


def test_annealing_pack_history_and_zero_floors(good_pack):
    pack = good_pack
    res = anneal_floor(pack, steps=500, seed=0, height=1.0, band_half_width=2.0, record_paths=True)
    assert res.energies.shape == (501,)
    assert res.accepted.shape == res.proposed_energy.shape == (500,)
    assert 0 < res.acceptance_rate < 1
    # The energy history is that of the recorded paths and proposals are honoured.
    assert np.all(res.energies[1:][res.accepted] == res.proposed_energy[res.accepted])
    assert np.all(res.energies[1:][~res.accepted] == res.energies[:-1][~res.accepted])
    for p in res.visited:
        assert path_winding(pack, p) == (1, 0)
    assert res.best_energy == res.energies.min()
    assert _dense_dim(floor_from_path(pack, res.best_path)) == res.best_energy
    assert len(res.zero_null_floors) >= 1
    assert res.best_energy == 0
    for p in res.zero_null_floors[:10]:
        assert _dense_dim(floor_from_path(pack, p)) == 0
    keys = {tuple(sorted(p.tolist())) for p in res.zero_null_floors}
    assert len(keys) == len(res.zero_null_floors)


def test_floor_key_identifies_floors_with_the_same_matrix(good_pack):
    pack = good_pack
    res = anneal_floor(pack, steps=500, seed=0, height=1.0, band_half_width=2.0, record_paths=True)
    by_key: dict = {}
    for p in res.visited:
        by_key.setdefault(floor_key(pack, p), {})[canonical_path(p.tolist())] = p
    shared = [paths for paths in by_key.values() if len(paths) > 1]
    assert shared, "expected distinct cycles that cut the same ends"
    for paths in shared[:5]:
        first, *others = paths.values()
        m0 = contact_matrix(floor_from_path(pack, first))
        for p in others:
            assert (contact_matrix(floor_from_path(pack, p)) != m0).nnz == 0
    # Different keys are different matrices.
    keys = list(by_key)[:6]
    mats = [contact_matrix(floor_from_path(pack, next(iter(by_key[k].values())))) for k in keys]
    for i in range(len(mats)):
        for j in range(i):
            assert (mats[i] != mats[j]).nnz > 0


def test_annealing_is_reproducible_from_seed(pack):
    a = anneal_floor(pack, steps=80, seed=7, height=5.0)
    b = anneal_floor(pack, steps=80, seed=7, height=5.0)
    np.testing.assert_array_equal(a.energies, b.energies)
    np.testing.assert_array_equal(a.final_path, b.final_path)
    c = anneal_floor(pack, steps=80, seed=7, height=5.0, jitter=1.0)
    d = anneal_floor(pack, steps=80, seed=7, height=5.0, jitter=1.0)
    np.testing.assert_array_equal(c.energies, d.energies)
    assert all(path_winding(pack, p) == (1, 0) for p in (c.final_path, c.best_path))


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"steps": -1}, "steps"),
        ({"max_span": 1}, "max_span"),
        ({"max_stretch": 0.5}, "max_stretch"),
        ({"temperature": 0.0}, "temperature"),
        ({"band_half_width": 50.0}, "half_width"),
        ({"jitter": -1.0}, "jitter"),
    ],
)
def test_anneal_rejects_bad_parameters(pack, kwargs, match):
    with pytest.raises(ValueError, match=match):
        anneal_floor(pack, seed=0, **kwargs)


# --------------------------------------------------------------------------- choosing a floor
def test_lowest_eigenvalues_match_dense(pack):
    floor = floor_from_path(pack, shortest_floor_path(pack, 4.0))
    hc = floor_cut(pack, 4.0)
    for net in (floor, hc):
        dense = np.linalg.eigvalsh(dynamical_matrix(net).toarray())[:5]
        np.testing.assert_allclose(lowest_eigenvalues(net, 5), dense, rtol=1e-7, atol=1e-12)


def test_choose_floor_picks_closest_spectrum(good_pack):
    pack = good_pack
    res = anneal_floor(pack, steps=500, seed=0, height=1.0, band_half_width=2.0)
    floors = [floor_from_path(pack, p) for p in res.zero_null_floors[:4]]
    assert len(floors) >= 2
    ref = lowest_eigenvalues(floors[1], 4)
    choice = choose_floor(floors, np.vstack([ref, ref]))
    assert choice.index == 1
    assert choice.distances[1] == pytest.approx(0.0, abs=1e-8)
    assert choice.eigenvalues.shape == (len(floors), 4)
    with pytest.raises(ValueError, match="candidates"):
        choose_floor([], ref)
    with pytest.raises(ValueError, match="positive"):
        choose_floor(floors, -ref)


def test_counter_falls_back_to_full_rank_when_undecided(pack):
    band = band_beads(pack, 2.0, 1.5)
    counter = FloorNullCounter(pack, band)
    path = shortest_floor_path(pack, 2.0)
    counter._sigma_k = 1e-12  # a K this ill-conditioned cannot certify the reduced count
    res = counter.count_detail(path)
    assert res.method == "full"
    assert counter.n_full == 1
    assert res.dimension == _dense_dim(floor_from_path(pack, path))


# --------------------------------------------------------------------------- ambiguous counts
def test_upper_null_dimension_counts_the_ambiguous_zone_as_zero():
    # Singular values 1, 0.5, 5e-10 (within GAP_FACTOR = 10 of the tolerance 1e-10: the package
    # rule cannot decide) and 0: the package count is 1 and ambiguous, the upper count 2.
    u = np.linalg.qr(np.random.default_rng(0).standard_normal((5, 5)))[0]
    v = np.linalg.qr(np.random.default_rng(1).standard_normal((4, 4)))[0]
    s = np.zeros((5, 4))
    s[np.arange(4), np.arange(4)] = [1.0, 0.5, 5e-10, 0.0]
    a = u @ s @ v.T
    ra = rank_analysis(a, method="dense")
    assert ra.ambiguous and ra.null_space_dimension == 1
    assert upper_null_dimension(a) == 2
    s[2, 2] = 1e-3  # an unambiguous matrix: the upper count is the package count
    assert upper_null_dimension(u @ s @ v.T) == 1


def _ambiguous_full_rank(monkeypatch):
    """Make every full count report the package rule's ambiguity (as on the N = 1,024 floor
    of issue 12, smallest nonzero singular value 6.0e-10 against the tolerance 2.3e-10)."""
    import dataclasses

    import isostatic.floors.null_count as nc

    real = nc._robust_rank

    def fake(floor, rtol):
        ra = real(floor, rtol)
        return dataclasses.replace(ra, ambiguous=rtol == nc.RANK_RTOL)

    monkeypatch.setattr(nc, "_robust_rank", fake)


def test_ambiguous_floor_is_counted_at_its_upper_value(pack, monkeypatch):
    _ambiguous_full_rank(monkeypatch)
    counter = FloorNullCounter(pack, band_beads(pack, 2.0, 1.5))
    counter._sigma_k = 1e-12  # force the full route
    path = shortest_floor_path(pack, 2.0)
    res = counter.count_detail(path)  # must not raise
    assert res.method == "ambiguous"
    assert counter.n_ambiguous == 1 and counter.n_full == 1
    floor = floor_from_path(pack, path)
    # Upper value: singular values up to GAP_FACTOR * tolerance taken as zero; never below
    # the package count (here the floor is unambiguous in truth, so they agree).
    assert res.dimension == upper_null_dimension(floor) >= _dense_dim(floor)


def test_annealing_goes_on_through_ambiguous_floors(pack, monkeypatch):
    import isostatic.floors.null_count as nc

    _ambiguous_full_rank(monkeypatch)
    # Every count takes the full route (as for a band whose rest cannot certify a count).
    monkeypatch.setattr(nc.FloorNullCounter, "_reduced", lambda self, p: (None, 0.0, np.inf))
    res = anneal_floor(pack, steps=15, seed=3, height=5.0)
    assert res.energies.shape == (16,)
    evaluated = int((res.proposed_energy >= 0).sum()) + 1
    assert res.n_ambiguous == res.n_full == evaluated
    for p in res.zero_null_floors:  # an ambiguous floor is never a zero floor
        assert upper_null_dimension(floor_from_path(pack, p)) == 0


# --------------------------------------------------------------------------- search options
def test_null_weights_locate_the_null_vectors(pack):
    band = band_beads(pack, 2.0, 2.0)
    counter = FloorNullCounter(pack, band)
    path = shortest_floor_path(pack, 2.0, band_half_width=2.0)
    dim = counter.count(path)
    assert dim >= 1
    contacts, weights = counter.null_weights(path, dim)
    # Independent: the dense null space of the floor's M, weight per contact.
    floor = floor_from_path(pack, path)
    null = rank_analysis(floor, method="dense", vectors=True).null_space
    assert null.shape[1] == dim
    dense_w = (null**2).sum(axis=1)
    # The reduced weights are the dense ones on the band's contacts (the reduced frame's null
    # vectors are M's, up to a rotation within the null space that the sum of squares does not
    # see), and the band holds most of the weight (null vectors decay over ~3 d from a floor).
    np.testing.assert_allclose(weights, dense_w[contacts], atol=1e-8)
    assert dense_w.sum() == pytest.approx(dim, rel=1e-10)
    assert dense_w[contacts].sum() > 0.5 * dim


def test_search_options_keep_the_history_consistent(good_pack):
    res = anneal_floor(
        good_pack, steps=300, seed=2, height=1.0, band_half_width=2.0, jitter=0.3,
        max_span=10, local_detours=True, aim=0.7, restart_after=40,
    )  # fmt: skip
    assert res.energies.shape == (301,)
    assert res.best_energy == res.energies.min() == 0
    assert res.first_zero_step == int(np.argmax(res.energies == 0))
    for p in res.zero_null_floors[:5]:
        assert _dense_dim(floor_from_path(good_pack, p)) == 0
    again = anneal_floor(
        good_pack, steps=300, seed=2, height=1.0, band_half_width=2.0, jitter=0.3,
        max_span=10, local_detours=True, aim=0.7, restart_after=40,
    )  # fmt: skip
    np.testing.assert_array_equal(res.energies, again.energies)


def test_restarts_return_to_the_best_floor(pack):
    res = anneal_floor(
        pack, steps=200, seed=1, height=5.0, restart_after=10, schedule="constant",
        temperature=0.05, record_paths=True,
    )  # fmt: skip
    assert res.restarts >= 1
    assert res.best_energy == res.energies.min()


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"aim": 1.5}, "aim"),
        ({"restart_after": 0}, "restart_after"),
        ({"schedule": "x"}, "schedule"),
    ],
)
def test_anneal_rejects_bad_search_options(pack, kwargs, match):
    with pytest.raises(ValueError, match=match):
        anneal_floor(pack, seed=0, **kwargs)


def test_floor_frame_puts_the_floor_at_the_bottom(good_pack):
    from isostatic.floors.paths import floor_frame

    res = anneal_floor(good_pack, steps=100, seed=0, height=1.0, band_half_width=2.0)
    path = res.best_path
    floor = floor_from_path(good_pack, path)
    framed = floor_frame(floor)
    # Only whole periods in y: same contact vectors, same M.
    shift = (framed.positions - floor.positions) / np.array(good_pack.box)
    np.testing.assert_allclose(shift, np.round(shift), atol=1e-12)
    np.testing.assert_allclose(framed.contact_vectors(), floor.contact_vectors(), atol=1e-12)
    np.testing.assert_allclose(
        contact_matrix(framed).toarray(), contact_matrix(floor).toarray(), atol=1e-12
    )  # round-off of the shifted positions only
    # Path beads within one contact of each other along the cycle, the rest above the floor
    # and within one period of it.
    y = framed.positions[:, 1]
    others = np.setdiff1d(np.arange(good_pack.n_beads), path)
    assert y[others].min() >= y[path].min() - 1.0
    assert y[others].max() <= y[path].max() + good_pack.box[1]
    assert abs(framed.info["floor_height"] - y[path].mean()) < 1e-12
    with pytest.raises(ValueError, match="floor_path"):
        floor_frame(good_pack)


def test_unconfined_run_starts_from_any_floor(pack):
    # A floor that has migrated (a best floor to restart from) need not fit a horizontal band.
    first = anneal_floor(pack, steps=150, seed=3, height=2.0, band_half_width=1.0)
    res = anneal_floor(pack, steps=5, seed=1, start=first.final_path, band_half_width=1.0)
    assert res.energies[0] == _dense_dim(floor_from_path(pack, first.final_path))
