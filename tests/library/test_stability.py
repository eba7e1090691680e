"""Where the numerical methods fail: each failure is detected and reported with its reason."""

from __future__ import annotations

import numpy as np
import pytest

import isostatic as iso
from isostatic.mechanics.rank import RANK_RTOL, rank_analysis
from isostatic.mechanics.solvers import ForceSolver
from isostatic.packs import lattice
from networks import henneberg


def _pinned_chain(height: float) -> iso.ContactNetwork:
    """Bead 0 held by two bars to fixed beads at (-1, 0) and (1, 0), raised by ``height``.

    The vertical stiffness vanishes as the bars become collinear: the smallest singular value
    of M is ~height, so ``height`` tunes the distance to singularity exactly.
    """
    pos = [[0.0, height], [-1.0, 0.0], [1.0, 0.0]]
    return iso.ContactNetwork(pos, [0.5] * 3, [[0, 1], [0, 2]], fixed=[False, True, True])


def test_kagome_without_disorder_has_null_modes_and_reports_them():
    net = lattice("kagome_horizontal", rows=4, columns=3, beta=0.0)
    analysis = rank_analysis(net, method="dense")
    assert analysis.null_space_dimension == 4  # one self-stress per horizontal line of bonds
    assert iso.null_space_dimension(net, method="sparse") == 4
    solver = ForceSolver(net)
    assert solver.method == "deflated" and solver.floppy_modes.shape[1] == 4
    load = np.random.default_rng(0).standard_normal((net.n_beads, 2))  # a generic load
    load[net.fixed] = 0.0  # on the free beads: a load on a fixed bead is refused (issue 28)
    with pytest.raises(iso.InconsistentLoadError, match="floppy mode"):
        solver.solve(load)


def test_disorder_removes_the_kagome_null_modes():
    net = lattice("kagome_horizontal", rows=4, columns=3, beta=0.2, seed=1)
    assert iso.null_space_dimension(net) == 0
    load = np.zeros((net.n_beads, 2))
    load[int(np.argmax(net.positions[:, 1])), 1] = -1.0
    sol = iso.solve_forces(net, load)
    assert sol.method == "lu" and sol.residual < 1e-10 and np.isfinite(sol.condition_estimate)


def test_coincident_beads_are_rejected_before_any_solve():
    with pytest.raises(iso.NetworkValidationError, match="zero length"):
        iso.ContactNetwork([[0, 0], [0, 0], [1, 0]], [0.5] * 3, [[0, 1], [1, 2]])


@pytest.mark.parametrize("height", [0.0, 1e-14])
def test_collinear_bars_are_floppy_and_loads_across_them_are_refused(height):
    net = _pinned_chain(height)
    assert iso.floppy_mode_count(net) == 1
    load = np.zeros((3, 2))
    load[0] = (0.0, -1.0)
    with pytest.raises(iso.InconsistentLoadError):
        iso.solve_forces(net, load)
    # Along the bars the load is balanceable: tension in one, compression in the other.
    load[0] = (1.0, 0.0)
    sol = iso.solve_forces(net, load)
    np.testing.assert_allclose(sol.forces, [-0.5, 0.5], atol=1e-12)


def test_singular_value_near_the_tolerance_is_ambiguous_not_guessed():
    # Smallest singular value ~ 3 x RANK_RTOL x s_max: within the factor-10 gap.
    net = _pinned_chain(3 * RANK_RTOL * np.sqrt(2))
    analysis = rank_analysis(net, method="dense")
    assert analysis.ambiguous
    with pytest.raises(iso.RankDeterminationError, match="ambiguous"):
        iso.null_space_dimension(net)


def test_ill_conditioned_but_regular_network_solves_with_large_forces_reported():
    net = _pinned_chain(1e-6)
    load = np.zeros((3, 2))
    load[0] = (0.0, -1.0)
    sol = iso.solve_forces(net, load)
    assert sol.method == "lu"
    assert sol.max_abs_force == pytest.approx(0.5e6, rel=1e-6)  # f = 1 / (2 sin theta)
    assert sol.condition_estimate > 1e5
    assert sol.residual < 1e-9


def test_iterative_solver_out_of_iterations_raises_convergence_error():
    net = henneberg(200, seed=3)
    load = np.zeros((net.n_beads, 2))
    load[-1] = (0.0, -1.0)
    with pytest.raises(iso.ConvergenceError, match="iteration limit"):
        iso.solve_forces(net, load, method="lsqr", iterative_maxiter=5)


def test_residual_bound_is_enforced_and_nothing_non_finite_is_returned():
    net = henneberg(200, seed=4)
    load = np.zeros((net.n_beads, 2))
    load[-1] = (0.0, -1.0)
    with pytest.raises(iso.ForceBalanceError, match="exceeds the bound"):
        iso.solve_forces(net, load, method="lsqr", iterative_tol=1e-4)
    sol = iso.solve_forces(net, load)
    assert np.all(np.isfinite(sol.forces))


