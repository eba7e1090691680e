"""Rank, states of self-stress and floppy modes of the contact matrix.

The tolerance rule, used by every method in the package
--------------------------------------------------------
A singular value ``s`` of M counts as zero when ``s <= RANK_RTOL * s_max`` with
``RANK_RTOL = 1e-10`` and ``s_max`` the largest singular value of M. A load on a network whose M
has a singular value below that bound would need contact forces above ``1e10`` per unit load,
beyond what a float64 solve can resolve (its relative error is about ``kappa * eps = 1e-6``), so
such a direction is treated as floppy. A singular value within a factor ``GAP_FACTOR = 10`` above
the bound makes the count ambiguous: :func:`rank_analysis` flags it and the counting functions
raise :class:`~isostatic.errors.RankDeterminationError` instead of guessing.

Methods
-------
``dense``
    LAPACK SVD of the dense M: the reference, O(m n min(m, n)).
``sparse``
    Shift-invert block subspace iteration on the symmetric Jordan-Wielandt matrix
    ``A = [[0, M], [M^T, 0]]`` whose eigenvalues are ``+-s_i`` plus ``|m - n|`` zeros. One sparse
    LU of ``A - delta I`` with a tiny shift ``delta = 1e-7 s_max`` amplifies the zero eigenspace by
    ``~1/delta``; a block (not single-vector Lanczos, which misses multiplicities: the design notes
    saw ``eigsh`` report 13 zero modes where SVD found 76) is iterated until the Ritz values of the
    zero cluster have residuals below a tenth of the tolerance, and grown until it holds at least
    one Ritz value clearly outside the zero cluster, so that the whole cluster is captured. Working
    on A rather than on ``M^T M`` keeps the accuracy at ``eps * s_max`` instead of
    ``sqrt(eps) * s_max``, so the same tolerance rule applies. ``s_min_nonzero`` is the
    smallest Ritz value of ``A^2`` above the cluster (an upper bound by interlacing), iterated
    until a converged Ritz pair of A certifies it to 1 %; it is NaN (not resolved) when it lies
    between ``100 * tolerance`` and twice the shift, where the values nearest the shift need not
    be the smallest (use ``lu`` or ``dense`` there). Without that certificate the zero count is
    not trusted either (an unconverged member of the zero cluster looks like a small non-zero
    value): ConvergenceError, on which ``auto`` falls back to the dense SVD.
``lu``
    Square M of full structural rank only: block inverse iteration with the sparse LU of M
    itself (no shift), ``X <- (M^T M)^-1 X = M^-1 M^-T X``, with Rayleigh-Ritz by the SVD of the
    small ``M X`` (so singular values carry ``eps * s_max`` errors, as above) and the residual
    ``|M^T u - s v|`` of every Ritz triplet near zero checked. The block grows until it holds a
    converged Ritz value clearly above the zero cluster. Why: the singular values of a tall
    sequential pack spread over many decades (forces grow multiplicatively with depth, paper
    Sec. IV.B), so the fixed shift of ``sparse`` sits inside a dense cluster and the iteration
    crawls (N = 8,192: 4,000 iterations, 261 s; N = 16,384: unfinished after 16 min), while
    without a shift each iteration divides the unwanted components by ``(s_i / s_{p+1})^2``.
    Inverse iteration is insensitive to the conditioning of the LU (its errors lie along the
    wanted vectors). A structurally deficient M or a zero or non-finite pivot raises
    SingularMatrixError (``auto`` then uses ``sparse``).

``gram``
    Non-square (or square) M whose short side has full structural rank; counts and singular
    values only (no vectors). With W the wide orientation of M (M or M^T, k = min(m, n) rows),
    block inverse iteration with the sparse LU of the k x k Gram matrix ``G = W W^T``,
    ``Q <- orth(G^-1 Q)``, and the singular values from the SVD of ``W^T Q`` (``eps s_max``
    errors). Ritz values below the tolerance certify themselves (``|W^T U|_2`` is their
    largest); the smallest one above it must have the residual ``|W v - s u| <= 1 % s`` and lie
    above ``1e-6 s_max``, which is as far as G's rounding (``eps s_max^2``) lets a residual be
    certified. Otherwise ConvergenceError; a structurally deficient W or a singular LU of G
    SingularMatrixError. Why: on a 4,080 x 4,140 perturbed diagonal lattice with 60 extra
    contacts, ``sparse`` spends 3-4x its zero-cluster time certifying ``s_min_nonzero`` (the
    shift cannot tell +s from -s, and the block holds the 60 zero vectors besides); ``gram``
    iterates a 16-vector block on the 4,080 short side only (~8 iterations), 10-15x faster
    (``benchmarks/bench_null_space.py``).

``auto`` uses ``dense`` for ``m + n <= 400``, ``lu`` for larger square M of full structural rank
whose LU has finite pivots, and ``sparse`` otherwise (with the fallbacks of
:func:`rank_analysis`). The counting functions :func:`null_space_dimension` and
:func:`floppy_mode_count`, which need no vectors, try ``gram`` first on a larger non-square M and
fall back to that route when it refuses: the same certified counts, faster.
"""

