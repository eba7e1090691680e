"""Contact forces from force balance ``M f = F`` (paper Sec. II).

One factorisation per network serves every right-hand side (:class:`ForceSolver`). Every solve
is checked against the full M: a relative residual ``|M f - F| / |F|`` above ``residual_tol``
raises :class:`~isostatic.errors.ForceBalanceError` unless the normwise backward error
``|M f - F| / (|M|_2 |f| + |F|)`` is below ``backward_tol`` (the solve is then exact for a
matrix and load perturbed by that relative amount, which is all float64 can offer when the
forces are huge: at ``|f| ~ 1e6`` rounding alone leaves ``|M f - F| / |F| ~ 1e-9``), and a load
with a component along the floppy modes raises
:class:`~isostatic.errors.InconsistentLoadError`. No least-squares answer that violates force
balance is ever returned.

Methods
-------
``lu``
    Square M of full rank: sparse LU (SuperLU) of M; the unique solution.
``normal``
    Full row rank (isostatic or hyperstatic): the min-norm solution ``f = M^T u`` with
    ``D u = F``, ``D = M M^T`` factorised once by sparse LU, with one step of correction
    (corrected semi-normal equations), which recovers the accuracy lost to ``kappa(D) =
    kappa(M)^2`` as long as ``kappa(M) < ~1e7``.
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
"""

from __future__ import annotations

import dataclasses
import time
import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from isostatic.errors import ConvergenceError, ForceBalanceError, InconsistentLoadError
from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.mechanics.rank import RANK_RTOL, RankAnalysis, largest_singular_value, rank_analysis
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


METHODS = ("auto", "lu", "normal", "deflated", "lsqr", "lsmr", "dense")


DEFAULT_RESIDUAL_TOL = 1e-9


DEFAULT_CONSISTENCY_TOL = 1e-8


