"""The linear-response engine: M, D, rank counts, force solves and cluster forces."""

from __future__ import annotations

import numpy as np
import pytest

import isostatic as iso
from isostatic.mechanics.cluster_forces import cluster_force
from isostatic.mechanics.rank import RANK_RTOL, rank_analysis
from isostatic.mechanics.solvers import ForceSolver, solve_forces
from networks import (
    PAPER_F,
    PAPER_M,
    dense_min_norm,
    henneberg,
    hyperstatic,
    remove_contacts,
    three_bead_network,
)

S3, S2 = np.sqrt(3.0), np.sqrt(2.0)


def unit_down(network: iso.ContactNetwork, bead: int) -> np.ndarray:
    load = np.zeros((network.n_beads, 2))
    load[bead] = (0.0, -1.0)
    return load


# --------------------------------------------------------------------------- paper example
def test_three_bead_contact_matrix_matches_paper():
    m = iso.contact_matrix(three_bead_network()).toarray()
    np.testing.assert_allclose(m, PAPER_M, atol=1e-12, rtol=0)


@pytest.mark.parametrize("method", ["auto", "lu", "normal", "deflated", "dense", "lsqr", "lsmr"])
def test_three_bead_forces_match_paper(method):
    net = three_bead_network()
    sol = solve_forces(net, unit_down(net, 0), method=method)
    tol = 1e-12 if method not in ("lsqr", "lsmr") else 1e-10
    np.testing.assert_allclose(sol.forces, PAPER_F, atol=tol, rtol=0)
    assert sol.residual < 1e-12
    if method == "auto":
        assert sol.method == "lu"


def test_dynamical_matrix_is_m_mt_and_matches_appendix_a():
    net = three_bead_network()
    d = iso.dynamical_matrix(net).toarray()
    np.testing.assert_allclose(d, PAPER_M @ PAPER_M.T, atol=1e-14)
    # Appendix A: D_{ix,jx} = -cos^2(theta_ij) for contacting i != j (beads 1 and 2: 240 deg).
    np.testing.assert_allclose(d[0, 2], -(np.cos(np.deg2rad(240)) ** 2), atol=1e-14)
    np.testing.assert_allclose(d[1, 3], -(np.sin(np.deg2rad(240)) ** 2), atol=1e-14)


