"""Null spaces of M created by a straight floor (paper Figs. HyperstaticNullVectors,
NumberNullVectors; Appendix B).

A doubly periodic isostatic pack cut by a straight floor (:func:`isostatic.floors.cuts.floor_cut`)
has states of self-stress, dim null M > 0, localised near the floor. For floors at several
heights (``spacing`` = 2 diameters apart, as in the paper) and several N this module computes

* the null vectors (orthonormal basis from :func:`isostatic.mechanics.rank.rank_analysis` with
  ``vectors=True``; each has unit L2 norm);
* the mean |f| of the null vectors' contact forces against the height of the contact point above
  the floor (mean over every basis vector of every floor and every contact in a height bin), with
  an exponential fit ``A exp(-z / xi)`` (paper: xi = 2-3 diameters). The mean |f| of a basis
  depends on the basis chosen within a null space of dimension > 1 (the SVD basis here, as any
  numerical code would produce); the root mean square |f|, which does not, is reported too;
* the mean null-space dimension against sqrt(N), the distribution of dimensions at each N against
  a Poisson law of the same mean, and the density ``alpha = dim / L_x`` per unit floor length
  (paper: about 0.3).

Heights above the floor are those of the contact points in the frame of ``floor_cut`` (floor at
``height``, pack running upward through the periodic y axis), in mean diameters, in
``[-r, L_y)``; contacts just below the floor, reached through y, sit near ``L_y``.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.floors.cuts import floor_cut
from isostatic.mechanics.rank import rank_analysis
from isostatic.network import ContactNetwork
from isostatic.statistics import ExponentialFit, fit_exponential, poisson_fit

__all__ = [
    "DecayProfile",
    "DimensionStatistics",
    "FloorNullSpace",
    "NullSpaceStatistics",
    "decay_profile",
    "dimension_statistics",
    "floor_heights",
    "floor_null_space",
    "null_space_statistics",
]


# --------------------------------------------------------------------------- one floor
@dataclasses.dataclass(frozen=True)
class FloorNullSpace:
    """The null space of M of one pack with a straight floor.

    Attributes
    ----------
    n_beads : int
    floor_length : float
        L_x (mean diameters).
    box_height : float
        L_y (mean diameters).
    height : float
        Height of the cutting line.
    dimension : int
        dim null M.
    z : ndarray, shape (n,)
        Height of each contact point above the floor (mean diameters).
    null_vectors : ndarray, shape (n, dimension)
        Orthonormal basis of null M (contact forces, each column unit L2 norm).
    method : str
        Rank method used (``"dense"``, ``"sparse"``, or ``"dense-fallback"`` / ``"sparse-400"``
        when the default sparse subspace iteration did not converge).
    """

    n_beads: int
    floor_length: float
    box_height: float
    height: float
    dimension: int
    z: np.ndarray
    null_vectors: np.ndarray
    method: str = "dense"


def floor_heights(network: ContactNetwork, spacing: float = 2.0, count: int | None = None):
    """Floor heights ``0, spacing, 2 spacing, ...`` below L_y (at most ``count`` of them)."""
    if not (math.isfinite(spacing) and spacing > 0):
        raise InvalidArgumentError(f"spacing must be finite and positive; got spacing={spacing!r}")
    heights = np.arange(0.0, network.box[1] - 1e-9, spacing)
    if count is not None:
        if int(count) != count or count < 1:
            raise InvalidArgumentError(f"count must be a positive integer; got count={count!r}")
        heights = heights[: int(count)]
    return heights


def floor_null_space(
    network: ContactNetwork, height: float, *, dense_limit: int = 6000
) -> FloorNullSpace:
    """Cut ``network`` at ``y = height`` and return the null space of M (module docstring).

    The rank method is :func:`isostatic.mechanics.rank.rank_analysis`'s ``auto``; when the sparse
    subspace
    iteration does not converge, the dense SVD is used instead if ``m + n <= dense_limit``, else
    the sparse method with 400 iterations.

    Raises
    ------
    RankDeterminationError
        If a singular value lies too close to the tolerance to decide the dimension.
    ConvergenceError
        If the sparse method fails and the matrix is too large for the dense fallback.
    """
    from isostatic.errors import ConvergenceError, RankDeterminationError

    floor = floor_cut(network, height)
    try:
        ra = rank_analysis(floor, vectors=True)
        method = ra.method
    except ConvergenceError:
        if 2 * floor.free_beads().size + floor.n_contacts > dense_limit:
            ra = rank_analysis(floor, vectors=True, method="sparse", max_iterations=400)
            method = "sparse-400"
        else:
            ra = rank_analysis(floor, vectors=True, method="dense")
            method = "dense-fallback"
    if ra.ambiguous:
        raise RankDeterminationError(
            f"null-space dimension of the floor at height {height!r} is ambiguous "
            f"(singular value {ra.s_min_nonzero:.3g}, tolerance {ra.tolerance:.3g})"
        )
    z = floor.contact_points()[:, 1] - float(height)
    return FloorNullSpace(
        n_beads=network.n_beads,
        floor_length=float(network.box[0]),
        box_height=float(network.box[1]),
        height=float(height),
        dimension=int(ra.null_space_dimension),
        z=z,
        null_vectors=ra.null_space,
        method=method,
    )


# --------------------------------------------------------------------------- statistics
@dataclasses.dataclass(frozen=True)
class DecayProfile:
    """Mean |f| of unit-norm null vectors against height above the floor.

    Attributes
    ----------
    centres : ndarray (k,)
        Bin centres (mean diameters above the floor).
    mean_abs, sem_abs : ndarray (k,)
        Mean |f| over all (null vector, contact) pairs in a bin, and its standard error.
    rms : ndarray (k,)
        Root mean square f in a bin (independent of the basis of each null space).
    counts : ndarray (k,)
        Number of (null vector, contact) pairs per bin.
    fit, fit_rms : ExponentialFit or None
        Fits of ``mean_abs`` (with ``sem_abs``) and of ``rms`` over ``fit_range``.
    fit_range : (float, float)
    n_vectors : int
        Null vectors averaged.
    """

    centres: np.ndarray
    mean_abs: np.ndarray
    sem_abs: np.ndarray
    rms: np.ndarray
    counts: np.ndarray
    fit: ExponentialFit | None
    fit_rms: ExponentialFit | None
    fit_range: tuple[float, float]
    n_vectors: int


def decay_profile(
    floors: Sequence[FloorNullSpace],
    *,
    bin_width: float = 1.0,
    fit_range: tuple[float, float] | None = None,
) -> DecayProfile:
    """Bin the null vectors of many floors by height above the floor and fit the decay.

    Parameters
    ----------
    floors : sequence of FloorNullSpace
    bin_width : float
        Height bin (mean diameters); bins start at 0 (contacts below 0 go to the first bin).
    fit_range : (z_min, z_max), optional
        Heights fitted; default ``(0, max L_y / 2)``.

    Notes
    -----
    Each floor contributes its contacts with ``z < L_y / 2`` (the half of its pack above the
    floor), so a bin far from the floor averages over the packs tall enough to reach it.
    """
    if not (math.isfinite(bin_width) and bin_width > 0):
        raise InvalidArgumentError(
            f"bin_width must be finite and positive; got bin_width={bin_width!r}"
        )
    floors = list(floors)
    if not floors:
        raise InvalidArgumentError("decay_profile needs at least one floor")
    z_top = max(0.5 * f.box_height for f in floors)
    n_bins = max(1, math.ceil(z_top / bin_width))
    s1 = np.zeros(n_bins)
    s2 = np.zeros(n_bins)
    cnt = np.zeros(n_bins, dtype=np.int64)
    n_vec = 0
    for f in floors:
        if f.dimension == 0:
            continue
        b = np.clip((f.z // bin_width).astype(np.int64), 0, None)
        # Only the half of the pack above the floor: higher contacts are nearer the floor from
        # below, through the periodic y axis.
        inside = (b < n_bins) & (f.z < 0.5 * f.box_height)
        a = np.abs(f.null_vectors[inside])  # (n_in, d)
        bi = b[inside]
        s1 += np.bincount(bi, weights=a.sum(axis=1), minlength=n_bins)
        s2 += np.bincount(bi, weights=(a**2).sum(axis=1), minlength=n_bins)
        cnt += np.bincount(bi, minlength=n_bins) * f.dimension
        n_vec += f.dimension
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = s1 / cnt
        var = s2 / cnt - mean**2
        sem = np.sqrt(np.maximum(var, 0.0) / np.maximum(cnt - 1, 1))
        rms = np.sqrt(s2 / cnt)
    centres = (np.arange(n_bins) + 0.5) * bin_width
    lo, hi = fit_range if fit_range is not None else (0.0, z_top)
    sel = (centres >= lo) & (centres <= hi) & (cnt > 1) & (mean > 0)
    fit = fit_rms = None
    if sel.sum() >= 3:
        fit = fit_exponential(centres[sel], mean[sel], sem[sel])
        fit_rms = fit_exponential(centres[sel], rms[sel])
    return DecayProfile(centres, mean, sem, rms, cnt, fit, fit_rms, (float(lo), float(hi)), n_vec)


@dataclasses.dataclass(frozen=True)
class DimensionStatistics:
    """Null-space dimensions grouped by pack size.

    Attributes
    ----------
    n_beads : ndarray (G,)
        Nominal N of each group (the N asked of the builder when given, else the mean).
    sqrt_n : ndarray (G,)
    mean_dimension, sem_dimension : ndarray (G,)
    floor_length : ndarray (G,)
        Mean L_x (mean diameters).
    alpha, sem_alpha : ndarray (G,)
        Mean of dim / L_x per group and its standard error.
    alpha_all, sem_alpha_all : float
        Over every floor.
    slope, slope_error : float
        Least-squares slope of mean dim against sqrt(N) through the origin.
    poisson : tuple of PoissonFit
        Per group.
    n_floors : ndarray (G,)
    """

    n_beads: np.ndarray
    sqrt_n: np.ndarray
    mean_dimension: np.ndarray
    sem_dimension: np.ndarray
    floor_length: np.ndarray
    alpha: np.ndarray
    sem_alpha: np.ndarray
    alpha_all: float
    sem_alpha_all: float
    slope: float
    slope_error: float
    poisson: tuple
    n_floors: np.ndarray


def _sem(x: np.ndarray) -> float:
    return float(x.std(ddof=1) / math.sqrt(x.size)) if x.size > 1 else float("nan")


def dimension_statistics(groups: Mapping[int, Sequence[FloorNullSpace]]) -> DimensionStatistics:
    """Mean dimension vs sqrt(N), Poisson fits and alpha (module docstring).

    Parameters
    ----------
    groups : mapping N -> sequence of FloorNullSpace
        Floors grouped by nominal pack size.
    """
    keys = sorted(groups)
    if not keys or any(len(groups[k]) == 0 for k in keys):
        raise InvalidArgumentError("dimension_statistics needs at least one floor in every group")
    mean, sem, length, alpha, sem_a, fits, nf = [], [], [], [], [], [], []
    all_alpha = []
    for k in keys:
        dims = np.array([f.dimension for f in groups[k]], dtype=np.int64)
        lx = np.array([f.floor_length for f in groups[k]])
        a = dims / lx
        all_alpha.append(a)
        mean.append(dims.mean())
        sem.append(_sem(dims.astype(float)))
        length.append(lx.mean())
        alpha.append(a.mean())
        sem_a.append(_sem(a))
        fits.append(poisson_fit(dims))
        nf.append(dims.size)
    sq = np.sqrt(np.array(keys, dtype=np.float64))
    mean = np.array(mean)
    slope = float(sq @ mean / (sq @ sq))
    if len(keys) > 1:
        resid = mean - slope * sq
        slope_err = float(math.sqrt((resid @ resid) / (len(keys) - 1) / (sq @ sq)))
    else:
        slope_err = float("nan")
    aa = np.concatenate(all_alpha)
    return DimensionStatistics(
        np.array(keys, dtype=np.int64),
        sq,
        mean,
        np.array(sem),
        np.array(length),
        np.array(alpha),
        np.array(sem_a),
        float(aa.mean()),
        _sem(aa),
        slope,
        slope_err,
        tuple(fits),
        np.array(nf, dtype=np.int64),
    )


@dataclasses.dataclass(frozen=True)
class NullSpaceStatistics:
    """Everything of the module docstring for one set of packs.

    Attributes
    ----------
    profile : DecayProfile
        Over all sizes.
    profiles : dict N -> DecayProfile
        Per size.
    dimensions : DimensionStatistics
    spacing : float
        Distance between floor heights (mean diameters).
    n_packs : dict N -> int
    failures : tuple of str
        Floors whose dimension could not be decided, with the reason (not used in statistics).
    methods : dict
        Number of floors analysed by each rank method.
    """

    profile: DecayProfile
    profiles: dict
    dimensions: DimensionStatistics
    spacing: float
    n_packs: dict
    failures: tuple
    methods: dict = dataclasses.field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-ready numbers (no null vectors)."""

        def fit_d(fit):
            return None if fit is None else dataclasses.asdict(fit)

        def prof_d(p: DecayProfile):
            return {
                "bin_centres": p.centres.tolist(),
                "mean_abs_force": _nan_list(p.mean_abs),
                "sem_abs_force": _nan_list(p.sem_abs),
                "rms_force": _nan_list(p.rms),
                "counts": p.counts.tolist(),
                "fit_mean_abs": fit_d(p.fit),
                "fit_rms": fit_d(p.fit_rms),
                "fit_range": list(p.fit_range),
                "n_vectors": p.n_vectors,
            }

        d = self.dimensions
        return {
            "units": "lengths in mean bead diameters; forces of unit-L2-norm null vectors",
            "floor_spacing": self.spacing,
            "n_packs": {str(k): v for k, v in self.n_packs.items()},
            "decay_length": None if self.profile.fit is None else self.profile.fit.decay_length,
            "decay_length_error": None
            if self.profile.fit is None
            else self.profile.fit.decay_length_error_scaled,
            "alpha": d.alpha_all,
            "alpha_error": d.sem_alpha_all,
            "profile": prof_d(self.profile),
            "profiles": {str(k): prof_d(v) for k, v in self.profiles.items()},
            "dimensions": {
                "n_beads": d.n_beads.tolist(),
                "sqrt_n": d.sqrt_n.tolist(),
                "mean_dimension": d.mean_dimension.tolist(),
                "sem_dimension": _nan_list(d.sem_dimension),
                "floor_length": d.floor_length.tolist(),
                "alpha": d.alpha.tolist(),
                "sem_alpha": _nan_list(d.sem_alpha),
                "slope_vs_sqrt_n": d.slope,
                "slope_error": d.slope_error,
                "n_floors": d.n_floors.tolist(),
                "poisson": [
                    {
                        "mean": f.mean,
                        "mean_error": f.mean_error,
                        "values": f.values.tolist(),
                        "observed": f.observed.tolist(),
                        "expected": f.expected.tolist(),
                        "dispersion": _nan(f.dispersion),
                        "chi2": _nan(f.chi2),
                        "dof": f.dof,
                        "p_value": _nan(f.p_value),
                    }
                    for f in d.poisson
                ],
            },
            "failures": list(self.failures),
            "rank_methods": dict(self.methods),
        }


