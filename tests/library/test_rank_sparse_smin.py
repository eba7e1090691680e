"""``rank_analysis(method="sparse")`` reports the true smallest non-zero singular value (or NaN
when it cannot resolve it) and a certified zero count, against the dense SVD and matrices of
known spectrum.

Before 2026-12-24 it reported the smallest Ritz value of its last block, which unconverged block
vectors pull towards zero: 0.13-0.55 of the dense value on the jammed packs below.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

from isostatic.errors import ConvergenceError
from isostatic.floors.cuts import floor_cut
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.packs import jammed, lattice
from isostatic.seeding import derive_seed_sequence


def _low_rank(m: int, n: int, s: np.ndarray, seed: int) -> sp.csc_matrix:
    """U diag(s) V^T with random orthonormal U (m, r), V (n, r): singular values s exactly."""
    rng = np.random.default_rng(seed)
    u = np.linalg.qr(rng.standard_normal((m, s.size)))[0]
    v = np.linalg.qr(rng.standard_normal((n, s.size)))[0]
    return sp.csc_matrix((u * s) @ v.T)


@pytest.mark.parametrize("n_beads", [64, 128, 256])
def test_sparse_s_min_of_jammed_packs_equals_the_dense_one(n_beads):
    m = contact_matrix(jammed(n_beads, 1.4, n_beads))
    dense = rank_analysis(m, method="dense")
    got = rank_analysis(m, method="sparse")
    assert got.rank == dense.rank and got.null_space_dimension == dense.null_space_dimension
    # 1 % is the method's convergence criterion (residual <= 1 % of the value).
    assert got.s_min_nonzero == pytest.approx(dense.s_min_nonzero, rel=1e-2)
    assert got.condition_number == pytest.approx(dense.condition_number, rel=1e-2)


@pytest.mark.parametrize("kind", ["diagonal", "kagome_horizontal_open"])
def test_sparse_s_min_of_disordered_lattices_equals_the_dense_one(kind):
    # Crowded low spectra (the diagonal lattice: 0.0318, 0.0363, 0.0376, ...), the open kagome
    # lattice non-square (768 x 791).
    m = contact_matrix(lattice(kind, 400, beta=0.1, seed=1))
    dense = rank_analysis(m, method="dense")
    got = rank_analysis(m, method="sparse")
    assert got.rank == dense.rank
    assert got.s_min_nonzero == pytest.approx(dense.s_min_nonzero, rel=1e-2)


def test_sparse_s_min_of_a_known_spectrum_with_a_large_null_space():
    # 100 x 110 of rank 70, singular values in [1, 2]: the old estimate was 0.050.
    a = _low_rank(100, 110, np.linspace(1.0, 2.0, 70), seed=3)
    got = rank_analysis(a, method="sparse")
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (70, 40, 30)
    assert got.s_min_nonzero == pytest.approx(1.0, rel=1e-2)


def test_sparse_s_min_below_the_shift_is_nan_not_a_guess():
    # Full rank, the smallest singular values between the zero cluster's region (100 x the
    # tolerance) and twice the method's shift (1e-7 s_max): the shifted iteration amplifies the
    # values nearest the shift, so a smaller one may be missing from its block. NaN (condition
    # number inf), not a Ritz value; the dense SVD and the lu method resolve it.
    s_max = 2.0
    s = np.r_[np.linspace(1.0, s_max, 40), np.linspace(5e-8, 1.2e-7, 40) * s_max]
    a = _low_rank(80, 80, s, seed=8)
    got = rank_analysis(a, method="sparse")
    assert got.rank == 80 and got.null_space_dimension == 0
    assert np.isnan(got.s_min_nonzero) and got.condition_number == np.inf
    assert rank_analysis(a, method="lu").s_min_nonzero == pytest.approx(1e-7, rel=1e-2)
    # Above twice the shift the same crowd is resolved.
    s[40:] *= 10.0
    got = rank_analysis(_low_rank(80, 80, s, seed=8), method="sparse")
    assert got.s_min_nonzero == pytest.approx(1e-6, rel=1e-2)


def test_sparse_count_of_a_default_sweep_floor_equals_the_dense_one():
    # Pack 8 of the default sweep's isotropic N = 512 ensemble, cut at y = 0 (984 x 984, free
    # top): 8 floppy modes by the dense SVD (the next singular values 6.2e-8 and 2.6e-4 of
    # s_max). Until 2026-12-24 the sparse method counted 7: one zero-cluster vector had not
    # converged, its Ritz value (1.2e-8 s_max) lay just above the region whose convergence was
    # checked, and it was taken for a non-zero singular value.
    ss = derive_seed_sequence(2012, "isotropic", {"alpha": 1.4, "n_beads": 512}, 8)
    floor = floor_cut(jammed(512, 1.4, ss), 0.0)
    dense = rank_analysis(floor, method="dense")
    got = rank_analysis(floor, method="sparse", vectors=True)
    assert dense.floppy_mode_count == 8
    assert (got.rank, got.floppy_mode_count) == (dense.rank, dense.floppy_mode_count)
    # The smallest non-zero value, 6.2e-8 s_max, lies below twice the shift: not resolved.
    assert np.isnan(got.s_min_nonzero)
    m = contact_matrix(floor)
    assert np.abs(m.T @ got.left_null_space).max() < 1e-10 * got.s_max


def test_an_uncertified_sparse_count_raises():
    # Full rank, the smallest singular values crowded in [1e-6, 1.04e-6] s_max: two iterations
    # do not converge the smallest, so neither it nor the count is certified and ``sparse``
    # raises (``auto`` then falls back to the dense SVD); with the default budget it resolves.
    s_max = 2.0
    s = np.r_[np.linspace(1.0, s_max, 40), np.linspace(1e-6, 1.04e-6, 40) * s_max]
    a = _low_rank(80, 80, s, seed=8)
    with pytest.raises(ConvergenceError, match="not certified"):
        rank_analysis(a, method="sparse", max_iterations=2)
    got = rank_analysis(a, method="sparse")
    assert got.rank == 80 and got.s_min_nonzero == pytest.approx(2e-6, rel=1e-2)