# --------------------------------------------------------------------------- random networks
def _networks(n_free):
    base = henneberg(n_free, seed=n_free)
    yield "isostatic", base
    yield "hyperstatic+3", hyperstatic(base, 3, seed=1)
    yield "hyperstatic+many", hyperstatic(base, max(10, n_free // 5), seed=2)
    yield "rank-deficient", remove_contacts(hyperstatic(base, 4, seed=3), 9, seed=4)


@pytest.mark.parametrize("n_free", [50, 300, pytest.param(800, marks=pytest.mark.slow)])
def test_forces_match_dense_min_norm(n_free):
    rng = np.random.default_rng(n_free)
    for label, net in _networks(n_free):
        m = iso.contact_matrix(net)
        exact = rank_analysis(net, method="dense", vectors=True)
        sparse = rank_analysis(net, method="sparse")
        assert sparse.rank == exact.rank, label
        assert iso.null_space_dimension(net) == exact.null_space_dimension, label
        assert iso.floppy_mode_count(net) == exact.floppy_mode_count, label
        # A consistent load: F = M f0 for random f0; plus, on full-row-rank M, point forces.
        loads = [m @ rng.standard_normal(m.shape[1])]
        if exact.floppy_mode_count == 0:
            loads.append(iso.applied_vector(net, unit_down(net, net.n_beads - 1)))
        for rhs in loads:
            ref = dense_min_norm(net, rhs)
            for method in ("auto", "dense"):
                sol = ForceSolver(net, method).solve_rhs(rhs)
                err = np.linalg.norm(sol.forces - ref) / np.linalg.norm(ref)
                assert err < 1e-9, (label, method, err)
                assert sol.residual < 1e-10, (label, method, sol.residual)


@pytest.mark.slow
def test_forces_match_dense_min_norm_2000():
    rng = np.random.default_rng(7)
    for label, net in _networks(2000):
        m = iso.contact_matrix(net)
        exact = rank_analysis(net, method="dense")
        assert rank_analysis(net, method="sparse").rank == exact.rank, label
        rhs = m @ rng.standard_normal(m.shape[1])
        ref = dense_min_norm(net, rhs)
        sol = ForceSolver(net).solve_rhs(rhs)
        assert np.linalg.norm(sol.forces - ref) / np.linalg.norm(ref) < 1e-9, label
        assert sol.residual < 1e-10


def test_hyperstatic_solution_is_min_norm_and_orthogonal_to_self_stress():
    net = hyperstatic(henneberg(200, seed=5), 60, seed=6)
    analysis = rank_analysis(net, method="dense", vectors=True)
    assert analysis.null_space_dimension == 60
    sol = solve_forces(net, unit_down(net, net.n_beads - 3))
    # Min-norm <=> no component along the states of self-stress.
    assert np.abs(analysis.null_space.T @ sol.forces).max() < 1e-10
    assert sol.method == "normal"
    assert (sol.matrix_rank, sol.self_stress_count, sol.floppy_mode_count) == (
        analysis.rank,
        60,
        0,
    )


def test_large_degenerate_null_space_counted_exactly_by_sparse_method():
    # 150 states of self-stress: an exactly degenerate zero cluster, where single-vector
    # Lanczos (eigsh) miscounts.
    net = hyperstatic(henneberg(400, seed=8), 150, seed=9)
    assert rank_analysis(net, method="sparse").null_space_dimension == 150
    assert rank_analysis(net, method="dense").null_space_dimension == 150


def test_inconsistent_load_raises_specific_error():
    net = remove_contacts(henneberg(120, seed=10), 5, seed=11)
    assert iso.floppy_mode_count(net) >= 5
    for method in ("auto", "deflated", "dense"):
        with pytest.raises(iso.InconsistentLoadError, match="not in the image of M") as info:
            solve_forces(net, unit_down(net, net.n_beads - 1), method=method)
        assert info.value.projection > 1e-8
    # Iterative methods cannot know the image: their least-squares answer fails the residual check.
    with pytest.raises(iso.ForceBalanceError, match="residual"):
        solve_forces(net, unit_down(net, net.n_beads - 1), method="lsqr")


def test_stacked_loads_share_one_factorisation():
    net = henneberg(300, seed=12)
    free = net.free_beads()
    loads = np.zeros((20, net.n_beads, 2))
    for k, bead in enumerate(free[-20:]):
        loads[k, bead] = (np.cos(k), -1.0)
    solver = ForceSolver(net)
    stacked = solver.solve(loads)
    assert stacked.forces.shape == (20, net.n_contacts)
    for k in range(20):
        single = solver.solve(loads[k])
        np.testing.assert_allclose(stacked.forces[k], single.forces, atol=1e-13)
    assert np.all(stacked.residual < 1e-12)


def test_newton_third_law_and_total_force_balance():
    net = hyperstatic(henneberg(250, seed=13), 20, seed=14)
    load = unit_down(net, net.n_beads - 1)
    load[net.n_beads - 5] = (0.3, 0.2)
    f = solve_forces(net, load).forces
    normals = net.contact_normals()
    on_bead = np.zeros((net.n_beads, 2))
    # A compressive force pushes i away from j (-n_ij) and j away from i (+n_ij).
    np.add.at(on_bead, net.contacts[:, 0], -f[:, None] * normals)
    np.add.at(on_bead, net.contacts[:, 1], f[:, None] * normals)
    np.testing.assert_allclose(on_bead.sum(axis=0), 0.0, atol=1e-12)  # third law
    free = ~net.fixed
    np.testing.assert_allclose(on_bead[free] + load[free], 0.0, atol=1e-10)  # balance per bead
    # The floor beads take exactly the total applied load.
    np.testing.assert_allclose(on_bead[net.fixed].sum(axis=0), load[free].sum(axis=0), atol=1e-10)


def test_point_force_only_loads_beads_below_in_sequential_like_network():
    # In a Henneberg network each bead rests on earlier beads: a force on bead b can only load
    # the contacts of b and of beads placed before it.
    net = henneberg(200, seed=15)
    bead = net.n_beads - 60
    f = solve_forces(net, unit_down(net, bead)).forces
    later = net.contacts[:, 0] > bead
    assert np.abs(f[later]).max() < 1e-13


# --------------------------------------------------------------------------- cluster forces
def _floppy_top_network():
    base = henneberg(300, seed=16)
    # Remove 3 of the top beads' supports: floppy modes localised at the top of the pack.
    top = np.flatnonzero(base.contacts[:, 0] >= base.n_beads - 40)
    rng = np.random.default_rng(17)
    drop = rng.choice(top, 3, replace=False)
    keep = np.setdiff1d(np.arange(base.n_contacts), drop)
    return base.replace(contacts=base.contacts[keep], end_active=None)


def test_cluster_force_is_balanceable_sums_to_net_force_and_is_minimal():
    net = _floppy_top_network()
    solver = ForceSolver(net)
    assert solver.method == "deflated"
    k = solver.floppy_modes.shape[1]
    assert k >= 3
    # A forcing bead whose point force excites the floppy modes.
    v = solver.floppy_modes
    rows = iso.bead_rows(net)
    weight = np.array([np.linalg.norm(v[rows[i] : rows[i] + 2]) for i in net.free_beads()])
    centre = int(net.free_beads()[np.argsort(weight)[-8]])
    with pytest.raises(iso.InconsistentLoadError):
        solver.solve(unit_down(net, centre))
    cf = cluster_force(net, centre, (0.0, -1.0), solver=solver)
    np.testing.assert_allclose(cf.applied.sum(axis=0), (0.0, -1.0), atol=1e-12)
    sol = solver.solve(cf.applied)
    assert sol.residual < 1e-10
    assert cf.beads[0] == centre and cf.n_beads == len(cf.beads)
    if cf.n_beads > 1:
        with pytest.raises(iso.InconsistentLoadError):
            cluster_force(net, centre, (0.0, -1.0), solver=solver, max_beads=cf.n_beads - 1)
    # Independent check of the energy minimum on the same cluster: dense pseudo-inverse and a
    # brute-force null-space parametrisation of the constraints.
    m = iso.contact_matrix(net).toarray()
    pinv = np.linalg.pinv(m, rcond=RANK_RTOL)
    u, _, _ = np.linalg.svd(m)
    v = u[:, u.shape[1] - k :]
    cols = np.concatenate([[rows[i], rows[i] + 1] for i in cf.beads])
    b = np.zeros((m.shape[0], cols.size))
    b[cols, np.arange(cols.size)] = 1
    c = np.vstack([v.T @ b, np.tile(np.eye(2), cf.n_beads)])
    target = np.concatenate([np.zeros(k), [0.0, -1.0]])
    a0 = np.linalg.lstsq(c, target, rcond=None)[0]
    _, sc, vt = np.linalg.svd(c)
    z = vt[int(np.sum(sc > 1e-12 * sc[0])) :].T
    q = pinv @ b
    best = a0 + z @ np.linalg.lstsq(q @ z, -(q @ a0), rcond=None)[0] if z.size else a0
    np.testing.assert_allclose(np.linalg.norm(sol.forces), np.linalg.norm(q @ best), rtol=1e-8)


def test_cluster_force_on_full_rank_network_is_the_point_force():
    net = henneberg(100, seed=18)
    cf = cluster_force(net, net.n_beads - 1, (0.2, -1.0))
    assert cf.n_beads == 1 and cf.floppy_mode_count == 0
    np.testing.assert_allclose(cf.applied[net.n_beads - 1], (0.2, -1.0))


# --------------------------------------------------------------------------- bad input
def test_bad_input_raises_clear_errors():
    net = three_bead_network()
    pos = net.positions.copy()
    pos[1, 0] = np.nan
    with pytest.raises(iso.NetworkValidationError, match=r"positions.*non-finite"):
        iso.ContactNetwork(pos, net.radii, net.contacts, fixed=net.fixed)
    with pytest.raises(iso.NetworkValidationError, match=r"outside 0\.\.5"):
        iso.ContactNetwork(net.positions, net.radii, [[0, 1], [2, 9]])
    with pytest.raises(iso.NetworkValidationError, match="zero length"):
        p = net.positions.copy()
        p[2] = p[0]
        iso.ContactNetwork(p, net.radii, [[0, 2]])
    with pytest.raises(iso.NetworkValidationError, match="self-contact"):
        iso.ContactNetwork(net.positions, net.radii, [[1, 1]])
    with pytest.raises(iso.NetworkValidationError, match="duplicate"):
        iso.ContactNetwork(net.positions, net.radii, [[0, 1], [1, 0]])
    with pytest.raises(iso.NetworkValidationError, match="radii"):
        iso.ContactNetwork(net.positions, np.ones(5), [[0, 1]])
    with pytest.raises(iso.NetworkValidationError, match="box is required"):
        iso.ContactNetwork(net.positions, net.radii, [[0, 1]], periodic=(True, False))
    with pytest.raises(iso.NetworkValidationError, match=r"applied force must have shape"):
        solve_forces(net, np.zeros((4, 2)))
    with pytest.raises(iso.NetworkValidationError, match="non-finite"):
        solve_forces(net, np.full((6, 2), np.inf))
    with pytest.raises(ValueError, match="method must be one of"):
        solve_forces(net, unit_down(net, 0), method="qr")


def test_network_is_immutable():
    net = three_bead_network()
    with pytest.raises(ValueError):
        net.positions[0, 0] = 1.0
    with pytest.raises(AttributeError):
        net.box = (1.0, 1.0)


def test_periodic_minimum_image_in_contact_matrix():
    # Two beads across the periodic x boundary: the contact normal points through the edge.
    net = iso.ContactNetwork(
        [[0.2, 0.5], [9.8, 0.5]], [0.25, 0.25], [[0, 1]], box=(10.0, 10.0), periodic=(True, True)
    )
    np.testing.assert_allclose(net.contact_vectors(), [[-0.4, 0.0]], atol=1e-12)
    np.testing.assert_allclose(iso.contact_matrix(net).toarray()[:, 0], [-1, 0, 1, 0], atol=1e-12)
    # A periodic network has two floppy translations.
    assert iso.floppy_mode_count(net) == 3  # two translations + the free transverse motion


def test_end_active_removes_only_that_end():
    net = three_bead_network()
    cut = net.replace(end_active=np.array([[False, True]] + [[True, True]] * 5))
    m_full = iso.contact_matrix(net).toarray()
    m_cut = iso.contact_matrix(cut).toarray()
    diff = np.argwhere(np.abs(m_full - m_cut) > 0)
    assert sorted(map(tuple, diff.tolist())) == [(0, 0), (1, 0)]  # bead 0's rows of contact A


def test_condition_estimate_and_ill_conditioning_reported():
    net = henneberg(400, seed=19)
    sol = solve_forces(net, unit_down(net, net.n_beads - 1))
    exact = rank_analysis(net, method="dense")
    # The 1-norm estimate is within a factor sqrt(m) of the exact 2-norm condition number.
    ratio = sol.condition_estimate / exact.condition_number
    assert 1 / np.sqrt(800) < ratio < np.sqrt(800)
    assert sol.max_abs_force == pytest.approx(np.abs(sol.forces).max())


def test_structural_rank_is_the_maximum_matching_size_on_any_ordering():
    """structural_rank permutes before matching (speed); the count must equal a brute-force
    maximum matching (networkx-free: augmenting paths by hand) and SciPy's unpermuted count."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import structural_rank as scipy_structural_rank

    from isostatic.mechanics.solvers import structural_rank

    rng = np.random.default_rng(5)
    for trial in range(30):
        m, n = rng.integers(1, 12, size=2)
        pattern = rng.random((m, n)) < rng.uniform(0.05, 0.5)
        a = sp.csr_matrix(pattern.astype(float))

        match_col = [-1] * n

        def augment(i, seen, pattern=pattern, match_col=match_col):
            for j in np.flatnonzero(pattern[i]):
                if not seen[j]:
                    seen[j] = True
                    if match_col[j] < 0 or augment(match_col[j], seen):
                        match_col[j] = i
                        return True
            return False

        size = sum(augment(i, [False] * n) for i in range(m))
        assert structural_rank(a) == size == scipy_structural_rank(a), trial
    assert structural_rank(sp.csr_matrix((0, 3))) == 0
