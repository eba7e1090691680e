"""Contact forces from force balance ``M f = F`` (paper Sec. II).

One factorisation per network serves every right-hand side (:class:`ForceSolver`). Every solve
is checked against the full M: a relative residual ``|M f - F| / |F|`` above ``residual_tol``
raises :class:`~isostatic.errors.ForceBalanceError` unless the normwise backward error
``|M f - F| / (|M|_2 |f| + |F|)`` is below ``backward_tol`` (the solve is then exact for a
matrix and load perturbed by that relative amount, which is all float64 can offer when the
forces are huge: at ``|f| ~ 1e6`` rounding alone leaves ``|M f - F| / |F| ~ 1e-9``), and a load
with a component along the floppy modes raises
:class:`~isostatic.errors.InconsistentLoadError`. No least-squares answer that violates force
balance is ever returned. Every check is written ``not (error <= bound)`` so that a NaN fails it.

Loads are scaled before any norm is taken: each right-hand side is divided by the power of two
nearest its largest entry (exact in floating point), solved and checked at that scale, and its
forces multiplied back. A load of ``1e160`` or ``1e-170`` is thus judged exactly like the same
load at unit scale (no overflow to NaN residuals, no underflow to zero residuals); forces that
overflow (or underflow below the normal range) when scaled back raise ForceBalanceError. Unit
loads are unchanged bit for bit.

Methods
-------
Each method is one small factorisation object (``ForceSolver.factorisation``), chosen once when
the solver is built; solving is that object's ``solve``.

``lu``
    Square M of full rank: sparse LU (SuperLU) of M; the unique solution.
``normal``
    Full row rank (isostatic or hyperstatic): the min-norm solution ``f = M^T u`` with
    ``D u = F``, ``D = M M^T`` factorised once by sparse LU, with correction steps
    (corrected semi-normal equations; ``CORRECTION_STEPS = 2`` steps), which recovers the
    accuracy lost to ``kappa(D) = kappa(M)^2`` as long as ``kappa(M) < ~1e7``.
``deflated``
    M with floppy modes (rank-deficient rows): a basis V of null M^T from
    :func:`~isostatic.mechanics.rank.rank_analysis` checks consistency (``|V^T F| / |F|``) and the
    bordered system ``[[D, V], [V^T, -I]]`` gives the min-norm solution on the range of M.
``lsqr``, ``lsmr``
    SciPy's iterative solvers from x0 = 0 (they converge to the min-norm solution of a
    consistent system), stopping at ``iterative_tol``; non-convergence raises ConvergenceError.
``dense``
    LAPACK SVD of the dense M: the min-norm solution by the pseudo-inverse with the package's
    rank tolerance; the reference for small networks.
``auto``
    ``lu`` for square M and ``normal`` for wide M, each accepted only when a condition estimate
    shows M far from singular (``kappa < 1 / RANK_RTOL``); otherwise the rank is computed and
    ``deflated`` (or the direct method, if M proves to have full row rank) is used.
``auto_lu``
    ``auto``, except that a square M whose sparse LU exists with finite, non-zero pivots keeps
    that LU however ill-conditioned: every solve is then accepted on its residual or backward
    error, as for ``lu``, and reports ``method = "lu (ill-conditioned)"`` when the condition
    estimate is at or above ``1 / RANK_RTOL`` (read ``forward_error_bound`` for the digits
    left). No rank analysis is made on that branch. Why (issue 27.5): diagonal lattices at
    disorder beta = 0.5-1.0 are structurally rigid, but forces grow multiplicatively with depth,
    so M has 3-18 singular values below the rank tolerance (condition 1e13-1e35): ``auto``
    treats them as floppy modes and refuses every point load (and spends up to minutes in the
    rank analysis at beta = 1), while the LU solves every load with backward errors of
    1e-17-1e-16. Where ``auto`` accepts its direct factorisation, ``auto_lu`` is the same
    factorisation (bit-identical forces); a non-square or structurally deficient M, or an LU
    with a zero pivot, goes the ``auto`` way.

Singular matrices never reach SuperLU through ``lu`` or ``normal``: the structural rank of M (a
maximum bipartite matching of its sparsity pattern, an upper bound on the numerical rank) is
checked first, and a structurally rank-deficient M (every floor-cut pack with a free top seen so
far) raises :class:`~isostatic.errors.SingularMatrixError`, or, under ``auto``, goes straight to
the rank analysis. Factorising such a matrix made SuperLU hand illegal arguments to BLAS, which
printed "On entry to DGEMV parameter number 2 had an illegal value" to the terminal. A numerically
singular M that SuperLU refuses raises SingularMatrixError too, never SciPy's ``RuntimeError``.

Why one long module: one small factorisation class per method and the checked solve they share;
the acceptance rules must stay beside every method.
"""