from __future__ import annotations

import dataclasses
import numbers

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.sparse.csgraph import structural_rank as _scipy_structural_rank

from isostatic.errors import (
    ConvergenceError,
    InvalidArgumentError,
    RankDeterminationError,
    SingularMatrixError,
)
from isostatic.mechanics.matrices import contact_matrix
from isostatic.network import ContactNetwork

__all__ = [
    "GAP_FACTOR",
    "RANK_RTOL",
    "RankAnalysis",
    "floppy_mode_count",
    "largest_singular_value",
    "lu_rank_analysis",
    "null_space_dimension",
    "rank_analysis",
    "square_lu",
    "structural_rank",
]


RANK_RTOL = 1e-10


GAP_FACTOR = 10.0


_DENSE_AUTO_LIMIT = 400  # m + n below which the dense SVD is cheaper than the sparse route


_DENSE_FALLBACK_LIMIT = 8000  # largest m + n for which auto falls back to the dense SVD


@dataclasses.dataclass(frozen=True)
class RankAnalysis:
    """Rank information of a contact matrix M of shape (m, n).

    Attributes
    ----------
    n_rows, n_columns : int
        m = 2 N_free force-balance equations, n contacts.
    rank : int
    null_space_dimension : int
        dim null M = n - rank: states of self-stress.
    floppy_mode_count : int
        dim null M^T = m - rank: floppy modes (loads that no contact forces can balance).
    s_max : float
        Largest singular value of M.
    s_min_nonzero : float
        Smallest singular value above the tolerance, to 1 % for ``sparse`` and ``lu`` (NaN when
        every singular value is zero or the method did not resolve it; ``condition_number`` is
        then inf).
    tolerance : float
        Absolute tolerance ``RANK_RTOL * s_max``.
    ambiguous : bool
        A singular value lies in ``(tolerance, GAP_FACTOR * tolerance]``.
    method : str
        ``"dense"``, ``"sparse"``, ``"lu"``, ``"gram"`` or a fallback label such as
        ``"dense (sparse fallback)"``.
    null_space : ndarray (n, n - rank) or None
        Orthonormal basis of null M, when vectors were requested.
    left_null_space : ndarray (m, m - rank) or None
        Orthonormal basis of null M^T (floppy modes), when vectors were requested.
    """

    n_rows: int
    n_columns: int
    rank: int
    null_space_dimension: int
    floppy_mode_count: int
    s_max: float
    s_min_nonzero: float
    tolerance: float
    ambiguous: bool
    method: str
    null_space: np.ndarray | None = None
    left_null_space: np.ndarray | None = None

    @property
    def condition_number(self) -> float:
        """``s_max / s_min_nonzero`` (the 2-norm condition number on the range of M)."""
        return float(self.s_max / self.s_min_nonzero) if self.s_min_nonzero > 0 else np.inf

    def summary(self) -> dict:
        """Scalars only (no vectors), for logs and stores."""
        d = dataclasses.asdict(self)
        d.pop("null_space")
        d.pop("left_null_space")
        return d


def largest_singular_value(matrix: sp.spmatrix) -> float:
    """Largest singular value of a sparse matrix (to about 1e-6 relative)."""
    m, n = matrix.shape
    if min(m, n) == 0 or matrix.nnz == 0:
        return 0.0
    small = matrix if m <= n else matrix.T
    gram = (small @ small.T).tocsr()
    if gram.shape[0] <= 64:
        return float(np.sqrt(max(np.linalg.eigvalsh(gram.toarray())[-1], 0.0)))
    v0 = np.ones(gram.shape[0]) / np.sqrt(gram.shape[0])
    try:
        val = spla.eigsh(gram, k=1, which="LA", tol=1e-8, v0=v0, return_eigenvectors=False)
    except spla.ArpackNoConvergence as exc:
        raise ConvergenceError(f"largest singular value: ARPACK did not converge ({exc})") from exc
    return float(np.sqrt(max(val[0], 0.0)))


