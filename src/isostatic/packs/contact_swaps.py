"""Reshape a pack's contact-angle distribution by swapping contacts (paper Sec. VI, Fig.
FixContactAngles).

The move (the paper's): remove one existing contact and add one nearest-neighbour pair that is
not in contact. A move is rejected when it does not bring P(theta) closer to the target, or when
it makes M singular; the run stops when fewer than ``stop_rate`` of the attempts over the last
``window`` attempts were accepted. The bead set and the contact count are unchanged, so a square
(isostatic) M stays square.

Distance
--------
Folded contact angles theta in [0, pi/2] (:func:`~isostatic.observables.angles.contact_angles`)
of the counted contacts (those touching no fixed bead, as in
:mod:`isostatic.observables.angles`) are binned on ``B`` equal bins of width ``h = pi / (2 B)``,
``B = len(target)``; ``p_b = count_b / (n_counted h)`` is the pack's density per radian. The
target density ``t`` is normalised to unit integral. The distance is the L2 norm of the density
difference,

    D = sqrt(h * sum_b (p_b - t_b)^2)        (units rad^(-1/2)),

and a move from bin a to bin b (a != b) changes ``D^2`` by ``2 u h (u (c_b - c_a + 1) - (t_b -
t_a))`` with ``u = 1 / (n_counted h)``, an O(1) test. A move is accepted only when it strictly
decreases D: a swap within one bin leaves D unchanged, and such neutral moves (about 1/B of the
attempts) would keep the acceptance rate above a 1 % stop rule forever.

Neighbours and boundaries
-------------------------
``neighbours=factor`` (default 1.4, the hyperstatic comparison packs' factor
:data:`~isostatic.floors.preparations.HYPERSTATIC_FACTOR`, Z ~ 5.7 when all are contacts): a pair
(i, j) is a candidate when its centre distance (minimum image along periodic axes) is below
``factor * (r_i + r_j)``. An explicit (K, 2) array of pairs may be given instead. The current
swappable contacts are added to the candidate pool, so a removed contact can come back.

Only *interior* beads take part: free beads (not ``fixed``) that are not floor-cut boundary beads
(``info["boundary_beads"]``) and have no cut contact end. A contact is swappable when both of its
beads are interior (both ends are then active); every other contact (floor contacts, contacts of
boundary and ceiling beads) is frozen: it is never removed, and no new contact touches a
non-interior bead. The boundary rows of M therefore keep their meaning and their entries.

Singularity test
----------------
A square basis B of the columns of M (all columns when M is square; when M is wide, e.g. hard
ceilings or hyperstatic packs, its first m columns if they are well conditioned, as in a pack
with contacts appended to an isostatic one, else the m pivot columns of a dense LU with partial
pivoting of M^T) is kept in
product form: a SuperLU factorisation of B_0 and eta vectors ``B_k = B_0 E_1 ... E_k`` with
``E = I + (d - e_j) e_j^T``, ``d = B^{-1} c_new`` (one column j changes per move). By the matrix
determinant lemma ``det(B_new) = det(B) d_j``, and with 1-norms

    B_new^{-1} = B^{-1} - (d - e_j) w^T / d_j,   w^T = e_j^T B^{-1}   (Sherman-Morrison),
    kappa_1(B_new) <= |B_new|_1 (|B^{-1}|_1 + |d - e_j|_1 |w|_inf / |d_j|),

with ``|B^{-1}|_1`` the SuperLU-based estimate of the last factorisation plus the terms of the
moves since.

* quick accept: the bound is below ``QUICK_ACCEPT = 1e9``, a factor 10 under the package's rank
  rule ``kappa < 1 / RANK_RTOL = 1e10`` (a margin for the estimate of ``|B^{-1}|_1``, which
  Higham's estimator can underestimate);
* quick reject: the distance of c_new from the span of the other basis columns, ``|d_j| / |w|_2``
  with ``w = B^{-T} e_j``, is at most ``RANK_RTOL``: then ``s_min(B_new) <= RANK_RTOL <= RANK_RTOL
  s_max``, singular under the package's rule;
* otherwise (undecided): B_new is factorised afresh by SuperLU and accepted when its 1-norm
  condition estimate is below ``1 / RANK_RTOL`` -- the rule by which
  :class:`~isostatic.mechanics.solvers.ForceSolver` accepts a direct factorisation -- and that
  factorisation becomes the current one.

In a wide M, a move of a non-basis column keeps B and hence full row rank (``s_min(M) >=
s_min(B)``). When a basis column leaves and c_new fails the quick test, the non-basis column k
with the largest ``|w^T c_k|`` (c_new included) enters instead; M_new has full row rank iff some
such column has ``w^T c_k != 0``, so this exchange is exact up to conditioning (a move is rejected
when the best single exchange gives ``kappa >= 1e10``, which is conservative). The factorisation
is renewed every ``refactor_every`` accepted basis changes, and an undecided test installs the
fresh factorisation it made, which also resets the (additive, hence growing) inverse-norm bound.
Before any linear algebra, a move that would leave a free bead with fewer than two active contact
ends is rejected: its two rows of M would have rank at most one (exactly singular).

Why one long module: the swap moves, the distance to the target and the updated factorisation that
tests each move for singularity are one algorithm; the factorisation update is private to it.
"""

from __future__ import annotations

import collections
import dataclasses
import math
import numbers
import time
from collections.abc import Iterable
from typing import Any

