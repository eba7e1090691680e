"""Cluster pulls (paper Sec. IV.B): the paper's cap, the conditioning-aware acceptance rule, and
no BLAS error text when a floor-cut (singular square) M is factorised."""

from __future__ import annotations

import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest

import isostatic as iso
from isostatic.floors.cuts import floor_cut
from isostatic.mechanics.cluster_forces import cluster_cap, cluster_force
from isostatic.mechanics.rank import RANK_RTOL, rank_analysis
from isostatic.mechanics.solvers import ForceSolver

DATA = pathlib.Path(__file__).parent / "data"


def _saved_floor_cut() -> iso.ContactNetwork:
    """A floor-cut jammed pack (N = 121, 5 floppy modes) on whose M SuperLU printed BLAS errors.

    Stored because the pack builder's output may change; built as
    ``floor_cut(jammed(128, 1.4, seed=31), 2.665573210928602)``.
    """
    d = np.load(DATA / "floor_cut_blas_noise.npz")
    return iso.ContactNetwork(
        d["positions"], d["radii"], d["contacts"], box=tuple(d["box"]), periodic=(True, True),
        end_active=d["end_active"], info={"boundary": "floor"},
    )  # fmt: skip


@pytest.fixture(scope="module")
def floor_pack():
    net = _saved_floor_cut()
    exact = rank_analysis(net, method="dense", vectors=True)
    return net, ForceSolver(net), exact


def _dense_projection(exact, net, bead, force) -> float:
    rows = iso.bead_rows(net)
    v = exact.left_null_space[[rows[bead], rows[bead] + 1]]
    return float(np.linalg.norm(v.T @ force) / np.linalg.norm(force))


def test_cap_is_the_papers_k_plus_2_force_components():
    # k + 2 independent components fix a balanceable load of given magnitude and direction.
    assert [cluster_cap(k) for k in (0, 1, 2, 3, 7, 16)] == [1, 2, 2, 3, 5, 9]
    with pytest.raises(iso.InvalidArgumentError):
        cluster_cap(-1)


def test_cluster_on_floor_cut_pack_respects_the_cap_and_reports_beads_against_k(floor_pack):
    net, solver, exact = floor_pack
    k = exact.floppy_mode_count
    assert k == 5 and solver.floppy_modes.shape[1] == k
    cap = math.ceil((k + 2) / 2)
    rows = iso.bead_rows(net)
    free = net.free_beads()
    weight = np.array([np.linalg.norm(exact.left_null_space[rows[i] : rows[i] + 2]) for i in free])
    floppy_beads = free[np.argsort(weight)[::-1][:12]]
    m = iso.contact_matrix(net).toarray()
    pinv, norm2 = np.linalg.pinv(m, rcond=RANK_RTOL), np.linalg.norm(m, 2)
    needed = []
    for bead in floppy_beads:
        try:
            cf = cluster_force(net, int(bead), (0.0, -1.0), solver=solver)
        except iso.InconsistentLoadError as exc:
            assert f"up to {cap} beads" in str(exc)
            continue
        assert cf.max_beads == cap and cf.floppy_mode_count == k
        assert 2 <= cf.n_beads <= cap  # the point force alone is not balanceable here
        np.testing.assert_allclose(cf.applied.sum(axis=0), (0.0, -1.0), atol=1e-12)
        # Independently (dense SVD and pseudo-inverse): the accepted load's floppy projection is
        # at the rounding level of the rule, 1e-13 (|M|_2 |f| / |F| + 1), within a factor 10
        # for the difference between two computed bases of null M^T.
        rhs = iso.applied_vector(net, cf.applied)
        f_ref = pinv @ rhs
        bound = 1e-13 * (norm2 * np.linalg.norm(f_ref) / np.linalg.norm(rhs) + 1.0)
        p = np.linalg.norm(exact.left_null_space.T @ rhs) / np.linalg.norm(rhs)
        assert p < 10 * bound, (p, bound)
        np.testing.assert_allclose(np.abs(f_ref).max(), cf.max_abs_force, rtol=1e-8)
        assert cf.point_projection == pytest.approx(
            _dense_projection(exact, net, int(bead), np.array([0.0, -1.0])), rel=1e-8
        )
        needed.append(cf.n_beads)
    assert needed, "no floppy bead could be pulled"
    # An explicit cap below what a bead needs is refused with the package's error.
    with pytest.raises(iso.InconsistentLoadError, match="up to 1 beads"):
        cluster_force(net, int(floppy_beads[0]), (0.0, -1.0), solver=solver, max_beads=1)


