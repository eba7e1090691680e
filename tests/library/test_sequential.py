"""Sequential-deposition packs (paper Sec. III): geometry, contacts, M, angle statistics."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg
from scipy.spatial import cKDTree

from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.packs.sequential import minimum_width, sequential

TOL = 1e-9  # overlap and touching tolerance, mean diameters

CASES = [
    dict(n_beads=300, width=12.0, alpha=1.4, dispersity="bidisperse"),
    dict(n_beads=301, width=12.0, alpha=3.5, dispersity="bidisperse"),
    dict(n_beads=300, width=12.0, alpha=6.0, dispersity="polydisperse"),
    dict(n_beads=200, width=8.0, alpha=1.0, dispersity="bidisperse"),
    dict(n_beads=200, width=9.0, alpha=2.0, dispersity="polydisperse", floor="flat"),
    dict(n_beads=300, width=12.0, alpha=3.5, dispersity="bidisperse", placement="anywhere"),
    # this one needs the fallback (no position reachable by a vertical drop) at least once
    dict(n_beads=400, width=12.0, alpha=6.0, dispersity="bidisperse", seed=3),
    # floors drawn from the pack's own size distribution
    dict(n_beads=300, width=12.0, alpha=3.5, dispersity="bidisperse", floor="drawn"),
    dict(n_beads=300, width=12.0, alpha=6.0, dispersity="polydisperse", floor="drawn"),
]


def _ids(case):
    return "-".join(str(v) for v in case.values())


@pytest.fixture(scope="module", params=CASES, ids=_ids)
def pack(request):
    return sequential(**{"seed": 7, **request.param})


def _wrap(dx, width):
    return dx - width * np.floor(dx / width + 0.5)


def _naive_replay(net, from_above):
    """Independent brute-force deposition with the same floor and radius order.

    At every step all pairs of existing beads are tried (O(N^3) in all), keeping the lowest
    upper circle intersection that is stable, overlaps nothing and, if asked, is reachable by a
    vertical drop.
    """
    width = net.box[0]
    nf = int(net.info["n_floor"])
    pos = net.positions[:nf].copy()
    rad = net.radii[:nf].copy()
    out = []
    for m in range(nf, net.n_beads):
        rr = net.radii[m]
        best_y, best = np.inf, None
        for i in range(pos.shape[0]):
            dx = _wrap(pos[:, 0] - pos[i, 0], width)
            dy = pos[:, 1] - pos[i, 1]
            a = rad[i] + rr
            b = rad + rr
            d = np.hypot(dx, dy)
            for j in range(i + 1, pos.shape[0]):
                if dx[j] == 0 or not (abs(a - b[j]) < d[j] < a + b[j]):
                    continue
                ell = (a * a - b[j] ** 2 + d[j] ** 2) / (2 * d[j])
                h = math.sqrt(a * a - ell * ell)
                e = np.array([dx[j], dy[j]]) / d[j]
                q = np.array([-e[1], e[0]]) if e[0] > 0 else np.array([e[1], -e[0]])
                p = ell * e + h * q
                if not p[0] * (p[0] - dx[j]) < 0:
                    continue
                py = pos[i, 1] + p[1]
                if py >= best_y:
                    continue
                px = (pos[i, 0] + p[0]) % width
                ddx = _wrap(pos[:, 0] - px, width)
                gap = np.hypot(ddx, pos[:, 1] - py) - rad - rr
                gap[[i, j]] = 1.0
                if np.any(gap <= -1e-10):
                    continue
                if from_above and np.any((pos[:, 1] > py) & (np.abs(ddx) < rad + rr)):
                    continue
                best_y, best = py, (px, i, j)
        px, i, j = best
        pos = np.vstack([pos, [px, best_y]])
        rad = np.append(rad, rr)
        out.append((px, best_y, i, j))
    return np.array(out)


def _all_gaps(net):
    """Surface gaps of every pair closer than the largest sum of radii (KD-tree, periodic x)."""
    width = net.box[0]
    pts = net.positions.copy()
    pts[:, 0] %= width
    tree = cKDTree(pts, boxsize=(width, 10.0 * (pts[:, 1].max() + 2.0)))
    pairs = tree.query_pairs(2.0 * net.radii.max() + 1e-6, output_type="ndarray")
    d = pts[pairs[:, 1]] - pts[pairs[:, 0]]
    d[:, 0] = _wrap(d[:, 0], width)
    gap = np.hypot(d[:, 0], d[:, 1]) - net.radii[pairs[:, 0]] - net.radii[pairs[:, 1]]
    return pairs, gap


# ------------------------------------------------------------------------------ parameters
@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        (dict(n_beads=0), "n_beads"),
        (dict(n_beads=-3), "n_beads"),
        (dict(n_beads=2.5), "n_beads"),
        (dict(n_beads=True), "n_beads"),
        (dict(n_beads="10"), "n_beads"),
        (dict(alpha=0.9), "alpha"),
        (dict(alpha=float("nan")), "alpha"),
        (dict(alpha=float("inf")), "alpha"),
        (dict(alpha="2"), "alpha"),
        (dict(dispersity="tridisperse"), "dispersity"),
        (dict(width=float("nan")), "width"),
        (dict(width=float("inf")), "width"),
        (dict(width=6.5), "width"),
        (dict(width=-10.0), "width"),
        (dict(floor="wavy"), "floor"),
        (dict(placement="rain"), "placement"),
        (dict(overlap_tol=-1.0), "overlap_tol"),
        (dict(seed=None), "seed"),
        (dict(seed=-1), "seed"),
        (dict(seed="abc"), "seed"),
    ],
)
def test_bad_parameters_raise_naming_them(kwargs, name):
    args = dict(n_beads=10, width=10.0, alpha=1.4, dispersity="bidisperse", seed=1)
    args.update(kwargs)
    with pytest.raises(ValueError, match=name):
        sequential(**args)


def test_minimum_width_is_accepted_and_documented():
    # 6 largest diameters for moderate alpha; the floor needs more for very wide size ratios.
    assert minimum_width(1.0) == pytest.approx(6.0)
    assert minimum_width(1.4) == pytest.approx(6 * 2 * 1.4 / 2.4)
    assert minimum_width(20.0) > 6 * 2 * 20 / 21
    for alpha in (1.0, 1.4, 6.0, 20.0):
        net = sequential(20, minimum_width(alpha), alpha, "polydisperse", seed=0)
        assert net.info["status"] == "ok"
    with pytest.raises(ValueError, match="width"):
        sequential(20, 0.99 * minimum_width(6.0), 6.0, seed=0)


# ------------------------------------------------------------------------------ randomness
def test_same_seed_same_pack_and_seed_kinds():
    a = sequential(200, 10.0, 1.4, seed=11)
    b = sequential(200, 10.0, 1.4, "bidisperse", 11)
    c = sequential(200, 10.0, 1.4, seed=np.random.default_rng(11))  # PCG64(11): same stream
    d = sequential(200, 10.0, 1.4, seed=np.random.SeedSequence(11))
    e = sequential(200, 10.0, 1.4, seed=12)
    for other in (b, c, d):
        np.testing.assert_array_equal(a.positions, other.positions)
        np.testing.assert_array_equal(a.radii, other.radii)
        np.testing.assert_array_equal(a.contacts, other.contacts)
    assert not np.array_equal(a.radii, e.radii)
    assert "11" in a.info["seed"] and "SeedSequence" in d.info["seed"]


# ------------------------------------------------------------------------------ radii
@pytest.mark.parametrize("alpha", [1.0, 1.4, 3.5, 6.0])
def test_bidisperse_radii_half_each_and_unit_mean_diameter(alpha):
    net = sequential(400, 12.0, alpha, seed=3)
    dep = net.radii[~net.fixed]
    big_r = 1.0 / (1.0 + alpha)
    values, counts = np.unique(np.round(dep / big_r, 12), return_counts=True)
    if alpha == 1.0:
        assert values.tolist() == [1.0] and counts.tolist() == [400]
    else:
        np.testing.assert_allclose(values, [1.0, alpha], rtol=1e-12)
        assert counts.tolist() == [200, 200]
    assert net.mean_diameter == pytest.approx(1.0, abs=1e-13)
    np.testing.assert_allclose(net.radii[net.fixed], 0.5)
    # shuffled: the large beads are not all at one end of the deposition order
    large = dep > big_r * (1 + alpha) / 2 if alpha > 1 else np.zeros(400, bool)
    if alpha > 1:
        assert 50 < np.count_nonzero(large[:200]) < 150


def test_odd_and_polydisperse_radii_rescaled_to_unit_mean():
    odd = sequential(301, 12.0, 2.0, seed=5)
    dep = odd.radii[~odd.fixed]
    assert np.unique(np.round(dep, 12)).size == 2
    assert abs(np.count_nonzero(dep < dep.mean()) - 150.5) == 0.5
    poly = sequential(1000, 12.0, 6.0, "polydisperse", seed=5)
    for net in (odd, poly):
        assert net.mean_diameter == pytest.approx(1.0, abs=1e-13)
        assert 2 * np.mean(net.radii[~net.fixed]) == pytest.approx(1.0, abs=1e-13)
    s = poly.info["radius_rescale"]
    dep = poly.radii[~poly.fixed]
    assert s == pytest.approx(1.0, abs=0.05)  # sample mean of 1000 uniform draws
    assert dep.min() >= s / 7 - 1e-15 and dep.max() <= 6 * s / 7 + 1e-15
    # uniform on [R, 6R]: the spread of the radii is that of a uniform distribution
    assert np.std(dep) == pytest.approx((5 * s / 7) / math.sqrt(12), rel=0.1)


# ------------------------------------------------------------------------------ geometry
def test_no_overlaps_and_contacts_touch(pack):
    pairs, gap = _all_gaps(pack)
    assert gap.min() > -TOL
    lengths = pack.contact_lengths()
    sums = pack.radii[pack.contacts].sum(axis=1)
    np.testing.assert_allclose(lengths, sums, atol=TOL, rtol=0)
    # every touching pair found by the KD-tree is a listed contact, except counted near-touches
    touching = {tuple(p) for p in np.sort(pairs[np.abs(gap) <= TOL], axis=1).tolist()}
    listed = {tuple(p) for p in np.sort(pack.contacts, axis=1).tolist()}
    assert listed <= touching
    assert len(touching - listed) == pack.info["n_near_contacts"]


def test_each_bead_has_two_stable_supports(pack):
    nf = pack.info["n_floor"]
    n = pack.n_beads - nf
    c = pack.contacts
    assert c.shape == (2 * n, 2)
    beads = nf + np.arange(n)
    np.testing.assert_array_equal(c[0::2, 1], beads)
    np.testing.assert_array_equal(c[1::2, 1], beads)
    assert np.all(c[:, 0] < c[:, 1])  # supports existed before the bead
    assert not np.any(pack.fixed[c].all(axis=1))  # no floor-floor contacts
    np.testing.assert_array_equal(pack.fixed, np.arange(pack.n_beads) < nf)
    # stability: x strictly between the supports, centre above the line through them
    width = pack.box[0]
    p = pack.positions[beads]
    s1 = pack.positions[c[0::2, 0]]
    s2 = pack.positions[c[1::2, 0]]
    d1 = np.column_stack([_wrap(s1[:, 0] - p[:, 0], width), s1[:, 1] - p[:, 1]])
    d2 = np.column_stack([_wrap(s2[:, 0] - p[:, 0], width), s2[:, 1] - p[:, 1]])
    assert np.all(d1[:, 0] * d2[:, 0] < 0)
    left = np.where((d1[:, 0] < 0)[:, None], d1, d2)
    right = np.where((d1[:, 0] < 0)[:, None], d2, d1)
    # the bead's centre is above the segment left -> right: cross(right - left, -left) > 0
    seg = right - left
    assert np.all(seg[:, 0] * (-left[:, 1]) - seg[:, 1] * (-left[:, 0]) > 0)
    if pack.info["parameters"]["placement"] == "from_above":
        # a bead lowered vertically lies above both supports (fallback beads excepted)
        dropped = ~np.isin(beads, pack.info["fallback_beads"])
        assert np.count_nonzero(~dropped) == pack.info["n_fallback_placements"]
        assert np.all(d1[dropped, 1] < 0) and np.all(d2[dropped, 1] < 0)
    # coordination: 2 supports plus the beads resting on it
    counts = np.bincount(c[:, 0], minlength=pack.n_beads)[beads]
    np.testing.assert_array_equal(pack.coordination()[beads], 2 + counts)


def test_fallback_is_exercised_and_recorded():
    # narrow packs of very different sizes: surfaces made only of slots happen
    net = sequential(400, 12.0, 6.0, seed=3)
    assert 1 <= net.info["n_fallback_placements"] <= 100
    assert len(net.info["fallback_beads"]) == net.info["n_fallback_placements"]
    assert all(net.info["n_floor"] <= b < net.n_beads for b in net.info["fallback_beads"])
    assert sequential(400, 12.0, 1.4, seed=3).info["n_fallback_placements"] == 0
    assert sequential(1000, 40.0, 3.5, seed=3).info["n_fallback_placements"] == 0


def test_floor_blocks_every_bead(pack):
    nf = pack.info["n_floor"]
    fl = pack.positions[:nf]
    assert np.all(np.diff(fl[:, 0]) > 0)
    width = pack.box[0]
    nxt = np.roll(fl, -1, axis=0)
    dist = np.hypot(_wrap(nxt[:, 0] - fl[:, 0], width), nxt[:, 1] - fl[:, 1])
    fr = pack.radii[:nf]
    gaps = dist - fr - np.roll(fr, -1)  # surface gaps between x-neighbours
    d_min = 2 * pack.radii[nf:].min()
    assert np.all(gaps > 0) and np.all(gaps < d_min)
    assert np.all(pack.positions[nf:, 1] > fl[:, 1].min())
    assert pack.periodic == (True, False)
    assert pack.box[1] == pytest.approx(np.max(pack.positions[:, 1] + pack.radii))
    assert pack.info["pack_height"] == pack.box[1]
    assert np.all(pack.positions[:, 0] >= 0) and np.all(pack.positions[:, 0] < width)


@pytest.mark.parametrize(
    "case",
    [
        dict(n_beads=60, width=8.0, alpha=1.4, dispersity="bidisperse"),
        dict(n_beads=60, width=10.0, alpha=3.5, dispersity="bidisperse"),
        dict(n_beads=60, width=11.0, alpha=6.0, dispersity="polydisperse"),
        dict(n_beads=60, width=10.0, alpha=3.5, dispersity="bidisperse", placement="anywhere"),
        dict(n_beads=60, width=11.0, alpha=6.0, dispersity="polydisperse", placement="anywhere"),
        dict(n_beads=60, width=10.0, alpha=3.5, dispersity="bidisperse", floor="drawn"),
    ],
    ids=_ids,
)
def test_matches_brute_force_lowest_position(case):
    """The pruned surface search places every bead exactly where an exhaustive search does."""
    net = sequential(**case, seed=21)
    assert net.info["n_fallback_placements"] == 0
    ref = _naive_replay(net, case.get("placement", "from_above") == "from_above")
    nf = net.info["n_floor"]
    np.testing.assert_allclose(net.positions[nf:], ref[:, :2], atol=1e-12, rtol=0)
    np.testing.assert_array_equal(
        np.sort(net.contacts[:, 0].reshape(-1, 2), axis=1), np.sort(ref[:, 2:].astype(int), axis=1)
    )


def test_single_bead_rests_on_two_floor_beads():
    net = sequential(1, 8.0, 1.4, seed=2)
    assert net.n_contacts == 2 and net.fixed[net.contacts[:, 0]].all()
    assert net.mean_diameter == pytest.approx(1.0)
    assert math.isnan(net.info["packing_fraction"])


# ------------------------------------------------------------------------------ contact matrix
def test_contact_matrix_square_full_rank_and_point_force_flows_down():
    net = sequential(150, 9.0, 1.4, seed=4)
    m = contact_matrix(net).toarray()
    n_dep = 150
    assert m.shape == (2 * n_dep, 2 * n_dep)
    assert np.linalg.matrix_rank(m) == 2 * n_dep
    nf = net.info["n_floor"]
    k = 100  # a bead in the middle of the deposition order
    load = np.zeros((net.n_beads, 2))
    load[nf + k] = (0.3, -1.0)
    rhs = applied_vector(net, load)
    f = scipy.linalg.solve(m, rhs)
    assert np.linalg.norm(m @ f - rhs) < 1e-10 * np.linalg.norm(rhs)
    # M is block triangular in deposition order: beads placed later carry no force, and the
    # loaded bead's own supports carry the load.
    np.testing.assert_allclose(f[2 * (k + 1) :], 0.0, atol=1e-12)
    normals = net.contact_normals()[2 * k : 2 * k + 2]
    np.testing.assert_allclose(-(normals.T @ f[2 * k : 2 * k + 2]), load[nf + k], atol=1e-12)


@pytest.mark.parametrize(
    ("alpha", "dispersity"), [(1.4, "bidisperse"), (3.5, "bidisperse"), (6.0, "polydisperse")]
)
def test_large_pack_sparse_solve(alpha, dispersity):
    net = sequential(2000, 40.0, alpha, dispersity, seed=9)
    m = contact_matrix(net)
    assert m.shape == (4000, 4000)
    lu = scipy.sparse.linalg.splu(m.tocsc())
    rng = np.random.default_rng(0)
    rhs = rng.normal(size=4000)
    f = lu.solve(rhs)
    assert np.linalg.norm(m @ f - rhs) < 1e-8 * np.linalg.norm(rhs)
    _, gap = _all_gaps(net)
    assert gap.min() > -TOL
    np.testing.assert_allclose(
        net.contact_lengths(), net.radii[net.contacts].sum(axis=1), atol=TOL, rtol=0
    )


# ------------------------------------------------------------------------------ statistics
def _angles_deg(net):
    """Angle between line of centres and the vertical, folded to [0, 90], deposited pairs."""
    n = net.contact_normals()
    keep = ~net.fixed[net.contacts].any(axis=1)
    return np.degrees(np.arccos(np.abs(n[keep, 1])))


def test_contact_angles_match_paper_table():
    """Bidisperse 1.4, N = 512: paper <theta> = 43.4 +- 0.6 deg, P(theta) peaked near 45 deg."""
    th = [_angles_deg(sequential(512, 22.6, 1.4, seed=s)) for s in range(20)]
    all_th = np.concatenate(th)
    assert all_th.mean() == pytest.approx(43.4, abs=2.0)
    hist, _ = np.histogram(all_th, bins=9, range=(0, 90), density=True)
    assert 3 <= int(np.argmax(hist)) <= 5  # maximum between 30 and 60 degrees
    assert hist[4] > 3 * hist[0] and hist[4] > 1.5 * hist[8]


def test_packing_fraction_against_grid_count():
    net = sequential(600, 12.0, 1.4, seed=8)
    y_lo, y_hi = net.info["packing_fraction_band"]
    assert y_hi - y_lo > 10
    width = net.box[0]
    gx, gy = np.meshgrid(
        (np.arange(600) + 0.5) * width / 600, y_lo + (np.arange(1000) + 0.5) * (y_hi - y_lo) / 1000
    )
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    tree = cKDTree(np.column_stack([net.positions[:, 0] % width, net.positions[:, 1]]),
                   boxsize=(width, 1e6))  # fmt: skip
    dist, idx = tree.query(pts, k=4)
    inside = np.any(dist < net.radii[idx], axis=1)
    assert net.info["packing_fraction"] == pytest.approx(inside.mean(), abs=3e-3)
    assert 0.78 < net.info["packing_fraction"] < 0.86


def test_info_records_build():
    net = sequential(100, 10.0, 1.4, seed=1)
    info = net.info
    assert info["builder"] == "sequential"
    assert info["parameters"] == dict(
        n_beads=100,
        width=10.0,
        alpha=1.4,
        dispersity="bidisperse",
        floor="bumpy",
        placement="from_above",
        overlap_tol=1e-10,
    )
    assert info["n_floor"] == int(net.fixed.sum()) and info["n_deposited"] == 100
    assert info["build_time_s"] > 0 and info["status"] == "ok"
    for key in ("stability_rule", "packing_fraction_definition"):
        assert isinstance(info[key], str) and len(info[key]) > 40


@pytest.mark.slow
@pytest.mark.parametrize(
    ("alpha", "dispersity", "paper"),
    [
        (1.4, "bidisperse", 43.4),
        (2.0, "bidisperse", 41.7),
        (3.5, "bidisperse", 45.8),
        (2.0, "polydisperse", 43.0),
        (6.0, "polydisperse", 43.5),
    ],
)
def test_contact_angle_table_slow(alpha, dispersity, paper):
    """Table AnglesVsPeakPositions within 3 degrees (the paper's values scatter by that much)."""
    th = [_angles_deg(sequential(2000, 40.0, alpha, dispersity, seed=s)) for s in range(30)]
    assert np.concatenate(th).mean() == pytest.approx(paper, abs=3.0)


@pytest.mark.parametrize(("alpha", "dispersity"), [(3.5, "bidisperse"), (3.0, "polydisperse")])
def test_drawn_floor_radii_follow_the_size_distribution(alpha, dispersity):
    net = sequential(300, 14.0, alpha, dispersity, seed=5, floor="drawn")
    nf = net.info["n_floor"]
    fr, dep = net.radii[:nf], net.radii[nf:]
    scale = net.info["radius_rescale"]
    lo, hi = scale / (1 + alpha), scale * alpha / (1 + alpha)
    assert np.all(fr >= lo - 1e-12) and np.all(fr <= hi + 1e-12)
    if dispersity == "bidisperse":
        assert set(np.round(fr, 12)) <= set(np.round(dep, 12))
    assert np.ptp(fr) > 0.3 * (hi - lo)  # sizes vary (not the unit floor)
    assert net.info["parameters"]["floor"] == "drawn"
