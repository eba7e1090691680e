"""Cluster pulls in memory (isostatic.experiments.cluster_pull; paper Sec. IV.B, Fig.
ClusterPull): the floor-cut scan against a dense SVD, the drawn cluster pull checked by force
balance and the min-norm condition, the response statistics against hand counts."""

from __future__ import annotations

import numpy as np
import pytest

from isostatic.errors import IsostaticError
from isostatic.experiments.cluster_pull import (
    choose_cut,
    cluster_pull,
    projection_groups,
    pull_cluster,
    response_columns,
    response_statistics,
    scan_floor_cuts,
)
from isostatic.floors.cuts import floor_cut
from isostatic.forcing import ResponseSettings, forcing_candidates
from isostatic.mechanics.cluster_forces import cluster_cap
from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.network import minimum_image
from isostatic.packs.jammed import jammed

#: Small depth and margin so that a 63-bead pack (box ~ 7.5 d) has forcing candidates.
SETTINGS = ResponseSettings(depth=1.0, floor_margin=0.5, rule="interior", cluster=True)


@pytest.fixture(scope="module")
def pack():
    return jammed(64, 1.4, seed=2)  # 63 beads after rattler removal, ~0.2 s


def dense_floppy_count(network) -> int:
    """dim null M^T from numpy's SVD, singular values below 1e-10 s_max counted as zero (the
    floor cuts' nonzero singular values here are >= 1e-4 s_max)."""
    m = contact_matrix(network).toarray()
    s = np.linalg.svd(m, compute_uv=False)
    return m.shape[0] - int(np.count_nonzero(s > 1e-10 * s[0]))


def test_scan_counts_k_like_a_dense_svd_and_stops_at_the_target(pack):
    rows = scan_floor_cuts([pack], [7], packs=1, height_step=2.0, null_space=99)
    heights = np.arange(0.0, pack.box[1], 2.0)
    assert [r["height"] for r in rows] == heights.tolist()  # no k = 99: every height scanned
    assert all(r["pack_index"] == 7 and r["status"] == "ok" for r in rows)
    ks = [dense_floppy_count(floor_cut(pack, h)) for h in heights]
    assert [r["k"] for r in rows] == ks
    # M is square (n = 2N on the isostatic pack), so dim null M = dim null M^T
    assert all(r["self_stress"] == r["k"] for r in rows)
    target = max(ks)
    first = ks.index(target)
    stopped = scan_floor_cuts([pack], [7], packs=1, height_step=2.0, null_space=target)
    assert len(stopped) == first + 1 and stopped[-1]["k"] == target
    chosen = choose_cut(rows, target + 1)  # nearest k, first in scan order
    assert chosen["k"] == target and chosen["height"] == heights[first]


def test_choose_cut_prefers_unambiguous_ranks():
    rows = [
        {"status": "ok", "k": 16, "ambiguous": True, "height": 0.0},
        {"status": "failed", "k": None, "ambiguous": None, "height": 2.0},
        {"status": "ok", "k": 12, "ambiguous": False, "height": 4.0},
        {"status": "ok", "k": 14, "ambiguous": False, "height": 6.0},
    ]
    assert choose_cut(rows, 16)["height"] == 6.0


def test_cluster_pull_balances_its_load_with_min_norm_forces(pack):
    heights = np.arange(0.0, pack.box[1], 2.0)
    ks = [dense_floppy_count(floor_cut(pack, h)) for h in heights]
    cut = floor_cut(pack, float(heights[int(np.argmax(ks))]))
    k = max(ks)
    assert k >= 2
    cluster, forces, info = pull_cluster(cut, SETTINGS, require_cluster=True)
    assert cluster.floppy_mode_count == k == info["solver_floppy_modes"]
    assert 2 <= cluster.n_beads <= cluster_cap(k) == cluster.max_beads
    # the applied forces sum to the unit downward net force
    np.testing.assert_allclose(cluster.bead_forces.sum(axis=0), [0.0, -1.0], atol=1e-12)
    np.testing.assert_allclose(cluster.applied.sum(axis=0), [0.0, -1.0], atol=1e-12)
    # force balance, computed here from M and the load (not the solver's own residual)
    m = contact_matrix(cut).toarray()
    rhs = applied_vector(cut, cluster.applied)
    assert np.linalg.norm(m @ forces - rhs) <= 1e-10 * np.linalg.norm(rhs)
    # min |f|^2: f has no component along the self-stress states (null M, dense SVD)
    _, s, vt = np.linalg.svd(m)
    null = vt[np.count_nonzero(s > 1e-10 * s[0]) :]
    assert null.shape[0] == k
    assert np.linalg.norm(null @ forces) <= 1e-10 * np.linalg.norm(forces)
    # the cluster is the free beads nearest the centre bead
    free = cut.free_beads()
    d = minimum_image(cut.positions[free] - cut.positions[cluster.beads[0]], cut.box, cut.periodic)
    dist = np.hypot(d[:, 0], d[:, 1])
    nearest = np.sort(dist)[: cluster.n_beads]
    got = np.sort(dist[np.isin(free, cluster.beads)])
    np.testing.assert_allclose(got, nearest)
    assert cluster.point_projection > 1e-6  # the bare point force was not balanceable alone
    # without the requirement, the candidate nearest the band's middle is taken whatever it needs
    first, _, info_first = pull_cluster(cut, SETTINGS, require_cluster=False)
    assert info_first["candidates_tried"] == 1
    cand = forcing_candidates(cut, SETTINGS)
    y = cut.positions[cand, 1]
    middle = np.array([0.5 * cut.box[0], 0.5 * (y.min() + y.max())])
    assert first.beads[0] == cand[np.argmin(np.hypot(*(cut.positions[cand] - middle).T))]
    assert info["candidates_tried"] >= 1


