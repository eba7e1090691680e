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