import numpy as np
import scipy.linalg
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.spatial import cKDTree

from isostatic.errors import InvalidArgumentError
from isostatic.mechanics.matrices import bead_rows
from isostatic.mechanics.rank import RANK_RTOL
from isostatic.mechanics.solvers import _onenorm_condition
from isostatic.network import ContactNetwork, minimum_image
from isostatic.observables.angles import AngleDistribution
from isostatic.seeding import as_generator

__all__ = [
    "DEFAULT_NEIGHBOUR_FACTOR",
    "KAPPA_LIMIT",
    "QUICK_ACCEPT",
    "SwapRecord",
    "angle_distance",
    "flat_target",
    "folded_density",
    "neighbour_pairs",
    "swap_contacts",
]


#: Condition bound (1-norm) of an accepted basis: the package's rank rule, 1 / RANK_RTOL.
KAPPA_LIMIT = 1.0 / RANK_RTOL

#: A move whose condition bound stays below this is accepted without a fresh factorisation.
QUICK_ACCEPT = 1e9

#: Default candidate rule: pairs closer than 1.4 (r_i + r_j) (the hyperstatic packs' factor).
DEFAULT_NEIGHBOUR_FACTOR = 1.4


# ---------------------------------------------------------------------------- targets
def _check_bins(bins: Any) -> int:
    if isinstance(bins, bool) or not isinstance(bins, numbers.Integral) or bins < 1:
        raise InvalidArgumentError(f"bins must be an integer >= 1; got bins={bins!r}")
    return int(bins)


def flat_target(bins: int = 45) -> np.ndarray:
    """The flat density on [0, pi/2]: ``2 / pi`` per radian in each of ``bins`` bins, shape (B,)."""
    return np.full(_check_bins(bins), 2.0 / np.pi)


def _counted(network: ContactNetwork) -> np.ndarray:
    """Contacts that enter P(theta): those touching no fixed bead (as in observables.angles)."""
    return ~network.fixed[network.contacts].any(axis=1)


def _folded(network: ContactNetwork) -> np.ndarray:
    n = network.contact_normals()
    return np.arctan2(np.abs(n[:, 0]), np.abs(n[:, 1]))


def _bin_of(theta: np.ndarray, bins: int) -> np.ndarray:
    return np.clip((theta * (2.0 * bins / np.pi)).astype(np.int64), 0, bins - 1)


def folded_density(
    networks: ContactNetwork | Iterable[ContactNetwork], bins: int = 45
) -> AngleDistribution:
    """Density per radian of the folded contact angles on [0, pi/2], pooled over packs.

    Counted contacts are those touching no fixed bead. This is the distribution
    :func:`swap_contacts` compares with its target; ``2 P(theta)`` of
    :func:`~isostatic.observables.angles.angle_distribution` on the same half range.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    bins : int
        Equal bins on [0, pi/2] (45 gives 2-degree bins).

    Returns
    -------
    AngleDistribution
        ``density`` (B,) per radian, integrating to 1; ``edges`` (B+1,) radians.
    """
    bins = _check_bins(bins)
    packs = [networks] if isinstance(networks, ContactNetwork) else list(networks)
    if not packs:
        raise InvalidArgumentError("networks must hold at least one ContactNetwork; got none")
    counts = np.zeros(bins)
    for net in packs:
        theta = _folded(net)[_counted(net)]
        counts += np.bincount(_bin_of(theta, bins), minlength=bins)
    if counts.sum() == 0:
        raise InvalidArgumentError("networks have no contact between free beads to count")
    h = 0.5 * np.pi / bins
    return AngleDistribution(counts / (counts.sum() * h), np.linspace(0.0, 0.5 * np.pi, bins + 1))


def _normalised_target(target: Any) -> np.ndarray:
    if isinstance(target, AngleDistribution):
        target = target.density
    t = np.asarray(target, dtype=np.float64)
    if t.ndim != 1 or t.size < 1:
        raise InvalidArgumentError(
            f"target must be a 1-d density on equal bins of [0, pi/2]; got {t.shape}"
        )
    if not np.all(np.isfinite(t)) or np.any(t < 0) or t.sum() <= 0:
        raise InvalidArgumentError("target must be finite, non-negative and not all zero")
    h = 0.5 * np.pi / t.size
    return t / (t.sum() * h)


def angle_distance(network: ContactNetwork, target: np.ndarray | AngleDistribution) -> float:
    """L2 distance ``sqrt(h sum (p_b - t_b)^2)`` between a pack's folded density and ``target``.

    ``target`` (B,) is normalised to unit integral on [0, pi/2] (module docstring); rad^(-1/2).
    """
    t = _normalised_target(target)
    p = folded_density(network, t.size).density
    return float(math.sqrt(0.5 * np.pi / t.size * np.sum((p - t) ** 2)))


