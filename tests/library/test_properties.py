"""Property tests of the engine (issue 13): random small networks, degenerate ones included.

For every generated network, load and method, ``solve_forces`` either returns forces that satisfy
force balance to the bound it states (relative residual <= residual_tol, or backward error <=
backward_tol), checked independently with the dense M and its exact 2-norm, or refuses with one of
the package's errors. It never returns NaN, never a zero answer to a non-zero load, and never
raises anything else (any other exception, or a floating-point warning, fails the test). The
generated networks include nearly coincident beads, collinear chains, floppy and hyperstatic
networks, fixed beads and cut contact ends; loads span scales 1e-300 to 1e300.

Deterministic: ``derandomize=True`` draws the same examples on every run.
"""

from __future__ import annotations

import itertools

import numpy as np
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import isostatic as iso
from isostatic.mechanics.cluster_forces import cluster_force
from isostatic.mechanics.solvers import (
    DEFAULT_BACKWARD_TOL,
    DEFAULT_RESIDUAL_TOL,
    METHODS,
    ForceSolver,
)

PROPERTY_SETTINGS = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.filter_too_much],
)


@st.composite
def networks(draw):
    """Small networks, with a kind chosen to hit the degenerate cases."""
    kind = draw(st.sampled_from(["random", "coincident", "collinear", "dense", "sparse"]))
    n = draw(st.integers(2, 8))
    coords = st.floats(-3.0, 3.0, allow_nan=False, allow_infinity=False)
    pos = np.array(draw(st.lists(st.tuples(coords, coords), min_size=n, max_size=n)))
    # Spread the draws (Hypothesis likes repeating 0.0): coincident beads are made on purpose.
    pos += np.outer(np.arange(n), [0.37, 0.61])
    if kind == "coincident":
        # A bead within 1e-11 .. 1e-5 of another: a valid but extreme contact direction.
        i, j = draw(st.sampled_from(list(itertools.permutations(range(n), 2))))
        eps = 10.0 ** draw(st.floats(-11.0, -5.0))
        angle = draw(st.floats(0.0, 2 * np.pi))
        pos[j] = pos[i] + eps * np.array([np.cos(angle), np.sin(angle)])
    elif kind == "collinear":
        # Beads on a line, some nudged off it by up to 1e-13 .. 1e-3.
        t = np.sort(np.array(draw(st.lists(coords, min_size=n, max_size=n, unique=True))))
        nudge = 10.0 ** draw(st.floats(-13.0, -3.0))
        off = np.array(draw(st.lists(st.sampled_from([0.0, 1.0, -1.0]), min_size=n, max_size=n)))
        pos = np.column_stack([t, nudge * off])
    pairs = list(itertools.combinations(range(n), 2))
    if kind == "dense":
        chosen = pairs  # hyperstatic: every pair in contact
    else:
        max_size = len(pairs) if kind != "sparse" else max(1, n - 1)
        chosen = draw(st.lists(st.sampled_from(pairs), unique=True, max_size=max_size))
    contacts = np.array(chosen, dtype=np.int64).reshape(-1, 2)
    fixed = np.array(draw(st.lists(st.booleans(), min_size=n, max_size=n)))
    end_active = np.array(
        draw(st.lists(st.booleans(), min_size=2 * len(chosen), max_size=2 * len(chosen)))
    ).reshape(-1, 2)
    if not draw(st.booleans()):
        end_active = None  # most boundaries have no cut ends
    periodic = draw(st.sampled_from([(False, False), (True, False), (True, True)]))
    box = (7.0, 7.0) if any(periodic) else None
    return dict(
        positions=pos, radii=np.full(n, 0.5), contacts=contacts, fixed=fixed,
        end_active=end_active, periodic=periodic, box=box,
    )  # fmt: skip


@st.composite
def loads(draw, net):
    """A per-bead load (N, 2): random, a point force, or balanceable by construction (M f0)."""
    n_beads = net.n_beads
    values = st.floats(-1.0, 1.0, allow_nan=False, allow_infinity=False)
    kind = draw(st.sampled_from(["random", "point", "consistent", "consistent"]))
    if kind == "random":
        base = np.array(draw(st.lists(values, min_size=2 * n_beads, max_size=2 * n_beads)))
        base = base.reshape(n_beads, 2)
        base[net.fixed] = 0.0  # a load on a fixed bead is refused (test_refusals.py)
    elif kind == "point":
        base = np.zeros((n_beads, 2))
        free = net.free_beads()
        if free.size:
            base[free[draw(st.integers(0, free.size - 1))]] = (draw(values), draw(values))
    else:
        m = iso.contact_matrix(net)
        f0 = np.array(draw(st.lists(values, min_size=m.shape[1], max_size=m.shape[1])))
        base = np.zeros((n_beads, 2))
        base[net.free_beads()] = (m @ f0).reshape(-1, 2)
    scale = 10.0 ** draw(st.sampled_from([0, 0, 0, -300, -170, -20, 20, 160, 300]))
    return base * scale


def _build(spec):
    try:
        return iso.ContactNetwork(**spec)
    except iso.NetworkValidationError:
        return None  # e.g. a contact shorter than the zero-length bound: refused, as it should