def structural_rank(matrix: sp.spmatrix) -> int:
    """Structural rank of a sparse (m, n) matrix: the size of a maximum matching of its pattern.

    An upper bound on the numerical rank. SciPy's matching (Hopcroft-Karp) is pathologically
    slow on the natural bead/contact ordering of a lattice: 16 s for the 4,680-square M of a
    horizontal-bond kagome lattice (N = 2,340), against < 1 ms after a random row and column
    permutation. The rank does not depend on the ordering, so the pattern is permuted by a
    fixed-seed permutation first (deterministic).
    """
    csr = sp.csr_matrix(matrix)
    m, n = csr.shape
    if m == 0 or n == 0:
        return 0
    rng = np.random.Generator(np.random.PCG64(0))
    permuted = csr[rng.permutation(m)][:, rng.permutation(n)]
    return int(_scipy_structural_rank(sp.csr_matrix(permuted)))


def _as_matrix(network_or_matrix) -> sp.csc_matrix:
    if isinstance(network_or_matrix, ContactNetwork):
        return contact_matrix(network_or_matrix)
    try:
        matrix = sp.csc_matrix(network_or_matrix, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(
            f"network_or_matrix must be a ContactNetwork or a 2-D numeric matrix; got "
            f"{type(network_or_matrix).__name__} ({exc})"
        ) from exc
    if not np.all(np.isfinite(matrix.data)):
        raise InvalidArgumentError("network_or_matrix contains non-finite entries")
    return matrix


def _dense(matrix: sp.csc_matrix, rtol: float, vectors: bool) -> RankAnalysis:
    m, n = matrix.shape
    a = matrix.toarray()
    try:
        if vectors:
            u, s, vt = sla.svd(a, full_matrices=True, lapack_driver="gesdd")
        else:
            s = sla.svdvals(a)
    except np.linalg.LinAlgError as exc:
        raise ConvergenceError(f"dense SVD of the {m}x{n} matrix did not converge: {exc}") from exc
    s_max = float(s[0]) if s.size else 0.0
    tol = rtol * s_max
    rank = int(np.count_nonzero(s > tol))
    nonzero = s[s > tol]
    s_min = float(nonzero[-1]) if nonzero.size else np.nan
    ambiguous = bool(np.any((s > tol) & (s <= GAP_FACTOR * tol)))
    null = left = None
    if vectors:
        null = np.ascontiguousarray(vt[rank:].T)
        left = np.ascontiguousarray(u[:, rank:])
    return RankAnalysis(
        m, n, rank, n - rank, m - rank, s_max, s_min, tol, ambiguous, "dense", null, left
    )


def _orthonormal_part(block: np.ndarray, dim: int) -> np.ndarray:
    if dim == 0:
        return np.zeros((block.shape[0], 0))
    u, _, _ = np.linalg.svd(block, full_matrices=False)
    return np.ascontiguousarray(u[:, :dim])


class _ShiftInvert:
    """Subspace iteration with shift-invert on the Jordan-Wielandt matrix ``[[0, A], [A^T, 0]]``
    of A (m x n): its eigenvalues are +-s_i of A and |m - n| zeros, so the zero cluster counts
    the rank deficiency."""

    def __init__(self, matrix: sp.csc_matrix, s_max: float):
        m, n = matrix.shape
        self.size = m + n
        self.jw = sp.bmat([[None, matrix], [matrix.T, None]], format="csc")
        # The shift is irrational-ish relative to s_max so that it cannot coincide with a
        # singular value of a structured (lattice) matrix.
        self.delta = 1e-7 * s_max * 0.7853981633974483
        try:
            shifted = (self.jw - self.delta * sp.identity(self.size, format="csc")).tocsc()
            self.lu = spla.splu(shifted)
        except RuntimeError as exc:  # SuperLU: the shift hit a singular value exactly
            # ConvergenceError, so that ``auto`` falls back to the dense SVD.
            raise ConvergenceError(
                f"sparse rank: shift-invert factorisation failed ({exc})"
            ) from exc

    def iterate(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One shift-invert step and Rayleigh-Ritz: (x, theta, residuals)."""
        x = np.linalg.qr(self.lu.solve(x))[0]
        ax = self.jw @ x
        h = x.T @ ax
        theta, y = np.linalg.eigh(0.5 * (h + h.T))
        x, ax = x @ y, ax @ y
        return x, theta, np.linalg.norm(ax - x * theta, axis=0)

    def zero_cluster(self, rng, block: int, tol: float, near_limit: float, max_iterations: int):
        """Iterate blocks of random vectors, doubling the block until it holds the whole zero
        cluster and a value beyond it: ``(x, theta, resid)`` of the last converged block."""
        while True:
            block = min(block, self.size)
            x = np.linalg.qr(rng.standard_normal((self.size, block)))[0]
            theta = resid = None
            for _ in range(max_iterations):
                x, theta, resid = self.iterate(x)
                near = np.abs(theta) <= near_limit
                if np.all(resid[near] <= 0.1 * tol):
                    break
            else:
                raise ConvergenceError(
                    f"sparse rank: subspace iteration did not converge in {max_iterations} "
                    f"iterations (block {block}, max residual {resid.max():.3g}, tolerance "
                    f"{tol:.3g})"
                )
            zero = np.abs(theta) <= tol
            outside = np.abs(theta - self.delta) > self.delta + tol
            if np.any(outside & ~zero) or block == self.size:
                return x, theta, resid
            block *= 2

    def s_min(self, x, theta, resid, rng, tol: float, near_limit: float, max_iterations: int):
        """The smallest singular value above ``tol``, certified (see the comment in the body):
        ``(s_min or NaN when not resolved, x, theta)``; ConvergenceError without a certificate.
        """
        # The smallest |Ritz value| of A above the tolerance is not it: unconverged block
        # vectors mix +s and -s of larger singular values into Rayleigh quotients near zero
        # (0.13-0.55 of the dense s_min on jammed packs of 64-256 beads), and the first
        # converged one can be a larger s while a smaller one still converges. The Ritz values
        # of A^2 (the singular values of A X) are free of that: by interlacing the smallest one
        # above the zero cluster, c, is >= s_min, and it falls onto s_min as the iteration
        # (which amplifies the eigenvalues nearest the shift delta most) goes on. c is reported
        # once a converged Ritz pair of A (residual <= 1 %) or the A^2 residual of its own Ritz
        # vector certifies a singular value within 1 % of it. Values in the zero cluster's
        # region (<= near_limit) converged with the cluster above. Between near_limit and
        # 2 delta the values nearest the shift need not be the smallest, so a smaller one may be
        # missing from the block: NaN ("not resolved", use ``lu`` or ``dense``).
        spare = x.shape[1] - int(np.count_nonzero(np.abs(theta) <= near_limit))
        if spare < 16 and x.shape[1] < self.size:
            # A block that only just holds the zero cluster leaves too few vectors to separate
            # the next singular values (60 x 66 of rank 30: 2 spare vectors for 60 values in
            # [1, 2]).
            extra = rng.standard_normal((self.size, min(16 - spare, self.size - x.shape[1])))
            x, theta, resid = self.iterate(np.linalg.qr(np.hstack([x, extra]))[0])
        for _ in range(max_iterations):
            mag = np.abs(theta)
            in_cluster = (mag > tol) & (mag <= near_limit)
            if np.any(in_cluster):
                return float(mag[in_cluster].min()), x, theta
            _, sig, wt = np.linalg.svd(self.jw @ x, full_matrices=False)
            above = np.flatnonzero(sig > tol)
            if above.size == 0:
                return np.nan, x, theta  # nothing above the tolerance in the block to resolve
            k = above[-1]
            c = sig[k]
            pair = (mag > tol) & (resid <= 0.01 * mag) & (np.abs(mag - c) <= 0.01 * c)
            # Or A^2's own residual (rounding eps s_max^2, small against c^2 above the shift):
            # a degenerate c (+-c equally amplified, e.g. M = I) never gives a converged pair.
            z = x @ wt[k]
            az = self.jw @ z
            if np.any(pair) or np.linalg.norm(self.jw @ az - c * c * z) <= 0.02 * c * c:
                return (float(c) if c > 2 * self.delta else np.nan), x, theta
            x, theta, resid = self.iterate(x)
        # The smallest value above the tolerance is still a mixture, and an unconverged member
        # of the zero cluster looks just like that (a 984 x 984 floor of the default sweep was
        # counted with 7 floppy modes instead of 8 before this check): not certified.
        raise ConvergenceError(
            f"sparse rank: the smallest singular value above the tolerance did not converge in "
            f"{max_iterations} iterations (block {x.shape[1]}); the zero count is not certified"
        )


def _sparse(
    matrix: sp.csc_matrix, rtol: float, vectors: bool, max_iterations: int, seed: int
) -> RankAnalysis:
    m, n = matrix.shape
    s_max = largest_singular_value(matrix)
    tol = rtol * s_max
    if s_max == 0.0:
        return _dense(matrix, rtol, vectors)
    si = _ShiftInvert(matrix, s_max)
    rng = np.random.Generator(np.random.PCG64(seed))
    near_limit = GAP_FACTOR * 10 * tol
    x, theta, resid = si.zero_cluster(rng, max(16, abs(m - n) + 8), tol, near_limit,
                                      max_iterations)  # fmt: skip
    s_min, x, theta = si.s_min(x, theta, resid, rng, tol, near_limit, max_iterations)
    zero = np.abs(theta) <= tol
    z = int(np.count_nonzero(zero))
    if (m + n - z) % 2:
        raise RankDeterminationError(
            f"sparse rank: {z} zero eigenvalues of the Jordan-Wielandt matrix for a {m}x{n} "
            "matrix is not consistent with any rank; use method='dense'"
        )
    rank = (m + n - z) // 2
    ambiguous = bool(np.any((np.abs(theta) > tol) & (np.abs(theta) <= GAP_FACTOR * tol)))
    null = left = None
    if vectors:
        e = x[:, zero]
        left = _orthonormal_part(e[:m], m - rank)
        null = _orthonormal_part(e[m:], n - rank)
    return RankAnalysis(
        m, n, rank, n - rank, m - rank, s_max, s_min, tol, ambiguous, "sparse", null, left
    )


def square_lu(matrix: sp.spmatrix) -> spla.SuperLU:
    """Sparse LU of a square M of full structural rank with finite, non-zero pivots.

    Raises
    ------
    InvalidArgumentError
        M is not square.
    SingularMatrixError
        M is structurally rank deficient (checked first: SuperLU must not see such a matrix,
        see :mod:`isostatic.mechanics.solvers`), SuperLU refuses it, or a pivot is zero or
        non-finite (numerically singular to working precision).
    """
    m, n = matrix.shape
    if m != n:
        raise InvalidArgumentError(f"method 'lu' needs a square M; this M is {m}x{n}")
    srank = structural_rank(matrix)
    if srank < m:
        raise SingularMatrixError(
            f"method 'lu': this {m}x{n} M is structurally rank deficient (structural rank "
            f"{srank}); use 'sparse' or 'dense'"
        )
    try:
        lu = spla.splu(sp.csc_matrix(matrix))
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise SingularMatrixError(f"method 'lu': the sparse LU failed ({exc})") from exc
    pivots = np.abs(lu.U.diagonal())
    if pivots.size and (not np.all(np.isfinite(pivots)) or pivots.min() == 0.0):
        raise SingularMatrixError("method 'lu': a pivot of the sparse LU is zero or non-finite")
    return lu


def lu_rank_analysis(
    matrix: sp.spmatrix,
    lu: spla.SuperLU,
    *,
    rtol: float = RANK_RTOL,
    vectors: bool = False,
    max_iterations: int = 200,
    seed: int = 0,
) -> RankAnalysis:
    """The ``lu`` method of :func:`rank_analysis` with a given LU of the square M.

    See the module docstring for the method.

    Parameters
    ----------
    matrix : sparse (n, n)
        M, square.
    lu : scipy.sparse.linalg.SuperLU
        Its sparse LU (:func:`square_lu`, or a solver's own factorisation).
    rtol, vectors, max_iterations, seed
        As for :func:`rank_analysis`.

    Raises
    ------
    ConvergenceError
        The block iteration did not converge in ``max_iterations``, or the LU solves produced
        non-finite values.
    """
    matrix = sp.csr_matrix(matrix, dtype=np.float64)
    n = matrix.shape[0]
    s_max = largest_singular_value(matrix)
    tol = rtol * s_max
    if n <= 2 * 16 or s_max == 0.0:
        return dataclasses.replace(_dense(matrix.tocsc(), rtol, vectors), method="lu (dense)")
    matrix_t = matrix.T.tocsr()
    rng = np.random.Generator(np.random.PCG64(seed))
    near_limit = GAP_FACTOR * 10 * tol
    block = 16
    while True:
        block = min(block, n)
        q = np.linalg.qr(rng.standard_normal((n, block)))[0]
        s = resid = None
        for _ in range(max_iterations):
            # Two blocks: P <- M^-T Q amplifies the left singular vectors of the small singular
            # values, Q <- M^-1 P the right ones. (Left vectors from the SVD of M Q alone are
            # rounding noise for s ~ eps s_max: M q is then a vector of round-off.)
            with np.errstate(over="ignore", invalid="ignore"):
                p = np.linalg.qr(lu.solve(q, trans="T"))[0]
                y = lu.solve(p)
            if not (np.all(np.isfinite(p)) and np.all(np.isfinite(y))):
                raise ConvergenceError(
                    "rank by LU: the inverse iteration overflowed (M is singular to working "
                    "precision)"
                )
            q = np.linalg.qr(y)[0]
            mq = matrix @ q
            ub, s, wbt = np.linalg.svd(p.T @ mq)  # s descending
            left, right = p @ ub, q @ wbt.T
            resid = np.maximum(
                np.linalg.norm(mq @ wbt.T - left * s, axis=0),
                np.linalg.norm(matrix_t @ left - right * s, axis=0),
            )
            near = s <= near_limit
            # The smallest Ritz value above the tolerance is s_min_nonzero: converge it to 1 %.
            above = np.flatnonzero(s > tol)
            first = above[-1] if above.size else None
            if np.all(resid[near] <= 0.1 * tol) and (
                first is None or resid[first] <= 0.01 * s[first]
            ):
                break
        else:
            raise ConvergenceError(
                f"rank by LU: block inverse iteration did not converge in {max_iterations} "
                f"iterations (block {block}, max residual {resid.max():.3g}, tolerance {tol:.3g})"
            )
        # Complete only when the block reaches clearly past the zero cluster.
        if s[0] > near_limit or block == n:
            break
        block *= 2
    zero = s <= tol
    z = int(np.count_nonzero(zero))
    rank = n - z
    nonzero = s[~zero]
    s_min = float(nonzero.min()) if nonzero.size else np.nan
    ambiguous = bool(np.any((s > tol) & (s <= GAP_FACTOR * tol)))
    null = left_null = None
    if vectors:
        null = np.ascontiguousarray(right[:, zero])
        left_null = np.ascontiguousarray(left[:, zero])
    return RankAnalysis(n, n, rank, z, z, s_max, s_min, tol, ambiguous, "lu", null, left_null)


_GRAM_ITERATIONS = 60  # budget of the gram method before the counting functions fall back


# Smallest s / s_max that the gram method certifies. G = W W^T carries rounding errors of
# ~eps s_max^2, so the residual |W v - s u| of a Ritz pair cannot fall below ~eps s_max^2 / s;
# the 1 % certificate therefore needs s >~ 10 sqrt(eps) s_max = 1.5e-7 s_max. Below this
# floor the method refuses (ConvergenceError) and the caller uses ``lu`` or ``sparse``.
_GRAM_FLOOR = 1e-6


def _gram(matrix: sp.csc_matrix, rtol: float, max_iterations: int, seed: int) -> RankAnalysis:
    """The ``gram`` method (module docstring): inverse iteration with the LU of the short Gram.

    M (m, n) is handled as its wide orientation W (k, l), k = min(m, n) (W = M or M^T).
    ``G = W W^T`` (k, k) is factorised once; the block Q (k, b) is iterated as
    ``Q <- orth(G^-1 Q)``, which divides the unwanted components by ``(s_i / s_{b+1})^2`` per
    step, and the singular values come from the SVD of ``W^T Q`` (so they carry ``eps s_max``
    errors, not the ``eps s_max^2`` of G). A Ritz value ``s_i <= tol`` is a certificate by
    itself: ``|W^T U_z|_2 = max s_i`` for the orthonormal zero block U_z, so W has at least z
    singular values below the tolerance (Courant-Fischer). The smallest Ritz value above the
    tolerance must have its residual ``|W v - s u| <= 1 % s`` and lie above
    ``_GRAM_FLOOR * s_max``; otherwise ConvergenceError.
    """
    m, n = matrix.shape
    wide = sp.csr_matrix(matrix if m <= n else matrix.T, dtype=np.float64)
    k = wide.shape[0]
    srank = structural_rank(wide)
    if srank < k:
        raise SingularMatrixError(
            f"method 'gram': this {m}x{n} M is structurally rank deficient (structural rank "
            f"{srank} < {k})"
        )
    s_max = largest_singular_value(wide)
    tol = rtol * s_max
    if k <= 2 * 16 or s_max == 0.0:
        return dataclasses.replace(_dense(matrix, rtol, False), method="gram (dense)")
    wide_t = wide.T.tocsr()
    try:
        lu = spla.splu((wide @ wide_t).tocsc())
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise SingularMatrixError(f"method 'gram': the sparse LU of W W^T failed ({exc})") from exc
    pivots = np.abs(lu.U.diagonal())
    if not np.all(np.isfinite(pivots)) or pivots.min() == 0.0:
        raise SingularMatrixError("method 'gram': a pivot of the LU of W W^T is zero or non-finite")
    rng = np.random.Generator(np.random.PCG64(seed))
    floor = _GRAM_FLOOR * s_max
    block = 16
    while True:
        block = min(block, k)
        q = np.linalg.qr(rng.standard_normal((k, block)))[0]
        s = None
        for iteration in range(max_iterations):
            with np.errstate(over="ignore", invalid="ignore"):
                y = lu.solve(q)
            if not np.all(np.isfinite(y)):
                raise ConvergenceError(
                    "rank by the Gram LU: the inverse iteration overflowed (W W^T is singular "
                    "to working precision)"
                )
            q = np.linalg.qr(y)[0]
            right, s, zt = np.linalg.svd(wide_t @ q, full_matrices=False)  # s descending
            above = np.flatnonzero(s > tol)
            if above.size == 0:
                break  # the whole block is certified zero: grow it below
            first = above[-1]
            if s[first] < floor and iteration >= 4:
                raise ConvergenceError(
                    f"rank by the Gram LU: a singular value ({s[first] / s_max:.2g} s_max) lies "
                    f"below what the Gram residual certifies ({_GRAM_FLOOR:g} s_max)"
                )
            left = q @ zt[first]
            resid = np.linalg.norm(wide @ right[:, first] - s[first] * left)
            if resid <= 0.01 * s[first] and s[first] >= floor:
                break
        else:
            raise ConvergenceError(
                f"rank by the Gram LU: block inverse iteration did not converge in "
                f"{max_iterations} iterations (block {block}, tolerance {tol:.3g})"
            )
        # Complete only when the block reaches past the zero cluster.
        if s[0] > tol or block == k:
            break
        block *= 2
    z = int(np.count_nonzero(s <= tol))
    rank = k - z
    nonzero = s[s > tol]
    s_min = float(nonzero.min()) if nonzero.size else np.nan
    ambiguous = bool(np.any((s > tol) & (s <= GAP_FACTOR * tol)))
    return RankAnalysis(
        m, n, rank, n - rank, m - rank, s_max, s_min, tol, ambiguous, "gram", None, None
    )


def _check_options(method, rtol, vectors, max_iterations, seed) -> None:
    """The argument checks of :func:`rank_analysis` (InvalidArgumentError)."""
    if not isinstance(method, str) or method not in ("auto", "dense", "sparse", "lu", "gram"):
        raise InvalidArgumentError(
            f"method must be 'auto', 'dense', 'sparse', 'lu' or 'gram'; got {method!r}"
        )
    if method == "gram" and vectors:
        raise InvalidArgumentError(
            "method 'gram' gives counts and singular values only; use vectors=False or another "
            "method"
        )
    try:
        rtol_ok = 0 < float(rtol) < 1
    except (TypeError, ValueError):
        rtol_ok = False
    if not rtol_ok:
        raise InvalidArgumentError(f"rtol must lie in (0, 1); got rtol={rtol!r}")
    for name, value, low in (("max_iterations", max_iterations, 1), ("seed", seed, 0)):
        if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < low:
            raise InvalidArgumentError(f"{name} must be an integer >= {low}; got {name}={value!r}")


def rank_analysis(
    network_or_matrix,
    *,
    method: str = "auto",
    rtol: float = RANK_RTOL,
    vectors: bool = False,
    max_iterations: int = 200,
    seed: int = 0,
) -> RankAnalysis:
    """Rank of M with the package's tolerance rule (module docstring).

    Parameters
    ----------
    network_or_matrix : ContactNetwork or sparse/dense matrix (m, n)
    method : {"auto", "dense", "sparse", "lu", "gram"}
        ``gram`` (explicit only, ``vectors=False``) refuses a structurally deficient M or a
        singular Gram LU (SingularMatrixError) and a singular value it cannot certify
        (ConvergenceError). ``auto`` uses dense SVD when ``m + n <= 400``; above, the ``lu``
        method for a square M of full structural rank whose LU has finite non-zero pivots, and
        otherwise the sparse method, falling back to the dense SVD
        (``method="dense (sparse fallback)"``) when the sparse iteration does not converge and
        ``m + n <= 8000``. ``lu`` refuses a non-square M (InvalidArgumentError) and a
        structurally or numerically singular LU (SingularMatrixError).
    rtol : float
        Relative tolerance (default :data:`RANK_RTOL`).
    vectors : bool
        Also return orthonormal bases of null M and null M^T.
    max_iterations : int
        Subspace-iteration budget (>= 1) of the sparse and lu methods (sparse typically needs
        3-8; floors with many tiny singular values can need far more).
    seed : int
        Seed of the start block of the sparse and lu methods (results do not depend on it beyond
        round-off; fixed for reproducibility).

    Returns
    -------
    RankAnalysis
    """
    matrix = _as_matrix(network_or_matrix)
    _check_options(method, rtol, vectors, max_iterations, seed)
    m, n = matrix.shape
    auto = method == "auto"
    if auto:
        method = "dense" if m + n <= _DENSE_AUTO_LIMIT else "sparse"
    if min(m, n) == 0:
        return RankAnalysis(
            m,
            n,
            0,
            n,
            m,
            0.0,
            np.nan,
            0.0,
            False,
            method,
            np.eye(n) if vectors else None,
            np.eye(m) if vectors else None,
        )
    if method == "dense":
        return _dense(matrix, rtol, vectors)
    if method == "gram":
        return _gram(matrix, rtol, max_iterations, seed)
    if method == "lu" or (auto and m == n):
        try:
            return lu_rank_analysis(
                matrix,
                square_lu(matrix),
                rtol=rtol,
                vectors=vectors,
                max_iterations=max_iterations,
                seed=seed,
            )
        except (SingularMatrixError, ConvergenceError):
            if not auto:
                raise
            # auto: a structurally or numerically singular LU, or a slow iteration: the
            # shifted method below.
    if not auto:
        return _sparse(matrix, rtol, vectors, max_iterations, seed)
    try:
        return _sparse(matrix, rtol, vectors, max_iterations, seed)
    except ConvergenceError:
        # A dense cluster of tiny non-zero singular values slows the subspace iteration; the
        # SVD is exact and still affordable here. Larger matrices get a longer iteration first
        # (a sequential pack of N = 8,192 needs ~300-1,000 iterations: measured residual 4e-10
        # against a tolerance of 2e-10 after 200) and re-raise if that fails too.
        if m + n > _DENSE_FALLBACK_LIMIT:
            for budget in (5 * max_iterations, 20 * max_iterations):
                try:
                    return _sparse(matrix, rtol, vectors, budget, seed)
                except ConvergenceError as exc:
                    last = exc
            raise last from None
        return dataclasses.replace(_dense(matrix, rtol, vectors), method="dense (sparse fallback)")


def _checked(analysis: RankAnalysis) -> RankAnalysis:
    if analysis.ambiguous:
        raise RankDeterminationError(
            f"rank of the {analysis.n_rows}x{analysis.n_columns} contact matrix is ambiguous: a "
            f"singular value ({analysis.s_min_nonzero:.3g}) lies within a factor {GAP_FACTOR:g} "
            f"of the zero tolerance {analysis.tolerance:.3g} (= {RANK_RTOL:g} s_max)"
        )
    return analysis


def _counting_analysis(network: ContactNetwork, method: str) -> RankAnalysis:
    """The rank analysis behind the counting functions (no vectors needed).

    ``auto`` tries the ``gram`` method first on a non-square M above the dense limit (it is
    3-15x faster than ``sparse`` there and certifies its count, module docstring) and falls back
    to :func:`rank_analysis` ``auto`` when it refuses (structurally deficient M, a singular or
    overflowing Gram LU, a singular value it cannot certify, or no convergence in
    ``_GRAM_ITERATIONS``). The counts are those of ``rank_analysis``: only the time differs.
    """
    if method != "auto":
        return rank_analysis(network, method=method)
    matrix = _as_matrix(network)
    m, n = matrix.shape
    if m != n and m + n > _DENSE_AUTO_LIMIT and min(m, n) > 0:
        try:
            return _gram(matrix, RANK_RTOL, _GRAM_ITERATIONS, 0)
        except (SingularMatrixError, ConvergenceError):
            pass  # the general route below decides
    return rank_analysis(matrix, method="auto")


def null_space_dimension(network: ContactNetwork, *, method: str = "auto") -> int:
    """dim null M: the number of independent states of self-stress.

    ``method`` as for :func:`rank_analysis`; ``auto`` tries ``gram`` first on a non-square M
    (see ``_counting_analysis``).

    Raises
    ------
    RankDeterminationError
        When a singular value lies too close to the tolerance to decide.
    """
    return _checked(_counting_analysis(network, method)).null_space_dimension


def floppy_mode_count(network: ContactNetwork, *, method: str = "auto") -> int:
    """dim null M^T: the number of floppy modes (unbalanceable load directions).

    Periodic packs without fixed beads have at least the two uniform translations. ``method``
    as for :func:`null_space_dimension`.
    """
    return _checked(_counting_analysis(network, method)).floppy_mode_count