from __future__ import annotations

import dataclasses
import numbers
import time
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from isostatic.errors import (
    ConvergenceError,
    ForceBalanceError,
    InconsistentLoadError,
    InvalidArgumentError,
    SingularMatrixError,
)
from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.mechanics.rank import (
    RANK_RTOL,
    RankAnalysis,
    largest_singular_value,
    lu_rank_analysis,
    rank_analysis,
    structural_rank,
)
from isostatic.network import ContactNetwork

__all__ = [
    "DEFAULT_BACKWARD_TOL",
    "DEFAULT_CONSISTENCY_TOL",
    "DEFAULT_RESIDUAL_TOL",
    "METHODS",
    "ForceSolution",
    "ForceSolver",
    "factorize",
    "solve_forces",
]


METHODS = ("auto", "auto_lu", "lu", "normal", "deflated", "lsqr", "lsmr", "dense")


DEFAULT_RESIDUAL_TOL = 1e-9


DEFAULT_CONSISTENCY_TOL = 1e-8


DEFAULT_BACKWARD_TOL = 1e-13


# Correction steps of the corrected semi-normal equations (``normal``, ``deflated``). One step
# leaves backward errors of 2-6e-14 at kappa(M) ~ 5e6 (closed-line kagome lattices of the
# default sweep, floppy mode deflated), within a factor 2-5 of DEFAULT_BACKWARD_TOL, so that
# rounding alone (a different but equally exact floppy basis) decided whether 20 cluster
# loads of one pack were accepted; a second step brings them to 6e-17 for two more solves.
CORRECTION_STEPS = 2


@dataclasses.dataclass(frozen=True)
class ForceSolution:
    """Contact forces for one load or a stack of loads.

    Attributes
    ----------
    forces : ndarray, shape (n,) or (k, n)
        Contact forces per unit of the applied force scale; ``f > 0`` compressive.
    residual : float or ndarray (k,)
        Relative force-balance residual ``|M f - F| / |F|`` (0 for a zero load).
    backward_error : float or ndarray (k,)
        Normwise backward error ``|M f - F| / (|M|_2 |f| + |F|)``.
    max_abs_force : float or ndarray (k,)
        Largest ``|f|`` of each solve.
    method : str
        Method actually used.
    n_equations, n_contacts : int
        Shape of M.
    rank : RankAnalysis or None
        Present when the rank was computed (``deflated``, ``dense``, or ``auto`` on an
        ill-conditioned M).
    condition_estimate : float
        Estimate of the 2-norm condition number of M on its range (1-norm estimate for
        ``lu``/``normal``; exact for ``dense``; NaN for iterative methods).
    factor_seconds, solve_seconds : float
        Wall time of the factorisation and of this solve.
    iterations : int or ndarray or None
        Iterations of iterative methods.
    matrix_rank, self_stress_count, floppy_mode_count : int
        Rank of M, dim null M and dim null M^T: from the rank analysis when one was made, or
        implied by an accepted direct factorisation (``lu``: M invertible; ``normal``: full row
        rank); -1 when unknown (iterative methods).
    """

    forces: np.ndarray
    residual: float | np.ndarray
    backward_error: float | np.ndarray
    max_abs_force: float | np.ndarray
    method: str
    n_equations: int
    n_contacts: int
    rank: RankAnalysis | None
    condition_estimate: float
    factor_seconds: float
    solve_seconds: float
    iterations: int | np.ndarray | None = None
    matrix_rank: int = -1
    self_stress_count: int = -1
    floppy_mode_count: int = -1

    @property
    def forward_error_bound(self) -> float | np.ndarray:
        """First-order bound on the relative error of the forces, ``kappa * backward_error``.

        ``|f - f_exact| / |f| <~ condition_estimate * backward_error`` (standard perturbation
        bound of a linear solve). It matters for ``lu`` on a very ill-conditioned but invertible
        M (tall sequential packs, whose point-load forces grow multiplicatively with depth):
        such a solve is accepted on its backward error, and this says how many digits the
        forces keep. NaN when the condition estimate is unknown (iterative methods).
        """
        if np.ndim(self.backward_error):
            return self.condition_estimate * np.asarray(self.backward_error)
        return float(self.condition_estimate * self.backward_error)