def test_sparse_rank_non_convergence_falls_back_to_dense_or_raises(monkeypatch):
    import isostatic.mechanics.rank as rank_module

    def stalled(*args, **kwargs):
        raise iso.ConvergenceError("sparse rank: subspace iteration did not converge")

    monkeypatch.setattr(rank_module, "_sparse", stalled)
    # The Henneberg M is square: auto tries the LU method first; stall it too.
    monkeypatch.setattr(rank_module, "lu_rank_analysis", stalled)
    net = henneberg(300, seed=5)
    analysis = rank_analysis(net)  # auto: 1,200 > 400 rows + columns, so lu, sparse first
    assert analysis.method == "dense (sparse fallback)" and analysis.rank == 600
    with pytest.raises(iso.ConvergenceError, match="did not converge"):
        rank_analysis(net, method="sparse")


def _down_on_last(net):
    load = np.zeros((net.n_beads, 2))
    load[-1] = (0.0, -1.0)
    return load


def test_huge_forces_pass_on_backward_error_not_on_a_loose_residual():
    # At |f| ~ 1e8 rounding alone can leave |Mf - F|/|F| above residual_tol; the solve is still
    # backward stable, so it is accepted and its backward error reported.
    net = _pinned_chain(1e-8)
    load = np.zeros((3, 2))
    load[0] = (0.3, -1.0)
    sol = iso.solve_forces(net, load)
    assert sol.max_abs_force > 1e7
    assert sol.backward_error < 1e-13
    # Horizontal balance: the two bars' x components carry the 0.3 load exactly.
    np.testing.assert_allclose(-sol.forces[0] + sol.forces[1], 0.3, rtol=1e-6)
    # A genuinely inaccurate solve is still refused.
    net = henneberg(200, seed=6)
    with pytest.raises(iso.ForceBalanceError, match="backward error"):
        iso.solve_forces(net, _down_on_last(net), method="lsqr", iterative_tol=1e-4)


def test_floor_cut_isotropic_pack_auto_stays_accurate_where_iterative_solvers_stall():
    from isostatic.floors.cuts import floor_cut
    from isostatic.mechanics.cluster_forces import cluster_force
    from isostatic.packs import jammed

    pack = jammed(96, 1.4, seed=11)
    assert pack.info["status"] == "isostatic"
    net = floor_cut(pack, 0.0)
    solver = ForceSolver(net)
    assert solver.method == "deflated" and solver.floppy_modes.shape[1] > 0
    # The free bead where the floppy modes are largest: its point force is not balanceable.
    v, rows = solver.floppy_modes, iso.bead_rows(net)
    weight = [np.linalg.norm(v[rows[i] : rows[i] + 2]) for i in net.free_beads()]
    top = int(net.free_beads()[int(np.argmax(weight))])
    with pytest.raises(iso.InconsistentLoadError):
        solver.solve(_point(net, top))
    load = cluster_force(net, top, (0.0, -1.0), solver=solver).applied
    sol = solver.solve(load)
    rhs = iso.applied_vector(net, load)
    ref = np.linalg.pinv(iso.contact_matrix(net).toarray(), rcond=RANK_RTOL) @ rhs
    assert np.linalg.norm(sol.forces - ref) / np.linalg.norm(ref) < 1e-9
    assert np.isfinite(sol.condition_estimate) and sol.max_abs_force > 0
    loose = ForceSolver(net, "lsqr", iterative_tol=1e-6, residual_tol=1e300).solve_rhs(rhs)
    assert np.linalg.norm(loose.forces - ref) / np.linalg.norm(ref) > 1e3 * np.linalg.norm(
        sol.forces - ref
    ) / np.linalg.norm(ref)


def _point(net, bead):
    load = np.zeros((net.n_beads, 2))
    load[bead] = (0.0, -1.0)
    return load


def test_stores_of_real_packs_hold_no_nan_or_inf(tmp_path):
    import zarr

    from isostatic.packs import jammed, sequential
    from isostatic.workflow.stores import write_ensemble

    packs = {
        "jammed": [jammed(48, 1.4, seed=s) for s in range(2)],
        "sequential": [sequential(60, 8.0, 1.4, seed=s) for s in range(2)],
        "lattice": [lattice("kagome_vertical", 60, 0.2, seed=s) for s in range(2)],
    }
    for family, nets in packs.items():
        path = write_ensemble(
            tmp_path / f"{family}.zarr",
            nets,
            attrs={"family": family, "parameters": {}, "config_seed": 1},
        )

        def walk(group, prefix=""):
            for name, array in group.arrays():
                yield prefix + name, array
            for name, sub in group.groups():
                yield from walk(sub, prefix + name + "/")

        for name, array in walk(zarr.open_group(str(path), mode="r")):
            values = array[...]
            if values.dtype.kind == "f":
                assert np.all(np.isfinite(values)), (family, name)