# ---------------------------------------------------------------------------- neighbours
def neighbour_pairs(
    network: ContactNetwork, factor: float = DEFAULT_NEIGHBOUR_FACTOR
) -> np.ndarray:
    """Pairs (i < j) whose centre distance (minimum image) is below ``factor * (r_i + r_j)``.

    Parameters
    ----------
    network : ContactNetwork
    factor : float
        >= 1 (dimensionless).

    Returns
    -------
    ndarray, shape (K, 2), int64
        Sorted by (i, j); contacts included.
    """
    factor = float(factor)
    if not (math.isfinite(factor) and factor >= 1.0):
        raise InvalidArgumentError(f"neighbours factor must be finite and >= 1; got {factor!r}")
    pos = np.array(network.positions, copy=True)
    r = network.radii
    reach = factor * 2.0 * float(r.max())
    boxsize = np.empty(2)
    for axis in (0, 1):
        if network.periodic[axis]:
            boxsize[axis] = network.box[axis]
            pos[:, axis] = np.mod(pos[:, axis], boxsize[axis])
        else:
            # A box wider than twice the extent: the tree then never wraps this axis.
            boxsize[axis] = 2.0 * (np.ptp(pos[:, axis]) + 4.0 * reach + 1.0)
            pos[:, axis] = pos[:, axis] - pos[:, axis].min() + reach
    pairs = cKDTree(pos, boxsize=boxsize).query_pairs(reach, output_type="ndarray")
    if pairs.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    pairs = np.sort(pairs, axis=1).astype(np.int64)
    d = minimum_image(
        network.positions[pairs[:, 1]] - network.positions[pairs[:, 0]], network.box,
        network.periodic,
    )  # fmt: skip
    keep = np.hypot(d[:, 0], d[:, 1]) < factor * (r[pairs[:, 0]] + r[pairs[:, 1]])
    pairs = pairs[keep]
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


