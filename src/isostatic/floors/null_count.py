"""The exact fast null-space count of a floor (the annealing energy of paper Sec. IV.C).

Exact fast null-space count
---------------------------
Let S be the band beads (every path lies in S). The rows of M outside S do not depend on the
path: call that block K (rows of beads not in S, all n columns), and let N_K be an orthonormal
basis of null K, computed once. Then exactly

    null M_floor = N_K . null(M_floor[S rows] N_K),  so  dim null M_floor = dim null K - rank H,

with H = M_floor[S rows] N_K, a dense 2|S| x dim(null K) matrix. Contacts with both ends in S
have zero columns in K, so N_K holds them as unit vectors and H holds their columns of M as they
are; the others enter through a once-computed basis of the null space of K restricted to them
(:func:`isostatic.mechanics.rank.rank_analysis`, method "auto"). A floor changes only entries of M
in the rows of its path beads, so a count is a copy of a precomputed H, a small correction, and one
dense SVD of a matrix of that size.

Why the count follows the package's tolerance rule (a singular value of M_floor at most
``RANK_RTOL * s_max`` is zero, :mod:`isostatic.mechanics.rank`), not just exact arithmetic: in the
orthonormal frame ``[N_K, W]`` (W spans the row space of K) ``M_floor = [[0, A], [H, B]]`` with
``A = K W`` of full column rank and smallest singular value sigma_K. Eliminating the W part
exactly gives the Schur form ``F(y) = y^T H^T S H y``, ``S = (I + Y X Y^T)^-1`` with
``Y = M_floor[S rows]`` and ``X = (K^T K)^+`` (only its block on the contacts touching S is
needed; computed once from a bordered sparse system). With ``T = I + Y X Y^T = L L^T`` and
``mu_j`` the singular values of ``L^-1 H``, ascending, Courant-Fischer gives, for every small
singular value sigma_j of M_floor,

    sigma_j <= mu_j <= sigma_j / sqrt(1 - (sigma_j / sigma_K)^2),

so near the tolerance mu_j equals sigma_j to a relative ``(sigma_j / sigma_K)^2 / 2``. s_max of
M_floor is bracketed without computing it: the cut removes a matrix that is block diagonal over
path beads, of 2-norm at most ``sqrt(max cut ends of one bead)``, so ``s_lo <= s_max <= s_hi``
from s_max of the uncut M. A value ``mu <= RANK_RTOL * s_lo`` is then certainly zero and
``mu > 1.01 * GAP_FACTOR * RANK_RTOL * s_hi`` certainly nonzero and outside the dense rule's
ambiguous zone. Any mu between the two, or a band whose K is itself ambiguous or has
``sigma_K`` within a factor 10 of that bound, makes the reduced count undecided: the counter
then falls back to the full :func:`isostatic.mechanics.rank.rank_analysis` of M_floor and counts
the fallback (``n_full``); that full rank retries a non-converged sparse iteration with a larger
budget and then, for m + n <= 8000, the dense SVD. A floor that the package rule itself cannot
decide (a singular value within ``GAP_FACTOR`` above the tolerance) is counted at its upper
value (:func:`upper_null_dimension`; ``n_ambiguous``), never raised: it is a fact about that
floor, and counted high it can never be taken for a zero-null-space floor. Nothing is assumed
about the localisation of the null vectors; it only explains why a narrow band already gives
small matrices.

Performance note: the dense SVD is fastest with single-threaded BLAS (``OMP_NUM_THREADS=1``);
``benchmarks/bench_annealing.py`` sets it.

Floor paths are :mod:`isostatic.floors.paths`; the annealing is
:mod:`isostatic.floors.annealing`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from isostatic.errors import ConvergenceError, InvalidArgumentError, RankDeterminationError
from isostatic.floors.paths import _check_base, floor_from_path, path_band
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import GAP_FACTOR, RANK_RTOL, largest_singular_value, rank_analysis
from isostatic.network import ContactNetwork

__all__ = ["FloorNullCounter", "NullCount", "upper_null_dimension"]


@dataclasses.dataclass(frozen=True)
class NullCount:
    """One null-space count: ``dimension`` and the route (``"reduced"``, ``"full"``, or
    ``"ambiguous"``: a full count that the package rule cannot decide, given at its upper value,
    see :meth:`FloorNullCounter._full`)."""

    dimension: int
    method: str


class FloorNullCounter:
    """Exact dim null M of the floor networks of paths inside a band (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y, no cut ends, no fixed beads.
    band : ndarray, shape (N,), bool
        The beads S that paths may use.

    Attributes
    ----------
    n_reduced, n_full : int
        Counts done by the reduced SVD and by the full fallback.
    n_ambiguous : int
        Full counts the package rule could not decide, given at their upper value (included
        in ``n_full``).
    reduced_shape : (int, int)
        Shape of H.
    """

    def __init__(self, network: ContactNetwork, band: np.ndarray) -> None:
        _check_base(network)
        band = np.asarray(band, dtype=bool)
        if band.shape != (network.n_beads,) or not band.any():
            raise InvalidArgumentError("band must be a non-empty boolean mask of shape (N,)")
        self.network = network
        self.band = band
        self.n_reduced = 0
        self.n_full = 0
        self.n_ambiguous = 0
        m_ref = contact_matrix(network).tocsr()
        self._s_ref = largest_singular_value(m_ref)
        c = network.contacts
        in_s = band[c]
        internal = in_s.all(axis=1)
        s_beads = np.flatnonzero(band)
        self._local = np.full(network.n_beads, -1, dtype=np.int64)
        self._local[s_beads] = np.arange(s_beads.size)
        s_rows = np.column_stack([2 * s_beads, 2 * s_beads + 1]).ravel()
        o_beads = np.flatnonzero(~band)
        o_rows = np.column_stack([2 * o_beads, 2 * o_beads + 1]).ravel()
        int_cols = np.flatnonzero(internal)
        out_cols = np.flatnonzero(~internal)
        touch = ~internal & in_s.any(axis=1)
        # Null basis of K restricted to the contacts that have rows outside S.
        k_out = m_ref[o_rows][:, out_cols].tocsc()
        ra = rank_analysis(k_out, vectors=True)
        if np.isfinite(ra.s_min_nonzero):
            self._sigma_k = ra.s_min_nonzero
        else:  # K = 0 (nothing to resolve), or its s_min not resolved (never assume it large)
            self._sigma_k = np.inf if ra.rank == 0 else 0.0
        self._reliable = not ra.ambiguous
        null_out = ra.null_space  # (len(out_cols), k')
        pos_out = np.full(network.n_contacts, -1, dtype=np.int64)
        pos_out[out_cols] = np.arange(out_cols.size)
        t_cols = np.flatnonzero(touch)
        self._null_t = np.ascontiguousarray(null_out[pos_out[t_cols]])  # (|T|, k')
        m_s = m_ref[s_rows].tocsc()
        h_int = m_s[:, int_cols].toarray()
        self._b_t = m_s[:, t_cols].toarray()
        h_t = self._b_t @ self._null_t
        self._h0 = np.ascontiguousarray(np.hstack([h_int, h_t]))
        self._n_int = int_cols.size
        self._dim_k = int_cols.size + null_out.shape[1]
        self._col_int = np.full(network.n_contacts, -1, dtype=np.int64)
        self._col_int[int_cols] = np.arange(int_cols.size)
        self._col_t = np.full(network.n_contacts, -1, dtype=np.int64)
        self._col_t[t_cols] = np.arange(t_cols.size)
        self._int_cols, self._t_cols = int_cols, t_cols
        # X_T = [(K^T K)^+] on the touching contacts, from the bordered system
        # [[K^T K, N'], [N'^T, 0]] [x; l] = [e_t; 0] (nonsingular because N' spans null K).
        try:
            self._x_t = self._pinv_gram_block(k_out, null_out, pos_out[t_cols])
        except RankDeterminationError:
            # An ill-conditioned rest of the pack: every count of this band takes the full
            # route instead (exact, slower); nothing is lost but time.
            self._reliable = False
            self._x_t = np.zeros((t_cols.size, t_cols.size))
        bt = sp.coo_matrix(self._b_t)
        self._bt_rows, self._bt_cols, self._bt_vals = bt.row, bt.col, bt.data
        # Per-bead contact tables for the cut rule: contact, end, other bead, direction angle.
        vec = network.contact_vectors()
        ang = np.arctan2(vec[:, 1], vec[:, 0])
        self._angle: dict[tuple[int, int], float] = {}
        self._ends: dict[int, tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = {}
        rows_c, rows_e, rows_o, rows_a = {}, {}, {}, {}
        for k, (a, b) in enumerate(c):
            a, b = int(a), int(b)
            self._angle[(a, b)] = float(ang[k])
            self._angle[(b, a)] = float(np.arctan2(-vec[k, 1], -vec[k, 0]))
            for bead, end, other, th in ((a, 0, b, ang[k]), (b, 1, a, self._angle[(b, a)])):
                if band[bead]:
                    rows_c.setdefault(bead, []).append(k)
                    rows_e.setdefault(bead, []).append(end)
                    rows_o.setdefault(bead, []).append(other)
                    rows_a.setdefault(bead, []).append(th)
        for bead in rows_c:
            self._ends[bead] = (
                np.array(rows_c[bead], dtype=np.int64),
                np.array(rows_e[bead], dtype=np.int64),
                np.array(rows_o[bead], dtype=np.int64),
                np.array(rows_a[bead], dtype=np.float64),
            )
        self._on_path = np.zeros(network.n_beads, dtype=bool)

    def _cut_ends(self, p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Same result as :func:`floor_cut_ends`, from the per-bead tables (path in band)."""
        on = self._on_path
        on[p] = True
        try:
            out_c, out_e = [], []
            plist = p.tolist()
            n_p = len(plist)
            for q, a in enumerate(plist):
                cc, ee, oo, aa = self._ends[a]
                keep = ~on[oo]
                if not keep.any():
                    continue
                t_next = self._angle[(a, plist[(q + 1) % n_p])]
                sweep_p = (self._angle[(a, plist[q - 1])] - t_next) % (2 * np.pi)
                up = keep & (np.mod(aa - t_next, 2 * np.pi) < sweep_p)
                out_c.append(cc[up])
                out_e.append(ee[up])
        finally:
            on[p] = False
        if not out_c:
            return np.zeros(0, np.int64), np.zeros(0, np.int64)
        return np.concatenate(out_c), np.concatenate(out_e)

    @staticmethod
    def _pinv_gram_block(k_out: sp.csc_matrix, null_out: np.ndarray, idx: np.ndarray) -> np.ndarray:
        if idx.size == 0:
            return np.zeros((0, 0))
        gram = (k_out.T @ k_out).tocsc()
        size = gram.shape[0]
        kk = null_out.shape[1]
        if kk:
            border = sp.csc_matrix(null_out)
            system = sp.bmat([[gram, border], [border.T, None]], format="csc")
        else:
            system = gram
        rhs = np.zeros((size + kk, idx.size))
        rhs[idx, np.arange(idx.size)] = 1.0
        sol = spla.splu(system).solve(rhs)
        resid = np.linalg.norm(system @ sol - rhs) / max(1.0, np.linalg.norm(rhs))
        if not np.isfinite(resid) or resid > 1e-6:
            raise RankDeterminationError(
                f"FloorNullCounter: the bordered Gram system is unreliable (residual {resid:.3g})"
            )
        x = sol[idx]
        return 0.5 * (x + x.T)

    @property
    def reduced_shape(self) -> tuple[int, int]:
        return tuple(self._h0.shape)

    def _full(self, path: np.ndarray) -> NullCount:
        """Full rank of M_floor: sparse, then with a larger iteration budget, then dense.

        A floor whose count is ambiguous under the package rule (a singular value within
        ``GAP_FACTOR`` above the zero tolerance) is counted at its *upper* value, every
        singular value up to ``GAP_FACTOR * RANK_RTOL * s_max`` taken as zero
        (:func:`upper_null_dimension`), and reported with method ``"ambiguous"``. Why upper and
        not a rejected move: the floor is a fact of the search space, and counting it high
        keeps the Metropolis rule well defined (the same floor always gets the same energy)
        while it can never be remembered as a zero-null-space floor (its upper count is >= 1),
        which the responses need: a nearly floppy floor would carry huge forces.
        """
        self.n_full += 1
        floor = floor_from_path(self.network, path)
        ra = _robust_rank(floor, RANK_RTOL)
        if ra.ambiguous:
            self.n_ambiguous += 1
            return NullCount(upper_null_dimension(floor), "ambiguous")
        return NullCount(ra.null_space_dimension, "full")

    def count_detail(self, path: Sequence[int]) -> NullCount:
        """dim null M of ``floor_from_path(network, path)``, and the route taken.

        The path must lie in the band (ValueError otherwise); it is not otherwise validated
        (use :func:`floor_from_path` for that).
        """
        p = np.asarray(path, dtype=np.int64)
        if not self.band[p].all():
            raise InvalidArgumentError("path leaves the band of the counter")
        if not self._reliable:
            return self._full(p)
        h, zero_lo, nonzero_hi = self._reduced(p)
        if nonzero_hi > 0.1 * self._sigma_k:
            return self._full(p)
        mu = sla.svdvals(h, check_finite=False) if h.size else np.zeros(0)
        if np.any((mu > zero_lo) & (mu <= nonzero_hi)):
            return self._full(p)
        self.n_reduced += 1
        rank = int(np.count_nonzero(mu > nonzero_hi))
        return NullCount(self._dim_k - rank, "reduced")

    def null_weights(self, path: Sequence[int], dimension: int) -> tuple[np.ndarray, np.ndarray]:
        """Where the null vectors of a floor live: weight per band contact.

        The ``dimension`` right singular vectors of the scaled reduced matrix with the smallest
        singular values (``dimension`` = dim null M, from :meth:`count`) are mapped to contact
        components (internal contacts directly, contacts leaving the band through the null
        basis of the rest); the weight of a contact is the sum of its squared components over
        those vectors (total ``dimension``: they are orthonormal in the reduced frame, and
        components on contacts far outside the band are not returned). Used only to aim
        annealing moves, never to count.

        Returns
        -------
        contacts : ndarray (c,), int64
        weights : ndarray (c,), float64
        """
        p = np.asarray(path, dtype=np.int64)
        if not self.band[p].all():
            raise InvalidArgumentError("path leaves the band of the counter")
        empty = (np.zeros(0, np.int64), np.zeros(0))
        if dimension <= 0 or not self._reliable:
            return empty
        h, _, _ = self._reduced(p)
        if h.shape[1] == 0:
            return empty
        _, _, vt = sla.svd(h, full_matrices=True, check_finite=False)
        v = vt[-int(dimension) :].T  # (dim_k, d): smallest singular values last
        comp_int = v[: self._n_int]
        comp_t = self._null_t @ v[self._n_int :]
        contacts = np.concatenate([self._int_cols, self._t_cols])
        weights = np.concatenate([(comp_int**2).sum(axis=1), (comp_t**2).sum(axis=1)])
        return contacts, weights

    def _reduced(self, p: np.ndarray) -> tuple[np.ndarray, float, float]:
        """Scaled reduced matrix of a floor and its zero / nonzero thresholds (docstring)."""
        cut_c, cut_e = self._cut_ends(p)
        h = self._h0.copy()
        beads = self.network.contacts[cut_c, cut_e]
        rows = 2 * self._local[beads]
        ci = self._col_int[cut_c]
        sel = ci >= 0
        h[rows[sel], ci[sel]] = 0.0
        h[rows[sel] + 1, ci[sel]] = 0.0
        sel_t = ~sel
        if sel_t.any():
            ct = self._col_t[cut_c[sel_t]]
            r = rows[sel_t]
            e = np.zeros((h.shape[0], ct.size))
            e[r, np.arange(ct.size)] = self._b_t[r, ct]
            e[r + 1, np.arange(ct.size)] = self._b_t[r + 1, ct]
            h[:, self._n_int :] -= e @ self._null_t[ct]
        # Scale H by S^(1/2), S = (I + Y X_T Y^T)^-1, Y = M_floor[S rows, touching columns]:
        # the singular values of L^-1 H (T = L L^T) are those of M_floor to a relative
        # 1/sqrt(1 - (sigma/sigma_K)^2) (module docstring).
        if self._x_t.size:
            keep = np.ones(self._bt_rows.size, dtype=bool)
            if sel_t.any():
                width = self._b_t.shape[1]
                cut = np.concatenate([r * width + ct, (r + 1) * width + ct])
                keep = ~np.isin(self._bt_rows * width + self._bt_cols, cut)
            y = sp.csr_matrix(
                (self._bt_vals[keep], (self._bt_rows[keep], self._bt_cols[keep])),
                shape=self._b_t.shape,
            )
            yx = np.asarray(y @ self._x_t)
            t_mat = np.asarray(y @ yx.T)
            t_mat = 0.5 * (t_mat + t_mat.T)
            t_mat[np.diag_indices_from(t_mat)] += 1.0
            chol = sla.cholesky(t_mat, lower=True, check_finite=False)
            h = sla.solve_triangular(chol, h, lower=True, check_finite=False)
        per_bead = np.bincount(beads, minlength=1).max() if beads.size else 0
        delta = math.sqrt(per_bead)
        s_hi = self._s_ref + delta
        s_lo = max(self._s_ref - delta, 1.0)
        zero_lo = RANK_RTOL * s_lo
        nonzero_hi = 1.01 * GAP_FACTOR * RANK_RTOL * s_hi
        return h, zero_lo, nonzero_hi

    def count(self, path: Sequence[int]) -> int:
        """dim null M of the floor of ``path`` (see :meth:`count_detail`)."""
        return self.count_detail(path).dimension


def _robust_rank(floor: ContactNetwork, rtol: float):
    """rank_analysis of a floor: sparse, a larger iteration budget, then the dense SVD."""
    small = 2 * floor.n_beads + floor.n_contacts <= 8000
    try:
        return rank_analysis(floor, rtol=rtol)
    except (ConvergenceError, RankDeterminationError):
        try:
            return rank_analysis(floor, method="sparse", max_iterations=400, rtol=rtol)
        except (ConvergenceError, RankDeterminationError):
            if not small:
                raise
            return rank_analysis(floor, method="dense", rtol=rtol)


def upper_null_dimension(floor: ContactNetwork | sp.spmatrix | np.ndarray) -> int:
    """dim null M counting every singular value <= ``GAP_FACTOR * RANK_RTOL * s_max`` as zero.

    The upper end of an ambiguous count under the package rule (:mod:`isostatic.mechanics.rank`):
    the rule counts a singular value <= ``RANK_RTOL * s_max`` as zero and calls values up to
    ``GAP_FACTOR`` times that ambiguous; this counts the ambiguous ones as zero too. For an
    unambiguous M it equals the package count.

    Parameters
    ----------
    floor : ContactNetwork or matrix (m, n)

    Returns
    -------
    int
    """
    # The rank at the wider tolerance may itself be "ambiguous" one decade further up; that
    # flag is about the wider rule and is ignored here on purpose.
    if isinstance(floor, ContactNetwork):
        return int(_robust_rank(floor, GAP_FACTOR * RANK_RTOL).null_space_dimension)
    return int(rank_analysis(floor, rtol=GAP_FACTOR * RANK_RTOL).null_space_dimension)


class _CounterCache:
    """Exact floor null-space counts from a few :class:`FloorNullCounter` bands.

    A floor is counted by the most recently used counter whose band holds all its beads; if
    none does, a counter for ``path_band(floor, half_width)`` is built (the count is exact for
    any band containing the floor, so which counter answers never changes a result).
    """

    def __init__(self, network, half_width, max_size, fixed_band=None):
        self.network = network
        self.half_width = float(half_width)
        self.max_size = int(max_size)
        self._counters: list[FloorNullCounter] = []
        self._done_reduced = self._done_full = self._done_ambiguous = 0
        self.n_built = 0
        if fixed_band is not None:
            self._add(FloorNullCounter(network, fixed_band))
        self._fixed = fixed_band is not None

    def _add(self, counter):
        self._counters.insert(0, counter)
        self.n_built += 1
        while len(self._counters) > self.max_size:
            old = self._counters.pop()
            self._done_reduced += old.n_reduced
            self._done_full += old.n_full
            self._done_ambiguous += old.n_ambiguous

    def count(self, path) -> int:
        p = np.asarray(path, dtype=np.int64)
        for q, counter in enumerate(self._counters):
            if counter.band[p].all():
                if q:
                    self._counters.insert(0, self._counters.pop(q))
                return counter.count(p)
        if self._fixed:
            raise InvalidArgumentError("path leaves the band of the counter")
        self._add(FloorNullCounter(self.network, path_band(self.network, p, self.half_width)))
        return self._counters[0].count(p)

    def counter_of(self, path) -> FloorNullCounter | None:
        """The most recently used counter holding ``path``, or None."""
        p = np.asarray(path, dtype=np.int64)
        for counter in self._counters:
            if counter.band[p].all():
                return counter
        return None

    def band_of(self, path) -> np.ndarray | None:
        """Band of the most recently used counter holding ``path``, or None."""
        p = np.asarray(path, dtype=np.int64)
        for counter in self._counters:
            if counter.band[p].all():
                return counter.band
        return None

    @property
    def n_reduced(self) -> int:
        return self._done_reduced + sum(c.n_reduced for c in self._counters)

    @property
    def n_full(self) -> int:
        return self._done_full + sum(c.n_full for c in self._counters)

    @property
    def n_ambiguous(self) -> int:
        return self._done_ambiguous + sum(c.n_ambiguous for c in self._counters)