# ------------------------------------------------------------------------ issue 13: loud failures
def _floppy_and_consistent():
    from networks import remove_contacts

    net = remove_contacts(henneberg(60, seed=10), 3, seed=11)
    solver = ForceSolver(net)
    assert solver.method == "deflated"
    return net, solver


@pytest.mark.parametrize("scale", [1e160, 1e-170, 1e300, 1e-300, 5e-324])
@pytest.mark.parametrize("method", ["auto", "deflated", "dense", "lsqr"])
def test_unbalanceable_load_is_refused_at_any_scale(scale, method):
    # Before loads were scaled, x 1e160 returned forces with residual NaN and x 1e-170 forces
    # ~0 with residual 0.
    net, _ = _floppy_and_consistent()
    load = _down_on_last(net) * scale
    error = (iso.InconsistentLoadError, iso.ForceBalanceError)
    with pytest.raises(error if method == "lsqr" else iso.InconsistentLoadError):
        iso.solve_forces(net, load, method=method)


@pytest.mark.parametrize("scale", [1e160, 1e-170, 2.0**-1000])
def test_balanceable_load_scales_exactly(scale):
    net = henneberg(80, seed=12)
    unit = iso.solve_forces(net, _down_on_last(net))
    big = iso.solve_forces(net, _down_on_last(net) * scale)
    # The same solve up to rounding of the scaled load (1e160 is not a power of two).
    top = np.abs(unit.forces).max()
    np.testing.assert_allclose(big.forces / scale, unit.forces, rtol=1e-12, atol=1e-14 * top)
    assert big.max_abs_force / scale == pytest.approx(top, rel=1e-12)
    assert big.residual < 1e-12 and big.backward_error < 1e-15


def test_forces_that_overflow_when_scaled_back_are_refused():
    net = _pinned_chain(1e-8)  # |f| ~ 5e7 per unit load
    load = np.zeros((3, 2))
    load[0] = (0.0, -1e302)
    with pytest.raises(iso.ForceBalanceError, match="overflow"):
        iso.solve_forces(net, load)


def test_nan_residual_fails_the_check(monkeypatch):
    # Forces so large that M f overflows: the residual is inf and the backward error NaN. The
    # former check ``rel > tol and backward > tol`` let NaN through.
    net = henneberg(40, seed=13)
    solver = ForceSolver(net)
    monkeypatch.setattr(
        solver.factorisation,
        "solve",
        lambda rhs: (np.full((net.n_contacts, rhs.shape[1]), 1e307), None),
    )
    with pytest.raises(iso.ForceBalanceError):
        solver.solve(_down_on_last(net))


def _saved_floor_cut():
    from test_cluster import _saved_floor_cut as load

    return load()


@pytest.mark.parametrize("method", ["lu", "normal"])
def test_direct_methods_on_singular_m_raise_the_package_error(method):
    # Structurally singular (floor cut): refused before SuperLU sees it.
    with pytest.raises(iso.SingularMatrixError, match="structural"):
        ForceSolver(_saved_floor_cut(), method)
    # Numerically singular (collinear bars): SuperLU's "exactly singular" is wrapped.
    with pytest.raises(iso.SingularMatrixError, match="singular"):
        ForceSolver(_pinned_chain(0.0), method)


@pytest.mark.parametrize("maxiter", [0, -5, 2.5, True, "10"])
def test_iterative_maxiter_is_validated(maxiter):
    net = henneberg(20, seed=14)
    with pytest.raises(iso.InvalidArgumentError, match="iterative_maxiter"):
        ForceSolver(net, "lsqr", iterative_maxiter=maxiter)


@pytest.mark.parametrize(
    ("option", "value"),
    [("residual_tol", 0.0), ("backward_tol", np.nan), ("consistency_tol", "x"), ("method", 3)],
)
def test_solver_options_are_validated(option, value):
    net = henneberg(20, seed=14)
    with pytest.raises(iso.InvalidArgumentError, match=option):
        if option == "method":
            ForceSolver(net, value)
        else:
            ForceSolver(net, **{option: value})


@pytest.mark.parametrize("max_iterations", [0, -1, 1.5, None])
def test_rank_analysis_max_iterations_is_validated(max_iterations):
    net = henneberg(20, seed=15)
    with pytest.raises(iso.InvalidArgumentError, match="max_iterations"):
        rank_analysis(net, method="sparse", max_iterations=max_iterations)


def test_one_factorisation_object_per_method():
    net = henneberg(30, seed=16)
    names = {}
    for method in ("lu", "normal", "deflated", "dense", "lsqr", "lsmr"):
        solver = ForceSolver(net, method)
        names[method] = type(solver.factorisation).__name__
        assert solver.method == method
    assert len(set(names.values())) == 5  # lsqr and lsmr share the iterative object
    assert ForceSolver(net).factorisation.name == "lu"


