"""The paper's noise function c(N_R) (Sec. IV.B, Eqn. Noise) and its log-log slope.

``c(N_R) = sum|G1 - G2| / sum|G1 + G2|`` over bins, G1 and G2 averaged over two disjoint random
sets of N_R realisations. For independent realisations of finite variance c ~ N_R^(-1/2).
Realisations drawn from the same pack (several forcings of one pack) are correlated, which slows
the fall of c; ``groups`` with ``one_per_group=True`` draws every realisation of a set from a
different pack (and the two sets from disjoint packs), which restores independence.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.observables.response import DepthProfile, _stack_profiles
from isostatic.seeding import as_generator

__all__ = ["NoiseFunction", "NoiseSlope", "noise_function", "noise_slope"]


# ---------------------------------------------------------------------------- noise function
@dataclasses.dataclass(frozen=True, eq=False)
class NoiseFunction:
    """The paper's c(N_R, y0) (Eqn. Noise) over random splits.

    Attributes
    ----------
    n_realisations : ndarray, shape (m,), int
        The N_R values.
    mean, std : ndarray, shape (m,)
        Mean and standard deviation (ddof=1) of c over the splits.
    values : ndarray, shape (m, n_splits)
        c for every split.
    """

    n_realisations: np.ndarray
    mean: np.ndarray
    std: np.ndarray
    values: np.ndarray


def noise_function(
    profiles: np.ndarray | Sequence[DepthProfile],
    n_realisations: Sequence[int] | np.ndarray | int,
    *,
    n_splits: int = 25,
    seed: int | np.random.SeedSequence | np.random.Generator = 0,
    component: int = 1,
    groups: np.ndarray | Sequence[int] | None = None,
    one_per_group: bool = False,
) -> NoiseFunction:
    """The noise function ``c(N_R) = sum|G1 - G2| / sum|G1 + G2|`` over bins.

    For each N_R and each of ``n_splits`` splits, two disjoint random sets of N_R realisations
    are drawn (a random permutation, its first N_R rows and its next N_R), each set is averaged,
    and c is computed over the bins. c ~ N_R^(-1/2) for additive noise of finite variance.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins) or (R, nbins, 2), or a sequence of DepthProfile
    n_realisations : int or sequence of int
        Each N_R must satisfy ``1 <= N_R <= R // 2``.
    n_splits : int
        Number of random splits per N_R (the paper uses 25).
    seed : int, SeedSequence or Generator
    component : {0, 1}
        Component of a (R, nbins, 2) array (default G_y).
    groups : array_like of int, shape (R,), optional
        Group (pack) of each realisation; needed for ``one_per_group``.
    one_per_group : bool
        Draw each set's N_R realisations from N_R distinct groups, one realisation per group
        chosen at random, the two sets from disjoint groups; then ``1 <= N_R <= n_groups // 2``.

    Returns
    -------
    NoiseFunction
        A split whose denominator vanishes gives c = nan (it would need G1 = -G2 in every bin).
    """
    arr = _stack_profiles(profiles)
    if arr.ndim == 3:
        if component not in (0, 1):
            raise InvalidArgumentError(f"component must be 0 or 1; got {component!r}")
        arr = arr[:, :, component]
    r = arr.shape[0]
    sizes = np.atleast_1d(np.asarray(n_realisations))
    if sizes.ndim != 1 or sizes.size == 0 or not np.issubdtype(sizes.dtype, np.integer):
        raise InvalidArgumentError(f"n_realisations must be integers; got {n_realisations!r}")
    members = None
    units = r
    if one_per_group:
        if groups is None:
            raise InvalidArgumentError(
                "one_per_group=True needs groups (the pack of each realisation)"
            )
        g = np.asarray(groups).reshape(-1)
        if g.shape != (r,):
            raise InvalidArgumentError(f"groups must have shape ({r},); got {g.shape}")
        _, inverse = np.unique(g, return_inverse=True)
        members = [np.flatnonzero(inverse == u) for u in range(int(inverse.max()) + 1)]
        units = len(members)
    if np.any(sizes < 1) or np.any(2 * sizes > units):
        what = "n_groups" if one_per_group else "R"
        raise InvalidArgumentError(
            f"n_realisations must lie in 1..{what}//2 = 1..{units // 2} ({what} = {units}); "
            f"got {sizes.tolist()}"
        )
    if not (isinstance(n_splits, (int, np.integer)) and n_splits >= 1):
        raise InvalidArgumentError(f"n_splits must be a positive int; got {n_splits!r}")
    rng = as_generator(seed)
    values = np.empty((sizes.size, n_splits))
    for a, size in enumerate(sizes.tolist()):
        for s in range(n_splits):
            perm = rng.permutation(units)
            if members is not None:
                perm = np.array([members[u][rng.integers(members[u].size)] for u in perm])
            g1 = arr[perm[:size]].mean(axis=0)
            g2 = arr[perm[size : 2 * size]].mean(axis=0)
            num = np.abs(g1 - g2).sum()
            den = np.abs(g1 + g2).sum()
            values[a, s] = num / den if den > 0 else np.nan
    std = values.std(axis=1, ddof=1) if n_splits > 1 else np.zeros(sizes.size)
    return NoiseFunction(
        n_realisations=sizes.astype(np.int64),
        mean=values.mean(axis=1),
        std=std,
        values=values,
    )


@dataclasses.dataclass(frozen=True)
class NoiseSlope:
    """Straight-line fit of ``log c`` against ``log N_R``.

    Attributes
    ----------
    slope, slope_error : float
        Weighted least squares with ``sigma(log c) = std(c) / mean(c)`` (the spread over
        splits, the paper's error bars); the error is the fit's, scaled by
        ``sqrt(chi2 / dof)`` when that exceeds 1. NaN for fewer than 3 usable N_R.
    intercept : float
    chi2_dof : float
    n_points : int
    """

    slope: float
    slope_error: float
    intercept: float
    chi2_dof: float
    n_points: int


def noise_slope(noise: NoiseFunction, *, min_size: int = 1) -> NoiseSlope:
    """Log-log slope of c(N_R) over the N_R >= ``min_size`` with finite positive c."""
    n = noise.n_realisations.astype(np.float64)
    c, s = noise.mean, noise.std
    ok = (n >= min_size) & np.isfinite(c) & (c > 0) & np.isfinite(s)
    if ok.sum() < 3:
        nan = float("nan")
        return NoiseSlope(nan, nan, nan, nan, int(ok.sum()))
    x, y = np.log(n[ok]), np.log(c[ok])
    sig = np.maximum(s[ok] / c[ok], 1e-12)
    w = 1.0 / sig**2
    sw, sx, sy = w.sum(), (w * x).sum(), (w * y).sum()
    sxx, sxy = (w * x * x).sum(), (w * x * y).sum()
    det = sw * sxx - sx * sx
    slope = (sw * sxy - sx * sy) / det
    intercept = (sxx * sy - sx * sxy) / det
    dof = int(ok.sum()) - 2
    chi2 = float((w * (y - intercept - slope * x) ** 2).sum() / dof)
    err = float(np.sqrt(sw / det) * max(1.0, np.sqrt(chi2)))
    return NoiseSlope(float(slope), err, float(intercept), chi2, int(ok.sum()))