# ---------------------------------------------------------------------------- record
@dataclasses.dataclass(frozen=True, eq=False)
class SwapRecord:
    """What a :func:`swap_contacts` run did.

    Attributes
    ----------
    attempts, acceptances : int
        Attempted and accepted moves.
    distance : ndarray, shape (A + 1,)
        Distance to the target (rad^-1/2) before the first and after every accepted move;
        non-increasing.
    accepted_at : ndarray, shape (A,), int64
        Attempt number (1-based) of every accepted move.
    moves : ndarray, shape (A, 5), int64
        ``(contact index, old i, old j, new i, new j)`` of every accepted move: the new contact
        takes the removed one's index (column) in the contact list.
    final_acceptance_rate : float
        Accepted fraction of the last ``window`` attempts (of all attempts if fewer).
    stop_reason : str
        ``"rate"`` (the stop rule), ``"max_attempts"``, ``"target_reached"`` (distance at
        round-off level, 1e-12 of the target's norm) or
        ``"no_moves"`` (no swappable contact or no free candidate pair).
    rejected_distance, rejected_singular : int
        Attempts rejected by the distance test and by the singularity test.
    fallback_checks, refactorisations, exchanges : int
        Undecided singularity tests settled by a fresh factorisation; factorisations of the
        basis (the initial one included); wide-M moves in which another column entered the basis.
    window : int
    stop_rate : float
    edges : ndarray (B + 1,)
        Bin edges on [0, pi/2] (radians).
    target, initial_density, final_density : ndarray (B,)
        Densities per radian (the target normalised).
    n_swappable, n_candidates : int
        Swappable contacts and size of the candidate pool (pairs, swappable contacts included).
    neighbour_rule : str
    seconds : float
        Wall time of the run (s).
    """

    attempts: int
    acceptances: int
    distance: np.ndarray
    accepted_at: np.ndarray
    moves: np.ndarray
    final_acceptance_rate: float
    stop_reason: str
    rejected_distance: int
    rejected_singular: int
    fallback_checks: int
    refactorisations: int
    exchanges: int
    window: int
    stop_rate: float
    edges: np.ndarray
    target: np.ndarray
    initial_density: np.ndarray
    final_density: np.ndarray
    n_swappable: int
    n_candidates: int
    neighbour_rule: str
    seconds: float

    @property
    def initial_distance(self) -> float:
        return float(self.distance[0])

    @property
    def final_distance(self) -> float:
        return float(self.distance[-1])

    def acceptance_curve(self, window: int | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Accepted fraction per block of ``window`` attempts (default the run's window).

        Returns ``(attempt at the block's end (k,), rate (k,))``; the last block may be short.
        """
        w = int(window or self.window)
        if w < 1:
            raise InvalidArgumentError(f"window must be >= 1; got {window!r}")
        if self.attempts == 0:
            return np.zeros(0, np.int64), np.zeros(0)
        ends = np.arange(w, self.attempts + w, w)
        ends[-1] = min(ends[-1], self.attempts)
        counts = np.searchsorted(self.accepted_at, ends, side="right")
        per_block = np.diff(np.concatenate([[0], counts]))
        sizes = np.diff(np.concatenate([[0], ends]))
        return ends, per_block / sizes

    def summary(self) -> dict[str, Any]:
        """JSON-friendly scalars of the run."""
        return {
            "attempts": self.attempts,
            "acceptances": self.acceptances,
            "initial_distance": self.initial_distance,
            "final_distance": self.final_distance,
            "final_acceptance_rate": self.final_acceptance_rate,
            "stop_reason": self.stop_reason,
            "rejected_distance": self.rejected_distance,
            "rejected_singular": self.rejected_singular,
            "fallback_checks": self.fallback_checks,
            "refactorisations": self.refactorisations,
            "exchanges": self.exchanges,
            "window": self.window,
            "stop_rate": self.stop_rate,
            "n_swappable": self.n_swappable,
            "n_candidates": self.n_candidates,
            "neighbour_rule": self.neighbour_rule,
            "seconds": self.seconds,
        }


# ---------------------------------------------------------------------------- basis
class _Basis:
    """A square basis of the columns of M in product form (module docstring)."""

    def __init__(self, rows4: np.ndarray, vals4: np.ndarray, m: int, cols: np.ndarray,
                 refactor_every: int):  # fmt: skip
        self.rows4, self.vals4, self.m = rows4, vals4, m
        self.cols = np.array(cols, dtype=np.int64)
        self.slot = np.full(rows4.shape[0], -1, dtype=np.int64)
        self.slot[self.cols] = np.arange(m)
        self.wide = rows4.shape[0] > m
        self.refactor_every = int(refactor_every)
        self.refactorisations = 0
        lu, kappa, inv = self._factor_matrix(
            self._matrix(self.rows4[self.cols], self.vals4[self.cols])
        )
        if lu is None or kappa >= KAPPA_LIMIT:
            raise InvalidArgumentError(
                f"network: the contact matrix ({m} x {rows4.shape[0]}) is singular or too "
                f"ill-conditioned (1-norm condition estimate {kappa:.3g} >= {KAPPA_LIMIT:.0e}); "
                "swap_contacts needs M of full row rank (e.g. a floor cut needs a hard ceiling)"
            )
        self._install(lu, inv)

    # -- factorisation
    def _matrix(self, rows: np.ndarray, vals: np.ndarray) -> sp.csc_matrix:
        keep = rows >= 0
        cols = np.broadcast_to(np.arange(rows.shape[0])[:, None], rows.shape)
        b = sp.csc_matrix((vals[keep], (rows[keep], cols[keep])), shape=(self.m, rows.shape[0]))
        b.sum_duplicates()
        return b

    def _factor_matrix(self, b: sp.csc_matrix):
        """(SuperLU or None, 1-norm condition estimate, |B^-1|_1 estimate)."""
        self.refactorisations += 1
        try:
            lu = spla.splu(b)
        except RuntimeError:  # SuperLU: "Factor is exactly singular"
            return None, math.inf, math.inf
        piv = np.abs(lu.U.diagonal())
        if piv.size and (not np.all(np.isfinite(piv)) or piv.min() == 0.0):
            return None, math.inf, math.inf
        kappa = _onenorm_condition(b, lu.solve)
        a_norm = float(abs(b).sum(axis=0).max()) if b.nnz else 0.0
        return lu, kappa, (kappa / a_norm if a_norm > 0 else math.inf)

    def _install(self, lu, inv_norm: float) -> None:
        self.lu = lu
        self.etas: list[tuple[int, np.ndarray]] = []
        self.inv_bound = float(inv_norm)
        self.a_norm = float(np.abs(self.vals4[self.cols]).sum(axis=1).max())

    def refactor(self) -> None:
        lu, kappa, inv = self._factor_matrix(
            self._matrix(self.rows4[self.cols], self.vals4[self.cols])
        )
        if lu is None or kappa >= KAPPA_LIMIT:  # accepted moves never get here; a safeguard
            raise InvalidArgumentError(
                f"basis lost full rank on refactorisation (condition {kappa:.3g})"
            )
        self._install(lu, inv)

    # -- solves with the product form
    def solve(self, x: np.ndarray) -> np.ndarray:
        y = self.lu.solve(x)
        for j, d in self.etas:
            yj = y[j] / d[j]
            y -= d * yj
            y[j] = yj
        return y

    def solve_t(self, x: np.ndarray) -> np.ndarray:
        y = np.array(x, dtype=np.float64)
        for j, d in reversed(self.etas):
            y[j] = (y[j] - (d @ y - d[j] * y[j])) / d[j]
        return self.lu.solve(y, trans="T")

    def dense_column(self, rows: np.ndarray, vals: np.ndarray) -> np.ndarray:
        c = np.zeros(self.m)
        keep = rows >= 0
        np.add.at(c, rows[keep], vals[keep])
        return c

    # -- the test
    def try_replace(self, k: int, rows: np.ndarray, vals: np.ndarray) -> tuple[bool, str]:
        """Can contact column k take the column (rows, vals)? Updates the basis when it can.

        Returns (accepted, how) with how in {"nonbasic", "quick", "exchange", "fallback",
        "singular"}. The caller writes rows4[k], vals4[k] after an accepted move.
        """
        s = int(self.slot[k])
        if s < 0:  # wide M, column outside the basis: B is untouched
            return True, "nonbasic"
        c = self.dense_column(rows, vals)
        a_norm = max(self.a_norm, float(np.abs(vals).sum()))
        d = self.solve(c)
        # Row s of B^-1: the normal of span(B without column s), scaled so that w . b_s = 1.
        w = self.solve_t(np.eye(1, self.m, s).ravel())
        w_norm = float(np.linalg.norm(w))
        w_inf = float(np.abs(w).max())
        ok, inv_new = self._quick(d, s, a_norm, w_inf)
        if ok:
            self._accept_eta(s, d, inv_new, a_norm)
            return True, "quick"
        entering, d_enter = None, d
        if self.wide:
            # Best exchange: the non-basis column (or c_new) farthest from span(B \ {s}).
            nonbasic = np.flatnonzero(self.slot < 0)
            nonbasic = nonbasic[nonbasic != k]
            r = self.rows4[nonbasic]
            v = self.vals4[nonbasic]
            wr = np.where(r >= 0, w[np.maximum(r, 0)], 0.0)
            score = np.abs((wr * v).sum(axis=1)) / np.maximum(np.abs(v).sum(axis=1), 1e-300)
            best = int(np.argmax(score)) if score.size else -1
            own = abs(d[s]) / max(float(np.abs(vals).sum()), 1e-300)
            if best >= 0 and score[best] > own:
                entering = int(nonbasic[best])
                c_enter = self.dense_column(self.rows4[entering], self.vals4[entering])
                d_enter = self.solve(c_enter)
                a_enter = max(self.a_norm, float(np.abs(self.vals4[entering]).sum()))
                ok, inv_new = self._quick(d_enter, s, a_enter, w_inf)
                if ok:
                    self._exchange(s, k, entering)
                    self._accept_eta(s, d_enter, inv_new, a_enter)
                    return True, "exchange"
        if abs(d_enter[s]) <= RANK_RTOL * w_norm:
            return False, "singular"
        # Undecided: factorise the new basis afresh; that factorisation becomes the current one.
        r_new = self.rows4[self.cols].copy()
        v_new = self.vals4[self.cols].copy()
        if entering is None:
            r_new[s], v_new[s] = rows, vals
        else:
            r_new[s], v_new[s] = self.rows4[entering], self.vals4[entering]
        lu, kappa, inv = self._factor_matrix(self._matrix(r_new, v_new))
        if lu is None or kappa >= KAPPA_LIMIT:
            return False, "singular"
        if entering is not None:
            self._exchange(s, k, entering)
        self.lu, self.etas, self.inv_bound = lu, [], float(inv)
        self.a_norm = float(np.abs(v_new).sum(axis=1).max())
        return True, "fallback"

    def _quick(self, d: np.ndarray, s: int, a_norm: float, w_inf: float) -> tuple[bool, float]:
        """(quick accept?, bound on |B_new^-1|_1).

        ``B_new^-1 = B^-1 - (d - e_s) w^T / d_s`` (Sherman-Morrison), so
        ``|B_new^-1|_1 <= |B^-1|_1 + |d - e_s|_1 |w|_inf / |d_s|``.
        """
        ds = float(d[s])
        if not (ds != 0.0 and math.isfinite(ds)):
            return False, math.inf
        excess = float(np.abs(d).sum()) - abs(ds) + abs(ds - 1.0)
        inv_new = self.inv_bound + excess * w_inf / abs(ds)
        return a_norm * inv_new < QUICK_ACCEPT, inv_new

    def _exchange(self, s: int, leaving_contact: int, entering: int) -> None:
        self.slot[leaving_contact] = -1
        self.slot[entering] = s
        self.cols[s] = entering

    def _accept_eta(self, s: int, d: np.ndarray, inv_new: float, a_norm: float) -> None:
        self.etas.append((s, d))
        self.inv_bound = inv_new
        self.a_norm = a_norm

    def after_accept(self) -> None:
        """Renew the factorisation when the product form has grown long."""
        if len(self.etas) >= self.refactor_every:
            self.refactor()


# ---------------------------------------------------------------------------- the run
def _interior_beads(network: ContactNetwork) -> np.ndarray:
    interior = ~network.fixed.copy()
    boundary = network.info.get("boundary_beads")
    if boundary is not None:
        interior[np.asarray(boundary, dtype=np.int64)] = False
    cut = ~network.end_active
    interior[network.contacts[cut[:, 0], 0]] = False
    interior[network.contacts[cut[:, 1], 1]] = False
    return interior


def _initial_basis(
    network: ContactNetwork, rows4: np.ndarray, vals4: np.ndarray, m: int
) -> np.ndarray:
    n = rows4.shape[0]
    if m > n:
        raise InvalidArgumentError(
            f"network: M is {m} x {n} (more force-balance equations than contacts), so it cannot "
            "have full row rank; swap_contacts needs an isostatic or hyperstatic network"
        )
    if m == n:
        return np.arange(n)
    # Wide M. A network made by adding contacts to an isostatic one (hyperstatic packs) keeps
    # its original contacts first: try them as the basis before any dense work.
    keep = rows4 >= 0
    first = keep[:m]
    b = sp.csc_matrix(
        (
            vals4[:m][first],
            (rows4[:m][first], np.broadcast_to(np.arange(m)[:, None], (m, 4))[first]),
        ),
        shape=(m, m),
    )
    try:
        lu = spla.splu(b)
        piv = np.abs(lu.U.diagonal())
        if np.all(np.isfinite(piv)) and piv.min() > 0.0:
            if _onenorm_condition(b, lu.solve) < QUICK_ACCEPT:
                return np.arange(m)
    except RuntimeError:  # exactly singular: choose another basis
        pass
    # Otherwise m independent columns by dense LU with partial pivoting of M^T (n x m): the
    # pivot rows of M^T are the basis columns (dense, once per run).
    cols = np.broadcast_to(np.arange(n)[:, None], rows4.shape)
    dense_t = np.zeros((n, m))
    np.add.at(dense_t, (cols[keep], rows4[keep]), vals4[keep])
    perm, _, _ = scipy.linalg.lu(dense_t, p_indices=True)
    # dense_t = L[perm] @ U: row i of M^T is a pivot row when perm[i] < m.
    return np.sort(np.flatnonzero(perm < m))


def _check_positive_int(name: str, value: Any, minimum: int = 1) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral) or value < minimum:
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}; got {name}={value!r}")
    return int(value)


def _candidate_pool(network: ContactNetwork, neighbours, interior, contacts, swappable):
    """Candidate pairs: neighbour pairs of interior beads plus the swappable contacts.

    Returns
    -------
    pool : ndarray (Q, 2) int64
        Sorted pairs (i < j), unique, ordered by ``i * N + j``.
    rule : str
        The candidate rule, in words.
    cand_of_contact : ndarray (n,) int64
        Pool row of each swappable contact, -1 for the others.
    in_contact : ndarray (Q,) bool
    """
    n_beads = network.n_beads
    if isinstance(neighbours, numbers.Real) and not isinstance(neighbours, bool):
        pairs = neighbour_pairs(network, float(neighbours))
        rule = f"centre distance < {float(neighbours):g} (r_i + r_j), minimum image"
    else:
        pairs = np.asarray(neighbours)
        if pairs.ndim != 2 or pairs.shape[1] != 2 or not np.issubdtype(pairs.dtype, np.integer):
            raise InvalidArgumentError(
                f"neighbours must be a factor or an int array (K, 2); got {pairs.shape}"
            )
        if pairs.size and (pairs.min() < 0 or pairs.max() >= n_beads):
            raise InvalidArgumentError(f"neighbours holds bead indices outside 0..{n_beads - 1}")
        if np.any(pairs[:, 0] == pairs[:, 1]):
            raise InvalidArgumentError("neighbours holds a self-pair (i, i)")
        pairs = np.sort(pairs.astype(np.int64), axis=1)
        rule = f"{pairs.shape[0]} explicit pairs"
    pairs = pairs[interior[pairs].all(axis=1)] if pairs.size else pairs.reshape(0, 2)
    own = np.sort(contacts[swappable], axis=1)
    pool = np.unique(np.vstack([own, pairs]), axis=0) if (own.size or pairs.size) else own
    key_pool = pool[:, 0] * n_beads + pool[:, 1]
    cand_of_contact = np.full(contacts.shape[0], -1, dtype=np.int64)
    cand_of_contact[swappable] = np.searchsorted(key_pool, own[:, 0] * n_beads + own[:, 1])
    in_contact = np.zeros(pool.shape[0], dtype=bool)
    in_contact[cand_of_contact[swappable]] = True
    return pool, rule, cand_of_contact, in_contact


def _candidate_columns(network: ContactNetwork, pool: np.ndarray, n_bins: int):
    """Geometry of every candidate: its angle bin and M column pattern (normal i -> j).

    Returns ``(cand_bin (Q,), cand_rows (Q, 4), cand_vals (Q, 4))``.
    """
    d = minimum_image(network.positions[pool[:, 1]] - network.positions[pool[:, 0]],
                      network.box, network.periodic)  # fmt: skip
    length = np.hypot(d[:, 0], d[:, 1])
    if np.any(length <= 1e-12):
        bad = pool[int(np.argmin(length))].tolist()
        raise InvalidArgumentError(f"neighbours: pair {bad} has coincident bead centres")
    normal = d / length[:, None]
    cand_bin = _bin_of(np.arctan2(np.abs(normal[:, 0]), np.abs(normal[:, 1])), n_bins)
    rows_of = bead_rows(network)
    cand_rows = np.column_stack([rows_of[pool[:, 0]], rows_of[pool[:, 0]] + 1,
                                 rows_of[pool[:, 1]], rows_of[pool[:, 1]] + 1])  # fmt: skip
    cand_vals = np.column_stack([normal, -normal])
    return cand_bin, cand_rows, cand_vals


def _contact_columns(network: ContactNetwork, contacts: np.ndarray):
    """Columns of M as (rows, values), four entries per contact (-1 / 0 where an end is absent).

    Returns ``(rows4 (n, 4), vals4 (n, 4), m, deg (N,))``: ``m`` the row count of M, ``deg`` the
    active contact ends per bead (rows of M that a column touches).
    """
    rows_of = bead_rows(network)
    normals = network.contact_normals()
    rows4 = np.full((contacts.shape[0], 4), -1, dtype=np.int64)
    vals4 = np.zeros((contacts.shape[0], 4))
    for end, sign in ((0, 1.0), (1, -1.0)):
        r = rows_of[contacts[:, end]]
        act = (r >= 0) & network.end_active[:, end]
        for axis in (0, 1):
            rows4[act, 2 * end + axis] = r[act] + axis
            vals4[act, 2 * end + axis] = sign * normals[act, axis]
    m = 2 * int(np.count_nonzero(rows_of >= 0))
    deg = np.zeros(network.n_beads, dtype=np.int64)
    for end in (0, 1):
        act = network.end_active[:, end] & (rows_of[contacts[:, end]] >= 0)
        np.add.at(deg, contacts[act, end], 1)
    return rows4, vals4, m, deg


class _Swaps:
    """The mutable state of one :func:`swap_contacts` run and its move loop.

    Built from the pack's contacts (``contacts``, ``rows4``, ``vals4``, ``deg``: changed in
    place), the candidate pool and its columns, the current bin of every contact and the
    normalised ``target``; ``u`` is the density of one counted contact (per radian).
    """

    def __init__(self, contacts, swappable, pool, cand_of_contact, in_contact, columns,
                 candidates, bins_now, counts, target, u, h):  # fmt: skip
        self.contacts, self.swappable, self.pool = contacts, swappable, pool
        self.cand_of_contact = cand_of_contact
        self.rows4, self.vals4, self.m, self.deg = columns
        self.cand_bin, self.cand_rows, self.cand_vals = candidates
        self.bins_now, self.t, self.u, self.h = bins_now, target, u, h
        self.idle = np.flatnonzero(~in_contact)
        self.idle_pos = np.full(pool.shape[0], -1, dtype=np.int64)
        self.idle_pos[self.idle] = np.arange(self.idle.size)
        self.distances = [self.distance_of(counts)]
        self.accepted_at: list[int] = []
        self.moves: list[tuple[int, int, int, int, int]] = []
        self.rejected_distance = self.rejected_singular = self.fallbacks = self.exchanges = 0
        self.attempts = 0
        self.recent: collections.deque[int] = collections.deque()
        self.cl = counts.tolist()

    def distance_of(self, c: np.ndarray) -> float:
        return float(math.sqrt(self.h * np.sum((c * self.u - self.t) ** 2)))

    def run(self, basis, rng, *, max_attempts, stop_rate, window, reached) -> str:
        """Attempt moves until a stop rule holds; returns the stop reason."""
        contacts, pool, deg, swappable, idle = (
            self.contacts,
            self.pool,
            self.deg,
            self.swappable,
            self.idle,
        )
        n_swap, n_idle, u = int(swappable.size), int(idle.size), self.u
        tl = self.t.tolist()
        cl = self.cl  # Python lists: the O(1) distance test is the hot loop
        bin_c = self.bins_now.tolist()
        cbin = self.cand_bin.tolist()
        block = 4096
        draws = rng.random((block, 2))
        k_draw = 0
        threshold = stop_rate * window
        recent = self.recent
        # Local counters: attribute updates would slow the hot loop; stored back at the end.
        attempts, rejected_distance, rejected_singular = self.attempts, 0, 0
        reason = "max_attempts"
        while attempts < max_attempts:
            if k_draw == block:
                draws = rng.random((block, 2))
                k_draw = 0
            ra, rb = draws[k_draw]
            k_draw += 1
            attempts += 1
            k = int(swappable[int(ra * n_swap)])
            q = int(idle[int(rb * n_idle)])
            ba, bb = bin_c[k], cbin[q]
            if ba == bb or u * (cl[bb] - cl[ba] + 1) >= tl[bb] - tl[ba]:
                rejected_distance += 1
                continue_rank = False
            else:
                continue_rank = True
                a0, a1 = contacts[k]
                p0, p1 = pool[q]
                for bead in (a0, a1):
                    if deg[bead] - 1 + (bead == p0) + (bead == p1) < 2:
                        continue_rank = False
                if not continue_rank:
                    rejected_singular += 1
            if continue_rank:
                ok, how = basis.try_replace(k, self.cand_rows[q], self.cand_vals[q])
                if not ok:
                    rejected_singular += 1
                else:
                    self._accept(basis, k, q, how, ba, bb, bin_c, attempts)
                    if self.distances[-1] <= reached:
                        reason = "target_reached"
                        break
            while recent and recent[0] <= attempts - window:
                recent.popleft()
            if attempts >= window and len(recent) < threshold:
                reason = "rate"
                break
        self.attempts = attempts
        self.rejected_distance += rejected_distance
        self.rejected_singular += rejected_singular
        return reason

    def _accept(self, basis, k: int, q: int, how: str, ba: int, bb: int, bin_c: list,
                attempts: int) -> None:  # fmt: skip
        """Swap contact ``k`` for candidate ``q`` (the basis has already been updated)."""
        contacts, pool, deg, cl = self.contacts, self.pool, self.deg, self.cl
        self.fallbacks += how == "fallback"
        self.exchanges += how == "exchange"
        old = self.cand_of_contact[k]
        self.moves.append((k, int(contacts[k, 0]), int(contacts[k, 1]),
                           int(pool[q, 0]), int(pool[q, 1])))  # fmt: skip
        deg[contacts[k]] -= 1
        contacts[k] = pool[q]
        deg[contacts[k]] += 1
        self.rows4[k], self.vals4[k] = self.cand_rows[q], self.cand_vals[q]
        cl[ba] -= 1
        cl[bb] += 1
        bin_c[k] = bb
        # The removed pair becomes idle in q's place.
        pos = int(self.idle_pos[q])
        self.idle[pos] = old
        self.idle_pos[old], self.idle_pos[q] = pos, -1
        self.cand_of_contact[k] = q
        if how != "nonbasic":
            basis.after_accept()
        self.accepted_at.append(attempts)
        self.recent.append(attempts)
        self.distances.append(self.distance_of(np.asarray(cl, dtype=np.float64)))


def swap_contacts(
    network: ContactNetwork,
    target: np.ndarray | AngleDistribution,
    *,
    seed: int | np.random.SeedSequence | np.random.Generator,
    neighbours: float | np.ndarray = DEFAULT_NEIGHBOUR_FACTOR,
    max_attempts: int = 1_000_000,
    stop_rate: float = 0.01,
    window: int = 1000,
    refactor_every: int = 64,
) -> tuple[ContactNetwork, SwapRecord]:
    """Move a pack's contact-angle distribution towards ``target`` by contact swaps.

    Parameters
    ----------
    network : ContactNetwork
        M must have full row rank (square and invertible for an isostatic pack on a floor; wide
        for hard ceilings or hyperstatic packs) with 1-norm condition below 1e10.
    target : ndarray (B,) or AngleDistribution
        Density on B equal bins of [0, pi/2] (folded angles, per radian; normalised here):
        :func:`flat_target`, another pack's :func:`folded_density`, or a user histogram.
    seed : int, SeedSequence or Generator
        Source of every random draw (contact to remove, pair to add).
    neighbours : float or ndarray (K, 2)
        Candidate rule: distance factor (module docstring) or explicit pairs of bead indices.
    max_attempts : int
        Hard cap on attempted moves.
    stop_rate : float
        Stop when fewer than ``stop_rate * window`` of the last ``window`` attempts were
        accepted (checked once ``window`` attempts have been made); in (0, 1].
    window : int
        Attempts over which the acceptance rate is measured.
    refactor_every : int
        Accepted basis changes between fresh factorisations of the basis.

    Returns
    -------
    (ContactNetwork, SwapRecord)
        The new network (same beads, boundary flags and contact count; swapped contacts keep
        their index; ``info["contact_swaps"]`` holds the record's summary) and the record.

    Raises
    ------
    ValueError
        For a bad argument, or an M without full row rank (the message names it).
    """
    start = time.perf_counter()
    if not isinstance(network, ContactNetwork):
        raise InvalidArgumentError(
            f"network must be a ContactNetwork; got {type(network).__name__}"
        )
    t = _normalised_target(target)
    n_bins = t.size
    h = 0.5 * np.pi / n_bins
    max_attempts = _check_positive_int("max_attempts", max_attempts, 0)
    window = _check_positive_int("window", window)
    refactor_every = _check_positive_int("refactor_every", refactor_every)
    if not (isinstance(stop_rate, numbers.Real) and 0.0 < stop_rate <= 1.0):
        raise InvalidArgumentError(f"stop_rate must be in (0, 1]; got stop_rate={stop_rate!r}")
    rng = as_generator(seed)

    contacts = np.array(network.contacts, dtype=np.int64)
    interior = _interior_beads(network)
    swappable = np.flatnonzero(interior[contacts].all(axis=1))
    counted = _counted(network)
    pool, rule, cand_of_contact, in_contact = _candidate_pool(
        network, neighbours, interior, contacts, swappable
    )
    candidates = _candidate_columns(network, pool, n_bins)
    columns = _contact_columns(network, contacts)
    bins_now = _bin_of(_folded(network), n_bins)
    n_counted = int(np.count_nonzero(counted))
    counts = np.bincount(bins_now[counted], minlength=n_bins).astype(np.int64)
    initial_counts = counts.copy()
    u = 1.0 / (n_counted * h) if n_counted else math.inf
    # Below this the histogram equals the target up to round-off of the normalisation.
    reached = 1e-12 * float(math.sqrt(h * np.sum(t**2)))
    run = _Swaps(contacts, swappable, pool, cand_of_contact, in_contact, columns, candidates,
                 bins_now, counts, t, u, h)  # fmt: skip
    basis = None
    if swappable.size == 0 or run.idle.size == 0 or n_counted == 0:
        stop_reason = "no_moves"
    elif run.distances[0] <= reached:
        stop_reason = "target_reached"
    else:
        rows4, vals4, m, _ = columns
        basis = _Basis(rows4, vals4, m, _initial_basis(network, rows4, vals4, m), refactor_every)
        stop_reason = run.run(basis, rng, max_attempts=max_attempts, stop_rate=stop_rate,
                              window=window, reached=reached)  # fmt: skip
        counts = np.asarray(run.cl, dtype=np.int64)
    record = _swap_record(run, basis, stop_reason, window=window, stop_rate=stop_rate,
                          initial_counts=initial_counts, counts=counts, n_counted=n_counted,
                          rule=rule, start=start)  # fmt: skip
    info = dict(network.info)
    info["contact_swaps"] = {k: v for k, v in record.summary().items() if k != "seconds"}
    return network.replace(contacts=contacts, info=info), record


def _swap_record(run, basis, stop_reason, *, window, stop_rate, initial_counts, counts,
                 n_counted, rule, start) -> SwapRecord:  # fmt: skip
    """The :class:`SwapRecord` of a finished run."""
    attempts, recent, t, u = run.attempts, run.recent, run.t, run.u
    n_bins = t.size
    final_rate = len(recent) / min(window, attempts) if attempts else 0.0
    edges = np.linspace(0.0, 0.5 * np.pi, n_bins + 1)
    return SwapRecord(
        attempts=attempts,
        acceptances=len(run.accepted_at),
        distance=np.asarray(run.distances),
        accepted_at=np.asarray(run.accepted_at, dtype=np.int64),
        moves=np.asarray(run.moves, dtype=np.int64).reshape(-1, 5),
        final_acceptance_rate=float(final_rate),
        stop_reason=stop_reason,
        rejected_distance=run.rejected_distance,
        rejected_singular=run.rejected_singular,
        fallback_checks=run.fallbacks,
        refactorisations=basis.refactorisations if basis is not None else 0,
        exchanges=run.exchanges,
        window=window,
        stop_rate=float(stop_rate),
        edges=edges,
        target=t,
        initial_density=initial_counts * u if n_counted else np.zeros(n_bins),
        final_density=counts * u if n_counted else np.zeros(n_bins),
        n_swappable=int(run.swappable.size),
        n_candidates=int(run.pool.shape[0]),
        neighbour_rule=rule,
        seconds=time.perf_counter() - start,
    )
