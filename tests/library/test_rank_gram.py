"""The ``gram`` rank method (inverse iteration with the LU of the short-side Gram matrix) and
the counting functions that try it first: the same counts as the dense SVD, or a refusal."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp

import isostatic as iso
from isostatic.errors import ConvergenceError, InvalidArgumentError, SingularMatrixError
from isostatic.mechanics import rank as rank_module
from isostatic.mechanics.rank import rank_analysis
from isostatic.packs import lattice
from networks import henneberg, hyperstatic, remove_contacts


def _low_rank(m: int, n: int, s: np.ndarray, seed: int) -> sp.csc_matrix:
    """U diag(s) V^T with random orthonormal U (m, r), V (n, r): singular values s exactly."""
    rng = np.random.default_rng(seed)
    u = np.linalg.qr(rng.standard_normal((m, s.size)))[0]
    v = np.linalg.qr(rng.standard_normal((n, s.size)))[0]
    return sp.csc_matrix((u * s) @ v.T)


def _cases():
    base = henneberg(300, seed=300)
    yield "hyperstatic+3", hyperstatic(base, 3, seed=1)
    yield "hyperstatic+60", hyperstatic(base, 60, seed=2)
    # The benchmark's family at a size the dense SVD can check: a perturbed diagonal lattice
    # (crowded low spectrum) with 60 extra contacts.
    diag = lattice("diagonal", rows=20, columns=20, beta=0.1, seed=1)
    yield "diagonal+60", hyperstatic(diag, 60, seed=1)
    yield (
        "diagonal beta 0.5 +20",
        hyperstatic(lattice("diagonal", rows=20, columns=20, beta=0.5, seed=2), 20, seed=2),
    )


@pytest.mark.parametrize("label,net", list(_cases()), ids=[c[0] for c in _cases()])
def test_gram_counts_equal_the_dense_svd(label, net):
    dense = rank_analysis(net, method="dense")
    got = rank_analysis(net, method="gram")
    assert got.method == "gram"
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (
        dense.rank,
        dense.null_space_dimension,
        dense.floppy_mode_count,
    ), label
    assert got.s_max == pytest.approx(dense.s_max, rel=1e-6)
    # The smallest non-zero singular value to the method's 1 % certificate.
    assert got.s_min_nonzero == pytest.approx(dense.s_min_nonzero, rel=1e-2), label
    assert not got.ambiguous
    # The counting functions (gram first) agree too.
    assert iso.null_space_dimension(net) == dense.null_space_dimension
    assert iso.floppy_mode_count(net) == dense.floppy_mode_count


def test_a_structurally_deficient_tall_matrix_is_refused_and_counted_by_the_general_route():
    # 5 contacts fewer than equations and beads left with one contact: W = M^T is structurally
    # deficient, gram refuses, and the counting functions still give the dense counts.
    net = remove_contacts(hyperstatic(henneberg(300, seed=300), 4, seed=3), 9, seed=4)
    dense = rank_analysis(net, method="dense")
    with pytest.raises(SingularMatrixError, match="structurally"):
        rank_analysis(net, method="gram")
    assert rank_module._counting_analysis(net, "auto").method != "gram"
    assert iso.null_space_dimension(net) == dense.null_space_dimension
    assert iso.floppy_mode_count(net) == dense.floppy_mode_count


def test_gram_on_a_known_spectrum_with_zeros_on_the_short_side():
    # 300 x 330 of rank 280: 20 floppy modes (zeros among the 300 short-side values), 50
    # self-stresses; the start block of 16 must grow past the 20 zeros.
    s = np.linspace(0.5, 2.0, 280)
    a = _low_rank(300, 330, s, seed=5)
    got = rank_analysis(a, method="gram")
    assert (got.rank, got.null_space_dimension, got.floppy_mode_count) == (280, 50, 20)
    assert got.s_min_nonzero == pytest.approx(0.5, rel=1e-2)
    # Transposed: the same counts with the roles swapped.
    got_t = rank_analysis(a.T, method="gram")
    assert (got_t.rank, got_t.null_space_dimension, got_t.floppy_mode_count) == (280, 20, 50)


def test_gram_refuses_what_its_residual_cannot_certify_and_counting_falls_back(monkeypatch):
    # Full row rank, but singular values down to 1e-8 s_max: below the Gram floor (1e-6), the
    # residual of G cannot certify them, so gram refuses and the counting functions use the
    # general route, whose count is the dense one.
    s_max = 2.0
    s = np.r_[np.linspace(1.0, s_max, 200), np.geomspace(1e-8, 1e-7, 10) * s_max]
    a = _low_rank(210, 240, s, seed=6)
    with pytest.raises(ConvergenceError, match="certifies"):
        rank_analysis(a, method="gram")
    calls = []
    real = rank_module.rank_analysis

    def spy(*args, **kwargs):
        calls.append(kwargs.get("method"))
        return real(*args, **kwargs)

    monkeypatch.setattr(rank_module, "rank_analysis", spy)
    dense = real(a, method="dense")
    got = rank_module._checked(rank_module._counting_analysis(a, "auto"))
    assert calls == ["auto"] and got.method != "gram"
    assert got.null_space_dimension == dense.null_space_dimension == 30


def test_gram_refuses_vectors_and_an_exactly_singular_gram_matrix():
    m = iso.contact_matrix(hyperstatic(henneberg(120, seed=10), 5, seed=11))
    with pytest.raises(InvalidArgumentError, match="vectors"):
        rank_analysis(m, method="gram", vectors=True)
    # Two identical rows: structurally fine, but G = W W^T is exactly singular.
    rows = sp.vstack([m[:-1], m[-2]]).tocsc()
    with pytest.raises((SingularMatrixError, ConvergenceError)):
        rank_analysis(rows, method="gram")
    dense = rank_analysis(rows, method="dense")
    assert dense.floppy_mode_count == 1
    assert iso.floppy_mode_count(rows) == 1


def test_counting_uses_gram_on_a_large_non_square_matrix():
    net = hyperstatic(lattice("diagonal", rows=20, columns=20, beta=0.1, seed=3), 30, seed=3)
    assert rank_module._counting_analysis(net, "auto").method == "gram"
    # Square M keeps the general route (lu), small M the dense SVD.
    square = lattice("diagonal", rows=20, columns=20, beta=0.1, seed=3)
    assert rank_module._counting_analysis(square, "auto").method == "lu"
    assert iso.null_space_dimension(net) == 30


def _fields(a):
    return (a.n_rows, a.n_columns, a.rank, a.null_space_dimension, a.floppy_mode_count)


@pytest.mark.parametrize("k,expected", [(32, "gram (dense)"), (33, "gram")])
def test_gram_hands_a_short_side_of_at_most_32_to_the_dense_svd(k, expected):
    # Rank k - 3 with k rows and k + 7 columns (and transposed): the short side decides, at
    # most 2 x 16 (the start block twice) goes to the dense SVD, labelled as such, without bases.
    s = np.linspace(1.0, 3.0, k - 3)
    wide, tall = _low_rank(k, k + 7, s, seed=k), _low_rank(k + 7, k, s, seed=k)
    for a, fields in ((wide, (k, k + 7, k - 3, 10, 3)), (tall, (k + 7, k, k - 3, 3, 10))):
        dense = rank_analysis(a, method="dense")
        got = rank_analysis(a, method="gram")
        assert got.method == expected
        assert _fields(got) == _fields(dense) == fields
        assert got.tolerance == pytest.approx(dense.tolerance, rel=1e-6)
        assert got.s_min_nonzero == pytest.approx(1.0, rel=1e-2)
        assert got.null_space is None and got.left_null_space is None


def test_gram_scales_its_tolerance_and_floor_with_s_max():
    # s_max = 1000: the tolerance is rtol * s_max = 1e-7, and 12 exact zeros among 300 rows
    # give rank 288 with every field reported.
    s = np.linspace(0.5, 1.0, 288) * 1000.0
    a = _low_rank(300, 340, s, seed=21)
    got = rank_analysis(a, method="gram")
    assert got.method == "gram"
    assert _fields(got) == (300, 340, 288, 52, 12)
    assert got.tolerance == pytest.approx(1e-10 * got.s_max, rel=1e-12)
    assert got.s_max == pytest.approx(1000.0, rel=1e-6)
    assert got.s_min_nonzero == pytest.approx(500.0, rel=1e-2) and not got.ambiguous
    # Ten singular values at 1e-7 s_max = 1e-4: above the tolerance, below the Gram floor
    # 1e-6 s_max = 1e-3 that the residual of W W^T certifies: refused (a floor of 1e-6 / s_max
    # would have let them through uncertified).
    low = np.r_[s[:278], np.full(10, 1e-4)]
    with pytest.raises(ConvergenceError, match="certifies"):
        rank_analysis(_low_rank(300, 340, low, seed=22), method="gram")


def test_gram_flags_a_singular_value_just_above_a_coarse_tolerance():
    # rtol = 1e-3 puts the tolerance (1e-3 s_max) above the Gram floor, so a value within
    # GAP_FACTOR of it is counted as non-zero and flagged ambiguous; 5 s_max / 1e3 is not.
    base = np.linspace(0.5, 1.0, 280)
    for extra, flagged in ((3e-3, True), (0.5, False)):
        s = np.r_[base, np.full(5, extra)]
        got = rank_analysis(_low_rank(300, 330, s, seed=23), method="gram", rtol=1e-3)
        assert got.method == "gram" and got.rank == 285
        assert got.ambiguous is flagged
        assert got.s_min_nonzero == pytest.approx(min(extra, 0.5), rel=1e-2)