def test_single_bead_acceptance_follows_the_dense_projection(floor_pack):
    # The rule: a point force is accepted alone iff its floppy projection is at rounding level,
    # p <= backward_tol (|M|_2 |f| / |F| + 1). Checked here against an independent dense SVD
    # and pseudo-inverse for every free bead of the pack.
    net, solver, exact = floor_pack
    m = iso.contact_matrix(net).toarray()
    pinv = np.linalg.pinv(m, rcond=RANK_RTOL)
    norm2 = np.linalg.norm(m, 2)
    rows = iso.bead_rows(net)
    accepted = refused = 0
    for bead in net.free_beads():
        rhs = np.zeros(m.shape[0])
        rhs[rows[bead] + 1] = -1.0
        p = _dense_projection(exact, net, int(bead), np.array([0.0, -1.0]))
        f = pinv @ rhs
        threshold = 1e-13 * (norm2 * np.linalg.norm(f) + 1.0)
        cf = None
        try:
            cf = cluster_force(net, int(bead), (0.0, -1.0), solver=solver)
        except iso.InconsistentLoadError:
            pass
        single = cf is not None and cf.n_beads == 1
        # Clear cases only (a factor 10 either side of the threshold): the rule's own rounding.
        if p < 0.1 * threshold:
            assert single, (bead, p, threshold)
            accepted += 1
        elif p > 10 * threshold:
            assert not single, (bead, p, threshold)
            refused += 1
    assert accepted > 0 and refused > 0


def _pinned_chain() -> iso.ContactNetwork:
    """Bead 0 between two collinear bars: one floppy mode, the vertical motion of bead 0."""
    pos = [[0.0, 0.0], [-1.0, 0.0], [1.0, 0.0]]
    return iso.ContactNetwork(pos, [0.5] * 3, [[0, 1], [0, 2]], fixed=[False, True, True])


@pytest.mark.parametrize(("delta", "accepted"), [(0.0, True), (1e-14, True), (1e-10, False)])
def test_a_tiny_projection_is_accepted_only_at_rounding_level(delta, accepted):
    # The floppy projection of the force (1, -delta) is delta / |F|. Its min-norm forces are
    # (-1/2, 1/2), so the rule's threshold is 1e-13 (sqrt(2) / sqrt(2) + 1) = 2e-13: 1e-14 is
    # rounding, 1e-10 is a real violation of force balance (the former fixed tolerance 1e-9
    # accepted it).
    net = _pinned_chain()
    force = (1.0, -delta)
    if accepted:
        cf = cluster_force(net, 0, force)
        assert cf.n_beads == 1 and cf.floppy_mode_count == 1 and cf.max_beads == 1
        assert cf.point_projection == pytest.approx(delta / math.hypot(1.0, delta), rel=1e-12)
        np.testing.assert_allclose(iso.solve_forces(net, cf.applied).forces, [-0.5, 0.5])
    else:
        with pytest.raises(iso.InconsistentLoadError, match="backward error") as info:
            cluster_force(net, 0, force)
        assert info.value.projection == pytest.approx(delta, rel=1e-6)


def test_cluster_bounds_are_validated():
    net = _pinned_chain()
    for kwargs in ({"max_beads": 0}, {"max_beads": 1.5}, {"max_force": -1.0}, {"backward_tol": 0}):
        with pytest.raises(iso.InvalidArgumentError):
            cluster_force(net, 0, (1.0, 0.0), **kwargs)
    with pytest.raises(iso.NetworkValidationError, match="non-zero"):
        cluster_force(net, 0, (0.0, 0.0))
    with pytest.raises(iso.NetworkValidationError, match="fixed"):
        cluster_force(net, 1, (1.0, 0.0))


def test_full_rank_network_reports_zero_projection():
    net = iso.ContactNetwork(
        [[0.0, 1.0], [-1.0, 0.0], [1.0, 0.0]], [0.5] * 3, [[0, 1], [0, 2]],
        fixed=[False, True, True],
    )  # fmt: skip
    cf = cluster_force(net, 0, (0.0, -1.0))
    assert cf.n_beads == 1 and cf.max_beads == 1 and cf.point_projection == 0.0
    assert cf.backward_error < 1e-15


_NOISE_SCRIPT = """
import sys
sys.path.insert(0, {tests!r})
from test_cluster import _saved_floor_cut
import isostatic as iso
from isostatic.mechanics.solvers import ForceSolver
net = _saved_floor_cut()
print(ForceSolver(net).method)
for method in ("lu", "normal"):
    try:
        ForceSolver(net, method)
    except iso.SingularMatrixError as exc:
        print(method, "refused")
"""


def test_floor_cut_solver_prints_no_blas_error():
    # OpenBLAS writes to file descriptor 2 from C, which no Python-level capture sees: run the
    # construction in a child process and read its stderr. With SuperLU applied to this M
    # (the former auto path), the child printed six "On entry to DGEMV parameter number 2 had
    # an illegal value" lines.
    script = _NOISE_SCRIPT.format(tests=str(pathlib.Path(__file__).parent))
    run = subprocess.run(
        [sys.executable, "-c", script], capture_output=True, text=True, timeout=300, check=False
    )
    assert run.returncode == 0, run.stderr
    assert "illegal value" not in run.stderr and "On entry to" not in run.stderr, run.stderr
    assert run.stdout.split() == ["deflated", "lu", "refused", "normal", "refused"]


def test_fresh_floor_cut_packs_print_no_blas_error(capfd):
    # Same check in process (capfd captures file descriptor 2) on packs built now.
    from isostatic.packs import jammed

    for seed in (25, 26):
        pack = jammed(64, 1.4, seed=seed)
        for height in (0.0, 0.37 * pack.box[1]):
            ForceSolver(floor_cut(pack, height))
    err = capfd.readouterr().err
    assert "illegal value" not in err and "On entry to" not in err
