"""The ``lu`` rank method (block inverse iteration with the LU of a square M) and its use by
``ForceSolver`` auto, against matrices of known spectrum and the dense SVD."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

import isostatic.mechanics.solvers as solvers_module
from isostatic.errors import InvalidArgumentError, SingularMatrixError
from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.mechanics.rank import RANK_RTOL, rank_analysis
from isostatic.mechanics.solvers import ForceSolver
from isostatic.packs import minimum_width, sequential
from networks import henneberg


def _known(s: np.ndarray, seed: int):
    """M = U diag(s) V^T with random orthogonal U, V: the singular values are s exactly."""
    rng = np.random.default_rng(seed)
    n = s.size
    u = np.linalg.qr(rng.standard_normal((n, n)))[0]
    v = np.linalg.qr(rng.standard_normal((n, n)))[0]
    return sp.csc_matrix((u * s) @ v.T), u, v


def _projector(basis: np.ndarray) -> np.ndarray:
    return basis @ basis.T


@pytest.mark.parametrize("ambiguous", [False, True])
def test_lu_rank_finds_the_constructed_zero_cluster_and_its_bases(ambiguous):
    n = 150
    # A spread over ten decades (as in a tall sequential pack), three singular values below the
    # tolerance 1e-10 (s_max = 1), and either a clean gap or one value in the ambiguity band.
    s = np.geomspace(1.0, 2e-9, n - 3)
    if ambiguous:
        s[-1] = 4e-10
    s = np.concatenate([s, [5e-11, 1e-14, 0.0]])
    matrix, u, v = _known(s, seed=1)
    a = rank_analysis(matrix, method="lu", vectors=True)
    assert a.method == "lu"
    assert a.rank == n - 3 and a.null_space_dimension == 3 and a.floppy_mode_count == 3
    assert a.s_max == pytest.approx(1.0, rel=1e-6)
    assert a.tolerance == pytest.approx(RANK_RTOL, rel=1e-6)
    assert a.s_min_nonzero == pytest.approx(s[-4], rel=1e-2)
    assert a.ambiguous is ambiguous
    # The zero cluster's singular vectors are the last three columns of V (null M) and U
    # (null M^T); their accuracy is ~ eps / gap.
    gap_error = 1e-6 if not ambiguous else 1e-4
    assert np.abs(_projector(a.null_space) - _projector(v[:, -3:])).max() < gap_error
    assert np.abs(_projector(a.left_null_space) - _projector(u[:, -3:])).max() < gap_error
    assert np.allclose(a.null_space.T @ a.null_space, np.eye(3), atol=1e-12)


def test_lu_rank_of_a_full_rank_matrix_over_eight_decades():
    s = np.geomspace(3.0, 3e-8, 120)  # s_min / s_max = 1e-8: full rank, not ambiguous
    matrix, _, _ = _known(s, seed=2)
    a = rank_analysis(matrix, method="lu", vectors=True)
    assert a.rank == 120 and a.floppy_mode_count == 0 and not a.ambiguous
    assert a.s_min_nonzero == pytest.approx(3e-8, rel=1e-2)
    assert a.condition_number == pytest.approx(1e8, rel=1e-2)
    assert a.null_space.shape == (120, 0) and a.left_null_space.shape == (120, 0)


def test_auto_uses_lu_for_large_square_matrices_and_falls_back_on_a_singular_lu():
    rng = np.random.default_rng(3)
    well = rng.standard_normal((220, 220)) + 20 * np.eye(220)
    assert rank_analysis(sp.csc_matrix(well)).method == "lu"
    # A 2 x 2 block of ones: structurally full rank, exactly singular, so SuperLU meets a zero
    # pivot and auto takes the shifted sparse method; the rank is still 221 of 222.
    singular = sp.block_diag([well, np.ones((2, 2))], format="csc")
    a = rank_analysis(singular, vectors=True)
    assert a.method == "sparse" and a.rank == 221
    dense = np.linalg.svd(singular.toarray(), compute_uv=False)
    assert a.s_min_nonzero == pytest.approx(dense[-2], rel=1e-2)


def test_lu_rank_refuses_wide_and_singular_matrices():
    with pytest.raises(InvalidArgumentError, match="square M"):
        rank_analysis(sp.csc_matrix(np.ones((3, 5))), method="lu")
    pattern = sp.csc_matrix(np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 1.0]]))
    with pytest.raises(SingularMatrixError, match="structural rank 2"):
        rank_analysis(pattern, method="lu")
    with pytest.raises(SingularMatrixError, match="sparse LU"):
        rank_analysis(sp.csc_matrix(np.ones((40, 40))), method="lu")


def test_lu_rank_of_a_sequential_pack_matches_the_dense_svd():
    pack = sequential(300, minimum_width(1.4) + 4, 1.4, seed=7)
    m = contact_matrix(pack)
    assert m.shape[0] == m.shape[1]
    a = rank_analysis(m, method="lu")
    s = sla.svdvals(m.toarray())
    tol = RANK_RTOL * s[0]
    assert a.rank == int(np.count_nonzero(s > tol))
    assert a.s_min_nonzero == pytest.approx(s[s > tol][-1], rel=1e-2)
    assert a.s_max == pytest.approx(s[0], rel=1e-6)


def test_auto_keeps_an_ill_conditioned_full_rank_lu_and_reports_the_exact_condition(monkeypatch):
    # The branch "ill-conditioned but of full row rank" of ForceSolver auto: LU's 1-norm estimate
    # above the acceptance limit while s_min / s_max > RANK_RTOL. Lower the limit (only the
    # solver's copy of the constant: the rank rule keeps 1e-10) so that a Henneberg network
    # (kappa ~ 1e2-1e4) lands there.
    monkeypatch.setattr(solvers_module, "RANK_RTOL", 1e-1)

    def not_again(*args, **kwargs):
        raise AssertionError("auto must analyse the rank with its own LU, not factorise again")

    # The rank analysis runs on the solver's own LU (with vectors, for the floppy basis).
    monkeypatch.setattr(solvers_module, "rank_analysis", not_again)
    net = henneberg(150, seed=11)
    solver = ForceSolver(net)
    assert solver.rank.left_null_space.shape == (contact_matrix(net).shape[0], 0)
    dense = sla.svdvals(contact_matrix(net).toarray())
    assert dense[0] / dense[-1] > 10.0  # the precondition: the LU was not accepted directly
    assert solver.method == "lu"
    assert solver.rank is not None and solver.rank.method == "lu"
    assert solver.rank.floppy_mode_count == 0
    assert solver.condition_estimate == pytest.approx(dense[0] / dense[-1], rel=1e-2)
    load = np.zeros((net.n_beads, 2))
    load[-1] = (0.3, -1.0)
    sol = solver.solve(load)
    expected = np.linalg.solve(contact_matrix(net).toarray(), applied_vector(net, load))
    assert np.allclose(sol.forces, expected, rtol=1e-10, atol=1e-12)
    assert sol.matrix_rank == contact_matrix(net).shape[0]


@pytest.mark.slow
def test_tall_sequential_pack_at_8192_is_numerically_singular_under_the_rule_but_lu_solves_it():
    """The N = 8,192 finding (benchmarks/README.md): structurally full rank, one singular
    value below 1e-10 s_max (multiplicative force growth), so auto deflates it in seconds (the
    LU rank) and refuses point loads at the top; method ``lu`` solves them backward-stably with
    forces of 1e6-1e8 per unit load."""
    import math

    from isostatic.errors import InconsistentLoadError

    n = 8192
    pack = sequential(n, max(math.sqrt(n), minimum_width(1.4)), 1.4, seed=n)
    auto = ForceSolver(pack)
    assert auto.method == "deflated" and auto.rank.method == "lu"
    assert auto.rank.floppy_mode_count == 1
    free = np.flatnonzero(~pack.fixed)
    top = free[np.argmax(pack.positions[free, 1])]
    load = np.zeros((pack.n_beads, 2))
    load[top] = (0.0, -1.0)
    with pytest.raises(InconsistentLoadError):
        auto.solve(load)
    sol = ForceSolver(pack, method="lu").solve(load)
    assert sol.backward_error < 1e-15
    assert sol.max_abs_force > 1e4
    assert sol.forward_error_bound < 1e-3  # kappa ~ 1e10-1e11 times eps


def test_forward_error_bound_bounds_the_difference_to_an_independent_dense_solve():
    net = henneberg(120, seed=5)
    load = np.zeros((2, net.n_beads, 2))
    load[0, -1] = (0.0, -1.0)
    load[1, -7] = (1.0, 0.5)
    sol = ForceSolver(net, method="lu").solve(load)
    dense = contact_matrix(net).toarray()
    for k in range(2):
        exact = sla.solve(dense, applied_vector(net, load[k]))
        error = np.linalg.norm(sol.forces[k] - exact) / np.linalg.norm(exact)
        bound = sol.condition_estimate * sol.backward_error[k]
        assert sol.forward_error_bound[k] == bound
        # Both solves carry ~kappa eps; the first-order bound holds up to a small factor.
        assert error <= 10 * bound + 1e-15


def test_lu_solves_what_the_rank_rule_refuses_and_says_how_many_digits_are_left():
    """One free bead on two fixed ones whose contacts are 2e-11 rad from collinear: M (2 x 2) is
    invertible, s_min / s_max ~ 1e-11 < RANK_RTOL. auto refuses the vertical load (the rule);
    lu returns the exact forces of the statics by hand, f = (F_x - F_y / t, F_y / t) with
    t = 2e-11 the vertical component of the second contact normal."""
    from isostatic.errors import InconsistentLoadError
    from isostatic.network import ContactNetwork

    t = 2e-11
    pos = np.array([(0.0, 0.0), (-1.0, 0.0), (1.0, t)])
    net = ContactNetwork(
        pos, np.full(3, 0.5), np.array([(0, 1), (0, 2)]), fixed=[False, True, True]
    )
    load = np.zeros((3, 2))
    load[0] = (0.0, -1.0)
    with pytest.raises(InconsistentLoadError):
        ForceSolver(net).solve(load)
    sol = ForceSolver(net, method="lu").solve(load)
    # Balance of bead 0: f_1 n_01 + f_2 n_02 = -F with n the unit vectors from 0 to its
    # neighbours (compression positive pushes bead 0 away from them).
    n02 = np.array([1.0, t]) / np.hypot(1.0, t)
    f2 = 1.0 / n02[1]  # vertical balance: f_2 n_02,y = -F_y = 1
    f1 = f2 * n02[0]  # horizontal balance: -f_1 + f_2 n_02,x = 0
    np.testing.assert_allclose(np.abs(sol.forces), [f1, f2], rtol=1e-12)
    assert sol.max_abs_force == pytest.approx(5e10, rel=1e-12)
    # kappa ~ 1e11, but this 2 x 2 solve is exact to rounding (backward error ~1e-27).
    assert sol.forward_error_bound < 1e-6


def test_pack_responses_use_the_settings_solver():
    import isostatic.observables.realisations as realisations
    from isostatic.forcing import ResponseSettings

    net = henneberg(120, seed=17)
    beads = [int(net.n_beads - 1), int(net.n_beads - 2)]
    x_range = realisations.common_x_range([net], 0.5)
    auto = realisations.pack_responses(net, beads, ResponseSettings(depth=2.0, forcings=2), x_range)
    lu = realisations.pack_responses(
        net, beads, ResponseSettings(depth=2.0, forcings=2, solver="lu"), x_range
    )
    assert lu.method == ("lu", "lu") and auto.method == ("lu", "lu")
    np.testing.assert_allclose(lu.profiles, auto.profiles, rtol=0, atol=0)
    with pytest.raises(ValueError, match="solver must be one of"):
        ResponseSettings(solver="fast")


def test_lu_rank_tolerance_is_relative_to_s_max_and_follows_rtol():
    # s_max = 1000: the tolerance is 1e-10 * 1000 = 1e-7 (not 1e-10 / 1000), so 1e-8 is a zero;
    # with rtol = 1e-6 (tolerance 1e-3) the value 1e-4 is a zero too.
    s = np.concatenate([np.geomspace(1000.0, 1.0, 97), [1e-4, 1e-8, 0.0]])
    matrix, _, _ = _known(s, seed=4)
    a = rank_analysis(matrix, method="lu")
    assert (a.n_rows, a.n_columns, a.rank, a.null_space_dimension) == (100, 100, 98, 2)
    assert a.tolerance == pytest.approx(1e-7, rel=1e-6)
    assert a.s_min_nonzero == pytest.approx(1e-4, rel=1e-2)
    assert a.null_space is None and a.left_null_space is None  # vectors not requested
    loose = rank_analysis(matrix, method="lu", rtol=1e-6)
    assert loose.rank == 97 and loose.tolerance == pytest.approx(1e-3, rel=1e-6)
    assert loose.s_min_nonzero == pytest.approx(1.0, rel=1e-2)
    # auto takes the same branch and the same tolerance rule
    assert rank_analysis(matrix, rtol=1e-6).rank == 97


def test_lu_rank_grows_its_block_past_a_zero_cluster_larger_than_the_start_block():
    n, z = 150, 40  # 40 zero singular values: the start block of 16 lies inside the cluster
    s = np.concatenate([np.geomspace(2.0, 1e-3, n - z), np.zeros(z)])
    matrix, u, v = _known(s, seed=5)
    a = rank_analysis(matrix, method="lu", vectors=True)
    assert a.rank == n - z and a.floppy_mode_count == z and not a.ambiguous
    assert a.s_min_nonzero == pytest.approx(1e-3, rel=1e-2)
    assert np.abs(_projector(a.null_space) - _projector(v[:, -z:])).max() < 1e-8
    assert np.abs(_projector(a.left_null_space) - _projector(u[:, -z:])).max() < 1e-8


def test_lu_rank_of_a_small_matrix_is_the_dense_svd_and_results_are_reproducible():
    s = np.array([3.0, 2.0, 1.0, 0.5, 1e-13] + [0.25] * 20)
    matrix, _, v = _known(s, seed=6)  # n = 25 <= 32: the dense SVD, labelled as such
    small = rank_analysis(matrix, method="lu", vectors=True)
    assert small.method == "lu (dense)" and small.rank == 24
    assert small.null_space.shape == (25, 1) and small.left_null_space.shape == (25, 1)
    assert abs(abs(small.null_space[:, 0] @ v[:, 4]) - 1.0) < 1e-10
    big, _, _ = _known(np.concatenate([np.geomspace(1.0, 1e-6, 78), [1e-12, 0.0]]), seed=7)
    one = rank_analysis(big, method="lu", vectors=True)
    two = rank_analysis(big, method="lu", vectors=True)
    np.testing.assert_array_equal(one.null_space, two.null_space)  # seeded start block
    other = rank_analysis(big, method="lu", vectors=True, seed=1)
    assert not np.array_equal(one.null_space, other.null_space)  # the seed is used ...
    assert np.abs(_projector(one.null_space) - _projector(other.null_space)).max() < 1e-8