def _nan(x: float):
    return None if not np.isfinite(x) else float(x)


def _nan_list(a: np.ndarray) -> list:
    return [_nan(float(v)) for v in a]


def null_space_statistics(
    packs: Mapping[int, Sequence[ContactNetwork]],
    *,
    spacing: float = 2.0,
    heights_per_pack: int | None = None,
    bin_width: float = 1.0,
) -> NullSpaceStatistics:
    """Straight floors every ``spacing`` diameters in every pack; the statistics of the module.

    Parameters
    ----------
    packs : mapping N -> sequence of ContactNetwork
        Doubly periodic packs (no boundary) grouped by nominal size.
    spacing : float
        Distance between floor heights (paper: 2 diameters).
    heights_per_pack : int, optional
        At most this many heights per pack (default: every height below L_y).
    bin_width : float
        Height bin of the decay profile (mean diameters).
    """
    from isostatic.errors import ConvergenceError, RankDeterminationError

    groups: dict[int, list[FloorNullSpace]] = {}
    failures: list[str] = []
    n_packs = {}
    for n_beads in sorted(packs):
        nets = list(packs[n_beads])
        n_packs[int(n_beads)] = len(nets)
        for p, net in enumerate(nets):
            for h in floor_heights(net, spacing, heights_per_pack):
                try:
                    groups.setdefault(int(n_beads), []).append(floor_null_space(net, float(h)))
                except (RankDeterminationError, ConvergenceError, ValueError) as exc:
                    failures.append(f"N={n_beads} pack {p} height {h:g}: {exc}")
    groups = {k: v for k, v in groups.items() if v}
    if not groups:
        raise InvalidArgumentError("no floor could be analysed: " + "; ".join(failures[:5]))
    every = [f for v in groups.values() for f in v]
    profiles = {k: decay_profile(v, bin_width=bin_width) for k, v in groups.items()}
    methods: dict[str, int] = {}
    for f in every:
        methods[f.method] = methods.get(f.method, 0) + 1
    return NullSpaceStatistics(
        decay_profile(every, bin_width=bin_width),
        profiles,
        dimension_statistics(groups),
        float(spacing),
        n_packs,
        tuple(failures),
        methods,
    )