def _check_balance(net, load, sol):
    """Force balance to the stated bound, recomputed with the dense M and its exact 2-norm."""
    forces = np.atleast_2d(sol.forces)
    assert np.all(np.isfinite(forces)), "non-finite forces returned"
    assert np.all(np.isfinite(np.atleast_1d(sol.residual)))
    assert np.all(np.isfinite(np.atleast_1d(sol.backward_error)))
    m = iso.contact_matrix(net).toarray()
    rhs = iso.applied_vector(net, load)
    peak = np.abs(rhs).max() if rhs.size else 0.0
    if peak == 0:
        assert not np.any(forces), "a zero load must give zero forces"
        return
    # Work at the load's own scale (a power of two: exact), as the solver does.
    s = 2.0 ** np.floor(np.log2(peak))
    f, b = forces[0] / s, rhs / s
    res = np.linalg.norm(m @ f - b)
    rel = res / np.linalg.norm(b)
    backward = res / (np.linalg.norm(m, 2) * np.linalg.norm(f) + np.linalg.norm(b))
    # The solver's |M|_2 is an estimate to ~1e-6; allow that and rounding of this recomputation.
    slack = 1.0 + 1e-3
    assert rel <= DEFAULT_RESIDUAL_TOL * slack or backward <= DEFAULT_BACKWARD_TOL * slack, (
        rel,
        backward,
        sol.method,
    )
    assert np.any(forces), "a non-zero load was answered with zero forces"


@PROPERTY_SETTINGS
@given(data=st.data(), spec=networks(), method=st.sampled_from(METHODS))
def test_solve_forces_balances_or_refuses_with_a_package_error(data, spec, method):
    net = _build(spec)
    if net is None:
        return
    load = data.draw(loads(net))
    try:
        sol = iso.solve_forces(net, load, method=method)
    except iso.IsostaticError:
        return  # a refusal, with the package's error (anything else propagates and fails)
    _check_balance(net, load, sol)


@PROPERTY_SETTINGS
@given(data=st.data(), spec=networks())
def test_consistent_loads_are_solved_by_auto(data, spec):
    # A load built as M f0 is balanceable by construction: auto (and dense) must solve it, unless
    # the rank rule itself cannot decide (a singular value at the tolerance).
    net = _build(spec)
    if net is None:
        return
    m = iso.contact_matrix(net)
    if m.shape[0] == 0 or m.shape[1] == 0 or m.nnz == 0:
        return
    f0 = np.array(data.draw(st.lists(st.floats(-1, 1), min_size=m.shape[1], max_size=m.shape[1])))
    rhs = m @ f0
    if not np.any(rhs):
        return
    for method in ("auto", "dense"):
        try:
            sol = ForceSolver(net, method).solve_rhs(rhs)
        except (iso.RankDeterminationError, iso.ConvergenceError):
            continue
        except iso.InconsistentLoadError as exc:
            # Only a load whose component along a numerically floppy direction is real, i.e.
            # a singular value below the rank tolerance carried part of it.
            analysis = iso.rank_analysis(net, method="dense")
            assert analysis.floppy_mode_count > 0, exc
            continue
        except iso.ForceBalanceError as exc:
            # A loud refusal is allowed only where float64 cannot reach the bound: the forward
            # error of any backward-stable solve is ~ kappa eps, so a condition number above
            # ~1e6 leaves residuals of 1e-10..1e-8 (found: three nearly collinear bonds,
            # kappa = 7.7e7, residual 3.2e-9 against the 1e-9 bound).
            analysis = iso.rank_analysis(net, method="dense")
            kappa = analysis.s_max / analysis.s_min_nonzero
            assert kappa * np.finfo(float).eps > 1e-10, (kappa, exc)
            continue
        free_load = np.zeros((net.n_beads, 2))
        free_load[net.free_beads()] = rhs.reshape(-1, 2)
        _check_balance(net, free_load, sol)


@PROPERTY_SETTINGS
@given(data=st.data(), spec=networks())
def test_cluster_force_returns_a_balanceable_load_or_refuses(data, spec):
    net = _build(spec)
    if net is None or not net.free_beads().size:
        return
    bead = int(data.draw(st.sampled_from(net.free_beads().tolist())))
    angle = data.draw(st.floats(0.0, 2 * np.pi))
    net_force = (np.cos(angle), np.sin(angle))
    try:
        solver = ForceSolver(net)
        cf = cluster_force(net, bead, net_force, solver=solver)
    except iso.IsostaticError:
        return
    assert 1 <= cf.n_beads <= cf.max_beads
    np.testing.assert_allclose(cf.applied.sum(axis=0), net_force, atol=1e-9)
    assert np.isfinite(cf.point_projection) and 0 <= cf.point_projection <= 1 + 1e-12
    try:
        sol = solver.solve(cf.applied)
    except iso.IsostaticError as exc:  # an accepted load must pass the solver's own checks
        raise AssertionError(f"accepted cluster load refused by the solver: {exc}") from exc
    _check_balance(net, cf.applied, sol)


@PROPERTY_SETTINGS
@given(spec=networks())
def test_sparse_rank_agrees_with_dense_or_refuses(spec):
    net = _build(spec)
    if net is None:
        return
    dense = iso.rank_analysis(net, method="dense", vectors=True)
    try:
        sparse = iso.rank_analysis(net, method="sparse", vectors=True)
    except (iso.ConvergenceError, iso.RankDeterminationError):
        return
    if dense.ambiguous or sparse.ambiguous:
        return  # a singular value at the tolerance: the count is not defined (documented)
    assert sparse.rank == dense.rank
    m = iso.contact_matrix(net)
    for basis, matrix in ((sparse.left_null_space, m.T), (sparse.null_space, m)):
        assert np.all(np.isfinite(basis))
        np.testing.assert_allclose(basis.T @ basis, np.eye(basis.shape[1]), atol=1e-10)
        if basis.shape[1] and m.nnz:
            assert np.linalg.norm(matrix @ basis) <= 1e-9 * max(dense.s_max, 1.0)