DEFAULT_BACKWARD_TOL = 1e-13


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
        Iteration cap of LSQR/LSMR (default ``10 * n``).
    rank : RankAnalysis, optional
        A rank analysis with vectors already computed for this network (saves recomputing).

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
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}; got {method!r}")
        for name, value in (
            ("residual_tol", residual_tol),
            ("backward_tol", backward_tol),
            ("consistency_tol", consistency_tol),
            ("iterative_tol", iterative_tol),
        ):
            if not (np.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be a positive number; got {value!r}")
        self.network = network
        self.residual_tol = float(residual_tol)
        self.backward_tol = float(backward_tol)
        self._norm: float | None = None
        self.consistency_tol = float(consistency_tol)
        self.iterative_tol = float(iterative_tol)
        self.matrix = contact_matrix(network)
        self.matrix_csr = self.matrix.tocsr()
        n = self.matrix.shape[1]
        self.iterative_maxiter = iterative_maxiter or max(10 * n, 100)
        self.rank: RankAnalysis | None = rank
        self.condition_estimate = np.nan
        self._floppy: np.ndarray | None = None
        start = time.perf_counter()
        if method == "auto":
            method = self._choose_and_factor()
        else:
            self._factor(method)
        self.method = method
        self.factor_seconds = time.perf_counter() - start

    # ------------------------------------------------------------------ factorisation
    def _ensure_rank(self) -> RankAnalysis:
        if self.rank is None or self.rank.left_null_space is None:
            self.rank = rank_analysis(self.matrix, vectors=True)
        return self.rank

    def _choose_and_factor(self) -> str:
        m, n = self.matrix.shape
        if m == 0:
            self._factor("dense")
            return "dense"
        direct = "lu" if m == n else ("normal" if m < n else None)
        if direct is not None:
            try:
                self._factor(direct)
                limit = 1.0 / RANK_RTOL if direct == "lu" else 1.0 / RANK_RTOL**2
                if self._raw_condition < limit:
                    return direct
            except RuntimeError:  # SuperLU: "Factor is exactly singular"
                pass
        analysis = self._ensure_rank()
        usable = hasattr(self, "_lu") and np.isfinite(getattr(self, "_raw_condition", np.inf))
        if analysis.floppy_mode_count == 0 and direct is not None and usable:
            # Ill-conditioned but of full row rank under the tolerance rule: keep the direct
            # factorisation (refactor if it raised).
            self.condition_estimate = analysis.condition_number
            return direct
        self._factor("deflated")
        return "deflated"

    def _factor_condition(self, matrix: sp.spmatrix) -> float:
        # A zero or non-finite pivot means SuperLU factorised a numerically singular matrix:
        # its solves are garbage (and can trip BLAS argument checks), so do not estimate.
        pivots = np.abs(self._lu.U.diagonal())
        if pivots.size and (not np.all(np.isfinite(pivots)) or pivots.min() == 0.0):
            return np.inf
        return _onenorm_condition(matrix, self._lu.solve)

    def _factor(self, method: str) -> None:
        m, n = self.matrix.shape
        if method == "lu":
            if m != n:
                raise ValueError(f"method 'lu' needs a square M; this M is {m}x{n}")
            self._lu = spla.splu(self.matrix.tocsc())
            self._raw_condition = self._factor_condition(self.matrix)
            self.condition_estimate = self._raw_condition
        elif method == "normal":
            if m > n:
                raise ValueError(
                    f"method 'normal' needs full row rank, impossible for this {m}x{n} M "
                    "(more equations than contacts); use 'deflated' or 'dense'"
                )
            d = (self.matrix_csr @ self.matrix_csr.T).tocsc()
            self._lu = spla.splu(d)
            self._raw_condition = self._factor_condition(d)
            self.condition_estimate = float(np.sqrt(self._raw_condition))
        elif method == "deflated":
            analysis = self._ensure_rank()
            v = analysis.left_null_space
            k = v.shape[1]
            d = (self.matrix_csr @ self.matrix_csr.T).tocsc()
            if k:
                bordered = sp.bmat(
                    [[d, sp.csc_matrix(v)], [sp.csc_matrix(v.T), -sp.identity(k)]], format="csc"
                )
            else:
                bordered = d
            self._lu = spla.splu(bordered)
            self._floppy = v
            self.condition_estimate = analysis.condition_number
        elif method == "dense":
            analysis = self.rank
            if analysis is None or analysis.method != "dense" or analysis.null_space is None:
                analysis = rank_analysis(self.matrix, method="dense", vectors=True)
            self.rank = analysis
            a = self.matrix.toarray()
            u, s, vt = np.linalg.svd(a, full_matrices=False)
            r = analysis.rank
            self._pinv = (vt[:r].T / s[:r]) @ u[:, :r].T
            self._floppy = analysis.left_null_space
            self.condition_estimate = analysis.condition_number
        elif method in ("lsqr", "lsmr"):
            pass
        else:  # pragma: no cover - guarded in __init__
            raise ValueError(method)

    # ------------------------------------------------------------------ solving
    @property
    def floppy_modes(self) -> np.ndarray | None:
        """Orthonormal basis of null M^T (m, k) when known, else None."""
        if self._floppy is not None:
            return self._floppy
        if self.rank is not None and self.rank.left_null_space is not None:
            return self.rank.left_null_space
        return None

    def _check_consistency(self, rhs: np.ndarray) -> None:
        v = self.floppy_modes
        if v is None or v.shape[1] == 0:
            return
        norms = np.linalg.norm(rhs, axis=0)
        proj = np.linalg.norm(v.T @ rhs, axis=0)
        rel = np.divide(proj, norms, out=np.zeros_like(proj), where=norms > 0)
        worst = int(np.argmax(rel))
        if rel[worst] > self.consistency_tol:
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
        Used internally and by :func:`~isostatic.mechanics.cluster_forces.cluster_force` on projected loads.
        """
        method = self.method
        mat, mat_t = self.matrix_csr, self.matrix_csr.T
        if method == "lu":
            return self._lu.solve(rhs), None
        if method == "normal":
            f = mat_t @ self._lu.solve(rhs)
            f = f + mat_t @ self._lu.solve(rhs - mat @ f)
            return f, None
        if method == "deflated":
            k = self._floppy.shape[1]
            pad = np.zeros((k, rhs.shape[1]))

            def solve(b):
                return self._lu.solve(np.vstack([b, pad]))[: mat.shape[0]]

            f = mat_t @ solve(rhs)
            f = f + mat_t @ solve(rhs - mat @ f)
            return f, None
        if method == "dense":
            return self._pinv @ rhs, None
        solver = spla.lsqr if method == "lsqr" else spla.lsmr
        out = np.zeros((mat.shape[1], rhs.shape[1]))
        its = np.zeros(rhs.shape[1], dtype=np.int64)
        for col in range(rhs.shape[1]):
            if not np.any(rhs[:, col]):
                continue
            kw = dict(
                atol=self.iterative_tol, btol=self.iterative_tol, maxiter=self.iterative_maxiter
            )
            if method == "lsqr":
                kw["iter_lim"] = kw.pop("maxiter")
            result = solver(mat, rhs[:, col], **kw)
            istop, its[col] = result[1], result[2]
            if (method == "lsqr" and istop == 7) or (method == "lsmr" and istop == 7):
                raise ConvergenceError(
                    f"{method} reached its iteration limit ({self.iterative_maxiter}) on load "
                    f"{col} without meeting tolerance {self.iterative_tol:g}"
                )
            out[:, col] = result[0]
        return out, its

    def solve_rhs(self, rhs: np.ndarray) -> ForceSolution:
        """Solve ``M f = F`` for right-hand sides in row layout, shape (m,) or (m, k)."""
        rhs = np.asarray(rhs, dtype=np.float64)
        single = rhs.ndim == 1
        b = rhs[:, None] if single else rhs
        if b.shape[0] != self.matrix.shape[0]:
            raise ValueError(f"right-hand side has {b.shape[0]} rows; M has {self.matrix.shape[0]}")
        start = time.perf_counter()
        self._check_consistency(b)
        f, its = self.min_norm_unchecked(b)
        if not np.all(np.isfinite(f)):
            raise ForceBalanceError(
                f"method {self.method!r} produced non-finite forces (condition estimate "
                f"{self.condition_estimate:.3g})"
            )
        norms = np.linalg.norm(b, axis=0)
        res = np.linalg.norm(self.matrix_csr @ f - b, axis=0)
        rel = np.divide(res, norms, out=np.where(res > 0, np.inf, 0.0), where=norms > 0)
        if self._norm is None:
            self._norm = largest_singular_value(self.matrix)
        scale = self._norm * np.linalg.norm(f, axis=0) + norms
        backward = np.divide(res, scale, out=np.zeros_like(res), where=scale > 0)
        rejected = (rel > self.residual_tol) & (backward > self.backward_tol)
        if np.any(rejected):
            worst = int(np.flatnonzero(rejected)[np.argmax(rel[rejected])])
            raise ForceBalanceError(
                f"method {self.method!r}: relative force-balance residual {rel[worst]:.3g} of "
                f"load {worst} exceeds the bound {self.residual_tol:g} and its backward error "
                f"{backward[worst]:.3g} exceeds {self.backward_tol:g} (condition estimate "
                f"{self.condition_estimate:.3g}, max |f| {np.abs(f[:, worst]).max():.3g}); the "
                "result is discarded",
                residual=float(rel[worst]),
            )
        elapsed = time.perf_counter() - start
        m, n = self.matrix.shape
        if self.rank is not None:
            rank = self.rank.rank
        elif self.method in ("lu", "normal"):
            rank = m
        else:
            rank = -1
        fmax = np.abs(f).max(axis=0) if f.shape[0] else np.zeros(f.shape[1])
        forces = f[:, 0] if single else np.ascontiguousarray(f.T)
        return ForceSolution(
            forces=forces,
            residual=float(rel[0]) if single else rel,
            backward_error=float(backward[0]) if single else backward,
            max_abs_force=float(fmax[0]) if single else fmax,
            method=self.method,
            n_equations=self.matrix.shape[0],
            n_contacts=self.matrix.shape[1],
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