def test_pack_responses_records_package_errors_and_propagates_bugs(monkeypatch):
    # Issue 10: only the package's errors become failed realisations; a programming error
    # (TypeError, IndexError, ...) must fail loudly instead of becoming status="solve_failed".
    import isostatic.observables.realisations as realisations
    from isostatic.forcing import ResponseSettings

    net = henneberg(120, seed=17)
    settings = ResponseSettings(depth=2.0, forcings=2, cluster=True)
    beads = [int(net.n_beads - 1), int(net.n_beads - 2)]
    x_range = realisations.common_x_range([net], 0.5)

    def refuse(*args, **kwargs):
        raise iso.InconsistentLoadError("refused", projection=0.25)

    monkeypatch.setattr(realisations, "cluster_force", refuse)
    res = realisations.pack_responses(net, beads, settings, x_range)
    assert res.status == ("unreachable", "unreachable")
    assert res.floppy_mode_count == 0  # a Henneberg network: M is invertible
    np.testing.assert_array_equal(res.point_projection, [0.25, 0.25])

    def bug(*args, **kwargs):
        raise TypeError("a bug, not a numerical failure")

    monkeypatch.setattr(realisations, "cluster_force", bug)
    with pytest.raises(TypeError, match="a bug"):
        realisations.pack_responses(net, beads, settings, x_range)
    monkeypatch.undo()
    monkeypatch.setattr(realisations.ForceSolver, "solve", lambda self, loads: [][1])
    with pytest.raises(IndexError):
        realisations.pack_responses(net, beads, ResponseSettings(depth=2.0, forcings=2), x_range)


def _top_loads(net, count):
    """Unit downward loads on the ``count`` highest free beads, shape (count, N, 2)."""
    free = np.flatnonzero(~net.fixed)
    top = free[np.argsort(net.positions[free, 1])[::-1][:count]]
    loads = np.zeros((count, net.n_beads, 2))
    loads[np.arange(count), top, 1] = -1.0
    return loads


@pytest.mark.parametrize("beta,n_beads,seed", [(0.5, 2340, 1), (1.0, 600, 1)])
def test_strong_disorder_diagonal_lattice_is_solved_by_auto_lu_with_its_backward_error(
    beta, n_beads, seed
):
    # Issue 27.5: structurally rigid, but forces grow multiplicatively with depth, so M has
    # singular values below the rank tolerance (1-norm condition 5e13-8e13 here). auto_lu keeps
    # the LU, says so, and every load balances to a backward error of ~1e-16.
    from isostatic.mechanics.rank import largest_singular_value

    net = lattice("diagonal", n_beads, beta=beta, seed=seed)
    loads = _top_loads(net, 40)
    solver = ForceSolver(net, "auto_lu")
    assert solver.method == "lu (ill-conditioned)" and solver.rank is None
    assert solver.condition_estimate > 1 / RANK_RTOL
    sol = solver.solve(loads)
    assert sol.method == "lu (ill-conditioned)"
    # Balanced: the backward error recomputed from M itself, every load.
    m = iso.contact_matrix(net)
    rhs = iso.applied_vector(net, loads)
    res = np.linalg.norm(m @ sol.forces.T - rhs, axis=0)
    backward = res / (largest_singular_value(m) * np.linalg.norm(sol.forces, axis=1) + 1.0)
    assert np.all(backward < 1e-15)
    assert np.all(sol.backward_error < 1e-13)
    assert sol.max_abs_force.max() > 1e9  # the multiplicative growth that made auto refuse
    # The same factorisation as explicit lu: identical forces.
    np.testing.assert_array_equal(ForceSolver(net, "lu").solve(loads).forces, sol.forces)
    if beta == 0.5:
        # auto applies the rank rule: those singular values are floppy modes, the loads refused.
        auto = ForceSolver(net)
        assert auto.method == "deflated" and auto.rank.floppy_mode_count >= 3
        with pytest.raises(iso.InconsistentLoadError, match="floppy mode"):
            auto.solve(loads)


def test_auto_lu_is_auto_where_auto_accepts_its_factorisation():
    net = lattice("diagonal", 600, beta=0.1, seed=4)
    loads = _top_loads(net, 10)
    a, b = ForceSolver(net), ForceSolver(net, "auto_lu")
    assert a.method == b.method == "lu"
    np.testing.assert_array_equal(a.solve(loads).forces, b.solve(loads).forces)
    # Non-square and singular M go the auto way: deflated kagome without disorder.
    kagome = lattice("kagome_horizontal", rows=4, columns=3, beta=0.0)
    assert ForceSolver(kagome, "auto_lu").method == ForceSolver(kagome).method
