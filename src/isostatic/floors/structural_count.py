"""The structural null-space count of a floor: a maximum matching of the pattern of M.

Why a matching counts floor null vectors
----------------------------------------
The rank of a matrix is at most its *structural rank*, the size of a maximum matching between
rows and columns of its sparsity pattern (König), so

    dim null M  >=  n - structural_rank(M)  =: structural deficiency,

with equality when the entries are independent. The entries of M are not (a contact's column
holds +n and -n), so a matching misses self-stresses that need the rigid-body count: a group
of b beads clear of the floor with more than 2b - 3 contacts among them (Laman) stresses
itself while the matching still saturates it. On typical floors the two counts agree: on 176
floors of jammed packs (N = 64-256: straight cuts at 8 heights and floors visited by annealing)
and on 300 floors visited by exact-energy runs at N = 64-1,024 the dense SVD's dim null M
equalled the structural deficiency every time (``benchmarks/bench_annealing.py --structural``).
The null vectors counted have singular values at round-off (<= 1e-16 s_max), the next ones
lie at >= 1e-6 s_max: the null space of a floor is combinatorial, mostly a set of contacts near
the floor with more members than the force-balance equations they enter (Hall's condition
fails), with the matching floppy modes just below the path (the free top seen through the
periodic y axis). But a search for structural zeros finds the exceptions: in the default
sweep's annealing 34 of 46 structural zeros met at N = 512 had a null vector by the rank rule
(none of 747 at N = 64-256), and 16 of 40 at N = 1,024 in ``bench_annealing.py
--structural``. So by default (``verify_zeros=True``) every floor with structural deficiency 0
is counted again by :func:`verify_zero_floor` and its exact dimension is returned (cached per
floor): a zero from this counter is a zero by the package's rank rule.

The count needs no tolerance, and it is cheap: the pattern of M is that of the uncut network
minus the entries of the cut ends (:func:`isostatic.floors.paths.floor_cut_ends`), built with
a few array operations, and SciPy's Hopcroft-Karp matching runs on a fixed random row and
column permutation (on the natural bead order it is pathologically slow,
:func:`isostatic.mechanics.solvers.structural_rank`). 1.3-3.6 ms per floor at N = 1,024
(three measurements on a shared machine), against 15-25 ms for the exact reduced count of
:mod:`isostatic.floors.null_count` once its band is built, 34-37 ms with the band builds
(benchmarks/README.md).

A verified zero floor can still be close to singular: the zero floors found at N = 1,024 have
smallest singular values from 4e-5 down to 2e-10 s_max, the last inside the rank rule's
ambiguity band (:mod:`isostatic.mechanics.rank`); such a floor counts as 0 here (the rule
finds no null vector) and as ambiguous in the verdict (``n_ambiguous``), where the exact
count of :mod:`isostatic.floors.null_count` counts it at its upper value 1.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import maximum_bipartite_matching

from isostatic.floors.paths import _check_base, floor_cut_ends, floor_from_path, floor_key
from isostatic.mechanics.rank import GAP_FACTOR, RANK_RTOL, rank_analysis
from isostatic.network import ContactNetwork

__all__ = ["StructuralFloorCounter", "ZeroFloorCheck", "verify_zero_floor"]


class StructuralFloorCounter:
    """Structural deficiency of M for floor paths of one periodic pack (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y, no cut ends, no fixed beads (as :func:`floor_from_path` needs).
    seed : int
        Seed of the fixed row and column permutation (the count does not depend on it).
    verify_zeros : bool
        Count a floor of structural deficiency 0 again by :func:`verify_zero_floor` and return
        its exact dim null M (default; module docstring). False: return the structural
        deficiency alone (a lower bound).

    Attributes
    ----------
    n_counts : int
        Floors counted so far.
    n_full : int
        Structural zeros verified by a full rank analysis (distinct floors).
    n_nongeneric : int
        Of those, floors with null vectors by the rank rule (the matching missed them).
    n_ambiguous : int
        Verified zeros whose smallest singular value lies in the rule's ambiguity band.

    Notes
    -----
    Offers the counting interface :func:`isostatic.floors.annealing.anneal_floor` uses
    (``count``, ``n_reduced``, ``n_full``, ``n_ambiguous``, ``n_built``); ``n_reduced`` and
    ``n_built`` are 0 (no reduced SVD, no band).
    """

    n_reduced = 0
    n_built = 0

    def __init__(
        self, network: ContactNetwork, *, seed: int = 0, verify_zeros: bool = True
    ) -> None:
        _check_base(network)
        self.network = network
        n, n_beads = network.n_contacts, network.n_beads
        rng = np.random.Generator(np.random.PCG64(seed))
        row_perm = rng.permutation(2 * n_beads)
        col_perm = rng.permutation(n)
        # A contact's 4 entries in the uncut M: (end 0, x), (end 0, y), (end 1, x), (end 1, y).
        contact = np.repeat(np.arange(n, dtype=np.int64), 4)
        end = np.tile(np.array([0, 0, 1, 1], dtype=np.int64), n)
        axis = np.tile(np.array([0, 1, 0, 1], dtype=np.int64), n)
        bead = network.contacts[contact, end]
        self._rows = row_perm[2 * bead + axis]
        self._cols = col_perm[contact]
        self._end_key = 2 * contact + end
        self._shape = (2 * n_beads, n)
        self.n_counts = 0
        self.verify_zeros = bool(verify_zeros)
        self._verified: dict[tuple, ZeroFloorCheck] = {}
        self.n_nongeneric = 0

    @property
    def n_full(self) -> int:
        return len(self._verified)

    @property
    def n_ambiguous(self) -> int:
        return sum(c.verdict == "ambiguous" for c in self._verified.values())

    def count(self, path: Sequence[int]) -> int:
        """dim null M of the floor of ``path``: the structural deficiency (a lower bound), and
        for a structural zero with ``verify_zeros`` the rank rule's exact count."""
        deficiency = self.structural_deficiency(path)
        if deficiency > 0 or not self.verify_zeros:
            return deficiency
        key = floor_key(self.network, path)
        check = self._verified.get(key)
        if check is None:
            check = verify_zero_floor(self.network, path)
            self._verified[key] = check
            self.n_nongeneric += check.null_space_dimension > 0
        return int(check.null_space_dimension)

    def structural_deficiency(self, path: Sequence[int]) -> int:
        """n - structural rank of M of the floor of ``path`` (a lower bound on dim null M)."""
        cut_c, cut_e = floor_cut_ends(self.network, path)
        cut = np.zeros(2 * self.network.n_contacts, dtype=bool)
        cut[2 * cut_c + cut_e] = True
        keep = ~cut[self._end_key]
        pattern = sp.csr_matrix(
            (np.ones(int(keep.sum()), dtype=np.int8), (self._rows[keep], self._cols[keep])),
            shape=self._shape,
        )
        matched = maximum_bipartite_matching(pattern, perm_type="column")
        self.n_counts += 1
        return int(self._shape[1] - np.count_nonzero(matched >= 0))


@dataclasses.dataclass(frozen=True)
class ZeroFloorCheck:
    """The numerical verdict on a structurally zero-null-space floor.

    Attributes
    ----------
    null_space_dimension : int
        dim null M by the package rule (:func:`isostatic.mechanics.rank.rank_analysis`).
    s_min_relative : float
        Smallest nonzero singular value over s_max (the floor's inverse condition number).
    verdict : str
        ``"zero"`` (no null vector, clear of the ambiguity band), ``"ambiguous"`` (no null vector
        by the rule, but a singular value within ``GAP_FACTOR`` above the tolerance
        ``RANK_RTOL s_max``), or ``"null"`` (the rule finds null vectors: a non-generic floor).
    method : str
        The rank method used.
    """

    null_space_dimension: int
    s_min_relative: float
    verdict: str
    method: str


def verify_zero_floor(network: ContactNetwork, path: Sequence[int]) -> ZeroFloorCheck:
    """Numerical check of a floor whose structural deficiency is 0 (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        The periodic pack.
    path : sequence of int
        The floor path.

    Returns
    -------
    ZeroFloorCheck
    """
    floor = floor_from_path(network, path)
    ra = rank_analysis(floor)
    s_rel = float(ra.s_min_nonzero / ra.s_max) if ra.s_max > 0 else float("nan")
    if ra.null_space_dimension > 0:
        verdict = "null"
    elif ra.ambiguous or s_rel <= GAP_FACTOR * RANK_RTOL:
        verdict = "ambiguous"
    else:
        verdict = "zero"
    return ZeroFloorCheck(int(ra.null_space_dimension), s_rel, verdict, str(ra.method))