def _onenorm_condition(matrix: sp.spmatrix, solve) -> float:
    """1-norm condition estimate ``||A||_1 ||A^-1||_1`` with Higham's estimator."""
    size = matrix.shape[0]
    if size == 0:
        return 1.0
    op = spla.LinearOperator(
        matrix.shape,
        matvec=lambda v: solve(np.asarray(v, dtype=np.float64).ravel()),
        rmatvec=lambda v: solve(np.asarray(v, dtype=np.float64).ravel(), trans="T"),
        dtype=np.float64,
    )
    # onenormest draws its start vectors from numpy's legacy global RNG: seed it for this call
    # only (and restore it) so that the estimate, which is stored, is reproducible.
    saved = np.random.get_state()  # noqa: NPY002 - scipy uses the legacy RNG
    np.random.seed(0)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            inv_norm = (
                spla.onenormest(op)
                if size > 4
                else np.abs(np.column_stack([solve(e) for e in np.eye(size)])).sum(axis=0).max()
            )
    finally:
        np.random.set_state(saved)  # noqa: NPY002
    a_norm = abs(matrix).sum(axis=0).max()
    return float(a_norm * inv_norm) if np.isfinite(inv_norm) else np.inf


def _splu(matrix: sp.spmatrix, what: str) -> spla.SuperLU:
    """SuperLU of ``matrix``; SciPy's singular-factor RuntimeError becomes SingularMatrixError."""
    try:
        return spla.splu(matrix)
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular" or "failed to factorize"
        raise SingularMatrixError(f"sparse LU of {what} failed: {exc}") from exc


def _pivot_condition(lu: spla.SuperLU, matrix: sp.spmatrix) -> float:
    """Condition estimate of a factorised matrix; inf when a pivot is zero or non-finite."""
    # A zero or non-finite pivot means SuperLU factorised a numerically singular matrix:
    # its solves are garbage (and can trip BLAS argument checks), so do not estimate.
    pivots = np.abs(lu.U.diagonal())
    if pivots.size and (not np.all(np.isfinite(pivots)) or pivots.min() == 0.0):
        return np.inf
    return _onenorm_condition(matrix, lu.solve)