def columns(label_rows):
    """The arrays of a response store that the statistics read."""
    b, k, p, fk, fp, fs = label_rows
    return {
        "cluster_beads": np.array(b, dtype=np.int64),
        "floppy_modes": np.array(k, dtype=np.int64),
        "point_projection": np.array(p, dtype=np.float64),
        "pack_index": np.arange(len(b), dtype=np.int64) // 2,
        "failures/floppy_modes": np.array(fk, dtype=np.int64),
        "failures/point_projection": np.array(fp, dtype=np.float64),
        "failures/status": np.array(fs, dtype=str),
        "failures/pack_index": np.zeros(len(fk), dtype=np.int64),
    }


#: 6 ok loads on packs with k = 4 (cap 3) and k = 7 (cap 5); 2 failures, one unreachable
HAND_ROWS = (
    [1, 1, 2, 3, 1, 5],
    [4, 4, 4, 4, 7, 7],
    [0.0, 1e-14, 1e-3, 0.05, 2e-12, 0.2],
    [7, 7],
    [0.3, np.nan],
    ["unreachable", "no_candidate"],
)


def test_response_statistics_against_hand_counts():
    stats = response_statistics({"a": (columns(HAND_ROWS), {"point_id": "isotropic/x"})})
    s = stats["pooled"]
    assert (s["n_ok"], s["n_unreachable"], s["n_failed"], s["n_decided"]) == (6, 1, 2, 7)
    assert s["n_alone"] == 3 and s["single_bead_fraction"] == pytest.approx(3 / 7)
    assert s["beads_histogram"] == {"1": 3, "2": 1, "3": 1, "5": 1}
    assert s["by_k"]["4"] == {
        "loads": 4,
        "unreachable": 0,
        "cap": 3,
        "mean_beads": 1.75,
        "median_beads": 1.5,
        "max_beads": 3,
        "fraction_alone": 0.5,
        "fraction_at_cap": 0.25,
    }
    assert s["by_k"]["7"]["unreachable"] == 1 and s["by_k"]["7"]["fraction_at_cap"] == 0.5
    assert s["mean_cap"] == pytest.approx((4 * 3 + 2 * 5) / 6)
    assert s["fraction_below_cap"] == pytest.approx(4 / 6)
    ratio = 2 * np.array([1, 1, 2, 3, 1, 5]) / (np.array([4, 4, 4, 4, 7, 7]) + 2)
    assert s["components_over_k_plus_2"]["mean"] == pytest.approx(ratio.mean())
    assert s["projection_alone"]["q100"] == 2e-12 and s["projection_alone"]["q00"] == 0.0
    assert s["projection_cluster"]["q00"] == 1e-3 and s["projection_unreachable"]["q50"] == 0.3
    gap = s["gap"]
    # sorted log10: -17 (the zero, at the floor), -14, -11.7, -3, -1.3, -0.7, -0.52: widest
    # empty interval from 2e-12 to 1e-3
    assert gap["lower"] == pytest.approx(2e-12) and gap["upper"] == pytest.approx(1e-3)
    assert gap["decades"] == pytest.approx(np.log10(1e-3 / 2e-12))
    assert (gap["alone_below"], gap["cluster_above"], gap["unreachable_above"]) == (3, 3, 1)
    assert gap["cluster_below"] == gap["unreachable_below"] == gap["rejected_below_packs"] == 0
    assert stats["per_store"]["a"]["n_ok"] == 6

    groups = projection_groups({"a": columns(HAND_ROWS)})
    np.testing.assert_array_equal(groups["accepted alone"], [0.0, 1e-14, 2e-12])
    np.testing.assert_array_equal(groups["needed a cluster"], [1e-3, 0.05, 0.2])
    np.testing.assert_array_equal(groups["unreachable within the cap"], [0.3])


def test_response_columns_refuse_arrays_without_projections():
    with pytest.raises(IsostaticError, match="point_projection"):
        response_columns("old", {"cluster_beads": np.ones(2, np.int64)})


def test_cluster_pull_in_memory(pack):
    responses = {"a": (columns(HAND_ROWS), {"point_id": "isotropic/x"})}
    seen = []
    r = cluster_pull(
        [pack],
        [7],
        responses,
        settings=SETTINGS,
        null_space=99,
        packs=1,
        height_step=2.0,
        require_cluster=False,
        progress=seen.append,
    )
    rec = r.record
    assert [row["height"] for row in seen] == [row["height"] for row in rec["scan"]]
    assert rec["drawn"]["k"] == r.cluster.floppy_mode_count == max(x["k"] for x in rec["scan"])
    assert rec["drawn"]["cap"] == cluster_cap(rec["drawn"]["k"])
    assert rec["statistics"]["pooled"]["n_decided"] == 7
    assert r.forces.shape == (r.cut.n_contacts,)
    with pytest.raises(ValueError, match="packs must be an integer >= 1"):
        cluster_pull(
            [pack],
            [7],
            responses,
            settings=SETTINGS,
            null_space=16,
            packs=0,
            height_step=2.0,
            require_cluster=False,
        )