# ---------------------------------------------------------------------------- factorisations
class _Factorisation:
    """One method's factorisation of M: ``solve(rhs (m, k)) -> (forces (n, k), iterations)``.

    Attributes shared by every method: ``name``; ``condition_estimate`` (what the solution
    reports); ``floppy`` (orthonormal basis of null M^T, or None when the method does not know
    it); ``full_row_rank`` (True when accepting the factorisation implies rank M = m).
    """

    name = ""
    full_row_rank = False

    def __init__(self) -> None:
        self.condition_estimate = np.nan
        self.floppy: np.ndarray | None = None

    def solve(self, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        raise NotImplementedError


def _require_structural_row_rank(matrix: sp.spmatrix, method: str) -> None:
    m = matrix.shape[0]
    if m == 0:
        return
    srank = int(structural_rank(sp.csr_matrix(matrix)))
    if srank < m:
        raise SingularMatrixError(
            f"method {method!r} needs M of full row rank, but this {m}x{matrix.shape[1]} M is "
            f"structurally rank deficient (structural rank {srank} < {m}: at least {m - srank} "
            "floppy mode(s), e.g. beads with fewer than two active contacts); use 'deflated', "
            "'dense' or 'auto'"
        )


class _LU(_Factorisation):
    """Sparse LU of a square M."""

    name = "lu"
    full_row_rank = True

    def __init__(self, matrix: sp.csc_matrix):
        super().__init__()
        m, n = matrix.shape
        if m != n:
            raise InvalidArgumentError(f"method 'lu' needs a square M; this M is {m}x{n}")
        _require_structural_row_rank(matrix, "lu")
        self.lu = _splu(matrix.tocsc(), f"the {m}x{n} contact matrix M")
        self.raw_condition = _pivot_condition(self.lu, matrix)
        self.condition_estimate = self.raw_condition
        # auto accepts LU only far from singular: kappa_1(M) < 1 / RANK_RTOL.
        self.accept_limit = 1.0 / RANK_RTOL

    def solve(self, rhs):
        return self.lu.solve(rhs), None


class _Normal(_Factorisation):
    """Sparse LU of D = M M^T; corrected semi-normal equations for the min-norm solution."""

    name = "normal"
    full_row_rank = True

    def __init__(self, matrix_csr: sp.csr_matrix):
        super().__init__()
        m, n = matrix_csr.shape
        if m > n:
            raise InvalidArgumentError(
                f"method 'normal' needs full row rank, impossible for this {m}x{n} M "
                "(more equations than contacts); use 'deflated' or 'dense'"
            )
        _require_structural_row_rank(matrix_csr, "normal")
        self.mat, self.mat_t = matrix_csr, matrix_csr.T
        d = (matrix_csr @ matrix_csr.T).tocsc()
        self.lu = _splu(d, f"D = M M^T ({m}x{m})")
        self.raw_condition = _pivot_condition(self.lu, d)
        self.condition_estimate = float(np.sqrt(self.raw_condition))
        # kappa_1(D) ~ kappa(M)^2: the same 1 / RANK_RTOL bound on kappa(M).
        self.accept_limit = 1.0 / RANK_RTOL**2

    def solve(self, rhs):
        mat, mat_t = self.mat, self.mat_t
        f = mat_t @ self.lu.solve(rhs)
        for _ in range(CORRECTION_STEPS):
            f = f + mat_t @ self.lu.solve(rhs - mat @ f)
        return f, None


class _Deflated(_Factorisation):
    """Bordered system ``[[D, V], [V^T, -I]]`` with V an orthonormal basis of null M^T."""

    name = "deflated"

    def __init__(self, matrix_csr: sp.csr_matrix, analysis: RankAnalysis):
        super().__init__()
        v = analysis.left_null_space
        k = v.shape[1]
        self.mat, self.mat_t = matrix_csr, matrix_csr.T
        d = (matrix_csr @ matrix_csr.T).tocsc()
        if k:
            bordered = sp.bmat(
                [[d, sp.csc_matrix(v)], [sp.csc_matrix(v.T), -sp.identity(k)]], format="csc"
            )
        else:
            bordered = d
        self.lu = _splu(
            bordered,
            f"the bordered system of D = M M^T with {k} floppy mode(s) (the rank analysis "
            f"found rank {analysis.rank}; its null-space basis may be inaccurate)",
        )
        self.floppy = v
        self.condition_estimate = analysis.condition_number

    def solve(self, rhs):
        mat, mat_t = self.mat, self.mat_t
        m = mat.shape[0]
        pad = np.zeros((self.floppy.shape[1], rhs.shape[1]))

        def solve(b):
            return self.lu.solve(np.vstack([b, pad]))[:m]

        f = mat_t @ solve(rhs)
        for _ in range(CORRECTION_STEPS):
            f = f + mat_t @ solve(rhs - mat @ f)
        return f, None


class _Dense(_Factorisation):
    """Pseudo-inverse of the dense M from LAPACK's SVD, with the package's rank tolerance."""

    name = "dense"

    def __init__(self, matrix: sp.csc_matrix, analysis: RankAnalysis):
        super().__init__()
        a = matrix.toarray()
        try:
            u, s, vt = np.linalg.svd(a, full_matrices=False)
        except np.linalg.LinAlgError as exc:
            raise ConvergenceError(f"dense SVD of the {a.shape} contact matrix: {exc}") from exc
        r = analysis.rank
        self.pinv = (vt[:r].T / s[:r]) @ u[:, :r].T
        self.floppy = analysis.left_null_space
        self.condition_estimate = analysis.condition_number

    def solve(self, rhs):
        return self.pinv @ rhs, None


class _Iterative(_Factorisation):
    """LSQR or LSMR from x0 = 0, one right-hand side at a time (nothing is factorised)."""

    def __init__(self, name: str, matrix_csr: sp.csr_matrix, tol: float, maxiter: int):
        super().__init__()
        self.name = name
        self.mat = matrix_csr
        self.tol = tol
        self.maxiter = maxiter

    def solve(self, rhs):
        mat = self.mat
        solver = spla.lsqr if self.name == "lsqr" else spla.lsmr
        out = np.zeros((mat.shape[1], rhs.shape[1]))
        its = np.zeros(rhs.shape[1], dtype=np.int64)
        for col in range(rhs.shape[1]):
            if not np.any(rhs[:, col]):
                continue
            kw = dict(atol=self.tol, btol=self.tol)
            kw["iter_lim" if self.name == "lsqr" else "maxiter"] = self.maxiter
            result = solver(mat, rhs[:, col], **kw)
            istop, its[col] = result[1], result[2]
            if istop == 7:  # both solvers: the iteration limit was reached
                raise ConvergenceError(
                    f"{self.name} reached its iteration limit ({self.maxiter}) on load "
                    f"{col} without meeting tolerance {self.tol:g}"
                )
            out[:, col] = result[0]
        return out, its


# ---------------------------------------------------------------------------- the solver
def _positive(name: str, value) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = np.nan
    if isinstance(value, bool) or not (np.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"{name} must be a positive number; got {name}={value!r}")
    return v


def _load_scales(b: np.ndarray) -> np.ndarray:
    """Per column, the power of two nearest below its largest |entry| (1 for a zero column).

    Dividing by a power of two is exact, and every operation of a solve commutes with it, so a
    unit load is solved bit for bit as before while 1e160 or 1e-170 loads neither overflow nor
    underflow in the norms.
    """
    peak = np.abs(b).max(axis=0) if b.shape[0] else np.zeros(b.shape[1])
    _, exponent = np.frexp(peak)
    return np.where(peak > 0, np.ldexp(1.0, exponent - 1), 1.0)


class ForceSolver:
    """The force-balance problem of one network, factorised once for many loads.

    Parameters
    ----------
    network : ContactNetwork
    method : str
        One of :data:`METHODS` (module docstring).
    residual_tol : float
        Bound on the relative residual of every solve (default 1e-9).
    backward_tol : float
        A solve above ``residual_tol`` is still accepted when its normwise backward error
        ``|M f - F| / (|M|_2 |f| + |F|)`` is at most this (default 1e-13, ~450 eps): the
        forward error is then bounded by about ``condition_estimate * backward_error``.
    consistency_tol : float
        Bound on ``|V^T F| / |F|`` for loads on networks with floppy modes (default 1e-8).
    iterative_tol : float
        ``atol = btol`` of LSQR/LSMR (default 1e-12).
    iterative_maxiter : int or None
        Iteration cap of LSQR/LSMR, an integer >= 1 (default ``max(10 n, 100)``).
    rank : RankAnalysis, optional
        A rank analysis with vectors already computed for this network (saves recomputing).

    Attributes
    ----------
    method : str
        The method chosen (``auto`` resolved).
    factorisation : object
        The chosen method's factorisation (module docstring); ``min_norm_unchecked`` and
        ``solve_rhs`` call its ``solve``.
    matrix, matrix_csr : sparse (m, n)
        M in CSC and CSR form.
    rank : RankAnalysis or None
        The rank analysis, when one was made or given.
    condition_estimate : float
        What every solution reports (see :class:`ForceSolution`).

    Raises
    ------
    InvalidArgumentError
        Unknown method, non-positive tolerance or iteration cap, ``lu`` on a non-square M,
        ``normal`` on a tall M.
    SingularMatrixError
        ``lu`` or ``normal`` on an M without full row rank.

    Examples
    --------
    >>> solver = ForceSolver(network)                      # doctest: +SKIP
    >>> sol = solver.solve(loads)  # loads (k, N, 2)        # doctest: +SKIP
    """

    def __init__(
        self,
        network: ContactNetwork,
        method: str = "auto",
        *,
        residual_tol: float = DEFAULT_RESIDUAL_TOL,
        backward_tol: float = DEFAULT_BACKWARD_TOL,
        consistency_tol: float = DEFAULT_CONSISTENCY_TOL,
        iterative_tol: float = 1e-12,
        iterative_maxiter: int | None = None,
        rank: RankAnalysis | None = None,
    ):
        if not isinstance(network, ContactNetwork):
            raise InvalidArgumentError(
                f"network must be a ContactNetwork; got {type(network).__name__}"
            )
        if not isinstance(method, str) or method not in METHODS:
            raise InvalidArgumentError(f"method must be one of {METHODS}; got {method!r}")
        self.network = network
        self.residual_tol = _positive("residual_tol", residual_tol)
        self.backward_tol = _positive("backward_tol", backward_tol)
        self.consistency_tol = _positive("consistency_tol", consistency_tol)
        self.iterative_tol = _positive("iterative_tol", iterative_tol)
        self.matrix = contact_matrix(network)
        self.matrix_csr = self.matrix.tocsr()
        n = self.matrix.shape[1]
        if iterative_maxiter is None:
            self.iterative_maxiter = max(10 * n, 100)
        elif (
            isinstance(iterative_maxiter, bool)
            or not isinstance(iterative_maxiter, numbers.Integral)
            or iterative_maxiter < 1
        ):
            raise InvalidArgumentError(
                f"iterative_maxiter must be None or an integer >= 1; got "
                f"iterative_maxiter={iterative_maxiter!r}"
            )
        else:
            self.iterative_maxiter = int(iterative_maxiter)
        self.rank: RankAnalysis | None = rank
        self._norm: float | None = None
        start = time.perf_counter()
        if method in ("auto", "auto_lu"):
            self.factorisation = self._choose(keep_square_lu=method == "auto_lu")
        else:
            self.factorisation = self._build(method)
        self.method = self.factorisation.name
        self.condition_estimate = self.factorisation.condition_estimate
        self.factor_seconds = time.perf_counter() - start

    # ------------------------------------------------------------------ factorisation
    def _ensure_rank(self) -> RankAnalysis:
        if self.rank is None or self.rank.left_null_space is None:
            self.rank = rank_analysis(self.matrix, vectors=True)
        return self.rank

    def _build(self, method: str) -> _Factorisation:
        """The factorisation of an explicitly requested method."""
        if method == "lu":
            fact = _LU(self.matrix)
        elif method == "normal":
            fact = _Normal(self.matrix_csr)
        elif method == "deflated":
            return _Deflated(self.matrix_csr, self._ensure_rank())
        elif method == "dense":
            analysis = self.rank
            if analysis is None or analysis.method != "dense" or analysis.null_space is None:
                analysis = rank_analysis(self.matrix, method="dense", vectors=True)
            self.rank = analysis
            return _Dense(self.matrix, analysis)
        else:  # lsqr, lsmr
            return _Iterative(method, self.matrix_csr, self.iterative_tol, self.iterative_maxiter)
        if not np.isfinite(fact.raw_condition):
            raise SingularMatrixError(
                f"method {method!r}: the sparse LU has a zero or non-finite pivot (M is "
                "numerically singular); use 'deflated', 'dense' or 'auto'"
            )
        return fact

    def _choose(self, keep_square_lu: bool = False) -> _Factorisation:
        """``auto``: one decision, made here, from the shape, structure and conditioning of M.

        ``keep_square_lu`` (``auto_lu``) keeps an ill-conditioned square LU with finite
        pivots instead of analysing the rank (module docstring).
        """
        m, n = self.matrix.shape
        if m == 0:
            return self._build("dense")
        direct = None
        if m <= n:
            # Only a structurally full-row-rank M is handed to SuperLU (module docstring): the
            # constructors check it once and raise SingularMatrixError otherwise.
            try:
                direct = _LU(self.matrix) if m == n else _Normal(self.matrix_csr)
            except SingularMatrixError:
                direct = None
            if direct is not None and direct.raw_condition < direct.accept_limit:
                return direct
        if keep_square_lu and isinstance(direct, _LU) and np.isfinite(direct.raw_condition):
            direct.name = "lu (ill-conditioned)"
            return direct
        if isinstance(direct, _LU) and np.isfinite(direct.raw_condition) and self.rank is None:
            # The LU exists: inverse iteration with it finds the near-null directions in
            # seconds, where the shifted sparse method crawls through the many tiny singular
            # values of a tall sequential pack (rank module docstring, method ``lu``).
            try:
                self.rank = lu_rank_analysis(self.matrix, direct.lu, vectors=True)
            except ConvergenceError:
                pass  # the general rank analysis below decides
        analysis = self._ensure_rank()
        if analysis.floppy_mode_count == 0 and direct is not None:
            if np.isfinite(direct.raw_condition):
                # Ill-conditioned but of full row rank under the tolerance rule: keep the direct
                # factorisation, reporting the exact condition number.
                direct.condition_estimate = analysis.condition_number
                return direct
        return _Deflated(self.matrix_csr, analysis)

    # ------------------------------------------------------------------ solving
    @property
    def floppy_modes(self) -> np.ndarray | None:
        """Orthonormal basis of null M^T (m, k) when known, else None."""
        if self.factorisation.floppy is not None:
            return self.factorisation.floppy
        if self.rank is not None and self.rank.left_null_space is not None:
            return self.rank.left_null_space
        return None

    def floppy_basis(self) -> np.ndarray:
        """Orthonormal basis of null M^T, shape (m, k), computing the rank if needed.

        Zero columns for an accepted ``lu``/``normal`` factorisation (full row rank).
        """
        v = self.floppy_modes
        if v is not None:
            return v
        if self.factorisation.full_row_rank:
            return np.zeros((self.matrix.shape[0], 0))
        return self._ensure_rank().left_null_space

    @property
    def norm_2(self) -> float:
        """``|M|_2``, the largest singular value of M (computed once, to ~1e-6 relative)."""
        if self._norm is None:
            self._norm = largest_singular_value(self.matrix)
        return self._norm

    def _check_consistency(self, rhs: np.ndarray) -> None:
        v = self.floppy_modes
        if v is None or v.shape[1] == 0:
            return
        norms = np.linalg.norm(rhs, axis=0)
        proj = np.linalg.norm(v.T @ rhs, axis=0)
        rel = np.divide(proj, norms, out=np.zeros_like(proj), where=norms > 0)
        bad = ~(rel <= self.consistency_tol)  # written so that NaN fails
        if np.any(bad):
            worst = int(np.flatnonzero(bad)[np.argmax(np.where(np.isnan(rel), np.inf, rel)[bad])])
            raise InconsistentLoadError(
                f"the load is not in the image of M: the network has {v.shape[1]} floppy "
                f"mode(s) and load {worst} has a relative component {rel[worst]:.3g} along them "
                f"(bound {self.consistency_tol:g}); no contact forces balance it. Spread the "
                "force over a cluster (isostatic.cluster_force) or add a boundary.",
                projection=float(rel[worst]),
            )

    def min_norm_unchecked(self, rhs: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
        """Forces for right-hand sides (m, k) without residual or consistency checks.

        Returns the forces (n, k) and, for iterative methods, the iteration counts.
        Used internally and by :func:`~isostatic.mechanics.cluster_forces.cluster_force` on
        projected loads.
        """
        return self.factorisation.solve(rhs)

    def solve_rhs(self, rhs: np.ndarray) -> ForceSolution:
        """Solve ``M f = F`` for right-hand sides in row layout, shape (m,) or (m, k)."""
        b, single = self._load_columns(rhs)
        start = time.perf_counter()
        scales = _load_scales(b)
        unit = bool(np.all(scales == 1.0))
        if not unit:  # dividing by 1 is the identity: unit loads skip the copy
            b = b / scales  # exact: powers of two
        self._check_consistency(b)
        f, its = self.min_norm_unchecked(b)
        # max and min propagate NaN and inf, so the largest |f| is also the finiteness check
        # (one pass and no temporary of the size of f, where abs() and isfinite() made two).
        if f.size:
            fmax_scaled = np.maximum(f.max(axis=0), -f.min(axis=0))
        else:
            fmax_scaled = np.zeros(f.shape[1])
        if not np.all(np.isfinite(fmax_scaled)):
            raise ForceBalanceError(
                f"method {self.method!r} produced non-finite forces (condition estimate "
                f"{self.condition_estimate:.3g})"
            )
        rel, backward = self._balance_errors(f, b)
        f, fmax = self._restore_scale(f, fmax_scaled, scales, unit)
        return self._solution(f, single, rel, backward, fmax, its, time.perf_counter() - start)

    def _load_columns(self, rhs) -> tuple[np.ndarray, bool]:
        """The right-hand sides as columns (m, k), checked, and whether a single one was given."""
        try:
            rhs = np.asarray(rhs, dtype=np.float64)
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(f"right-hand side must be numeric ({exc})") from exc
        single = rhs.ndim == 1
        b = rhs[:, None] if single else rhs
        if b.ndim != 2 or b.shape[0] != self.matrix.shape[0]:
            raise InvalidArgumentError(
                f"right-hand side must have shape ({self.matrix.shape[0]},) or "
                f"({self.matrix.shape[0]}, k); got {rhs.shape}"
            )
        if not np.all(np.isfinite(b)):
            raise InvalidArgumentError("right-hand side contains non-finite values")
        return b, single

    def _balance_errors(self, f: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Relative residual and backward error of each column (k,) of ``M f = b``; raises
        when both bounds fail for any column, naming a floppy component when that is why."""
        norms = np.linalg.norm(b, axis=0)
        # Forces near the overflow threshold make these inf or NaN: the checks below refuse
        # both, so the floating-point warnings are not needed.
        with np.errstate(over="ignore", invalid="ignore"):
            res = np.linalg.norm(self.matrix_csr @ f - b, axis=0)
            rel = np.divide(res, norms, out=np.where(res > 0, np.inf, 0.0), where=norms > 0)
            scale = self.norm_2 * np.linalg.norm(f, axis=0) + norms
            backward = np.divide(res, scale, out=np.zeros_like(res), where=scale > 0)
        # Accepted when either bound holds; written so that a NaN fails both.
        rejected = ~(rel <= self.residual_tol) & ~(backward <= self.backward_tol)
        if not np.any(rejected):
            return rel, backward
        worst = int(np.flatnonzero(rejected)[np.argmax(rel[rejected])])
        v = self.floppy_modes
        if v is not None and v.shape[1] and norms[worst] > 0:
            # A floppy component below consistency_tol but above residual_tol is what the
            # least-squares residual then is: name the cause, not the symptom.
            proj = float(np.linalg.norm(v.T @ b[:, worst]) / norms[worst])
            if proj > self.residual_tol:
                raise InconsistentLoadError(
                    f"the load is not in the image of M to within the residual bound "
                    f"{self.residual_tol:g}: load {worst} has a relative component "
                    f"{proj:.3g} along the network's {v.shape[1]} floppy mode(s) (below the "
                    f"consistency bound {self.consistency_tol:g}, but no contact forces "
                    f"balance it: residual {rel[worst]:.3g}). Remove that component, spread "
                    "the force over a cluster (isostatic.cluster_force) or add a boundary.",
                    projection=proj,
                )
        raise ForceBalanceError(
            f"method {self.method!r}: relative force-balance residual {rel[worst]:.3g} of "
            f"load {worst} exceeds the bound {self.residual_tol:g} and its backward error "
            f"{backward[worst]:.3g} exceeds {self.backward_tol:g} (condition estimate "
            f"{self.condition_estimate:.3g}, max |f| {np.abs(f[:, worst]).max():.3g}); the "
            "result is discarded",
            residual=float(rel[worst]),
        )

    def _restore_scale(self, f, fmax_scaled, scales, unit) -> tuple[np.ndarray, np.ndarray]:
        """The forces and their largest |f| per column at the loads' own scale; raises when
        that over- or underflows float64."""
        with np.errstate(over="ignore", under="ignore"):
            if not unit:
                f = f * scales
            fmax = fmax_scaled * scales
        lost = ~np.isfinite(fmax) | ((fmax_scaled > 0) & (fmax < np.finfo(np.float64).tiny))
        if np.any(lost):
            worst = int(np.flatnonzero(lost)[0])
            raise ForceBalanceError(
                f"method {self.method!r}: the forces of load {worst} (max |f| "
                f"{fmax_scaled[worst]:.3g} per unit of its scale {scales[worst]:.3g}) "
                f"{'overflow' if not np.isfinite(fmax[worst]) else 'underflow'} float64; "
                "rescale the load",
            )
        return f, fmax

    def _solution(self, f, single, rel, backward, fmax, its, elapsed) -> ForceSolution:
        m, n = self.matrix.shape
        if self.rank is not None:
            rank = self.rank.rank
        elif self.factorisation.full_row_rank:
            rank = m
        else:
            rank = -1
        forces = f[:, 0] if single else np.ascontiguousarray(f.T)
        return ForceSolution(
            forces=forces,
            residual=float(rel[0]) if single else rel,
            backward_error=float(backward[0]) if single else backward,
            max_abs_force=float(fmax[0]) if single else fmax,
            method=self.method,
            n_equations=m,
            n_contacts=n,
            rank=self.rank,
            condition_estimate=float(self.condition_estimate),
            factor_seconds=self.factor_seconds,
            solve_seconds=elapsed,
            iterations=None if its is None else (int(its[0]) if single else its),
            matrix_rank=rank,
            self_stress_count=n - rank if rank >= 0 else -1,
            floppy_mode_count=m - rank if rank >= 0 else -1,
        )

    def solve(self, applied: np.ndarray) -> ForceSolution:
        """Solve for per-bead loads ``applied`` of shape (N, 2) or (k, N, 2).

        Forces on fixed beads are absorbed by the boundary and ignored.
        """
        return self.solve_rhs(applied_vector(self.network, applied))


def factorize(network: ContactNetwork, method: str = "auto", **options) -> ForceSolver:
    """Factorise a network's force-balance problem once; see :class:`ForceSolver`."""
    return ForceSolver(network, method, **options)


def solve_forces(
    network: ContactNetwork, applied: np.ndarray, method: str = "auto", **options
) -> ForceSolution:
    """Contact forces balancing ``applied`` (N, 2) or a stack (k, N, 2) of loads.

    The min-norm solution (minimise ``|f|^2`` subject to ``M f = F``, the paper's
    prescription) when M has states of self-stress; the unique solution when M is square and
    invertible. Raises InconsistentLoadError when the load is not in the image of M and
    ForceBalanceError when a solve misses its residual bound. See :class:`ForceSolver` for the
    options and the module docstring for the methods.
    """
    return ForceSolver(network, method, **options).solve(applied)
