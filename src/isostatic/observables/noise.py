"""Response vectors G, their depth profiles, light-cone angles and the noise function c.

The response of a pack to an applied force F (paper Sec. II, Eqn. DefineG) is, for each contact,

    G_ij = f_ij / |F| * R_ij * n_ij (n_ij . F_hat),

located at the contact point; R_ij is the centre-to-centre length in mean bead diameters and
f_ij > 0 is compressive. G is quadratic in n_ij, so it does not depend on the orientation of a
contact. Summing G with the coarse-graining weights gives ``F_hat . sigma / |F|`` (Eqn.
ProportionalStress), so with the paper's sign convention (compression positive) a compressive
downward response has **negative** G_y: for the paper's 3-bead example G_A = (-1/4, -sqrt3/4).

Line-integral identity used throughout (and tested): along a horizontal line between the forcing
point and the floor, ``integral dx G_y = -F_hat . T / |F|`` where T is the force the material
above the line exerts on the material below it. For a unit force that is carried entirely to a
floor, ``T = F`` and the integral is **-1** whatever the direction of F.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from isostatic.observables.response import DepthProfile, _stack_profiles
from isostatic.seeding import as_generator

__all__ = ["NoiseFunction", "noise_function"]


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

    Returns
    -------
    NoiseFunction
        A split whose denominator vanishes gives c = nan (it would need G1 = -G2 in every bin).
    """
    arr = _stack_profiles(profiles)
    if arr.ndim == 3:
        if component not in (0, 1):
            raise ValueError(f"component must be 0 or 1; got {component!r}")
        arr = arr[:, :, component]
    r = arr.shape[0]
    sizes = np.atleast_1d(np.asarray(n_realisations))
    if sizes.ndim != 1 or sizes.size == 0 or not np.issubdtype(sizes.dtype, np.integer):
        raise ValueError(f"n_realisations must be integers; got {n_realisations!r}")
    if np.any(sizes < 1) or np.any(2 * sizes > r):
        raise ValueError(
            f"n_realisations must lie in 1..R//2 = 1..{r // 2} (R = {r} profiles); "
            f"got {sizes.tolist()}"
        )
    if not (isinstance(n_splits, (int, np.integer)) and n_splits >= 1):
        raise ValueError(f"n_splits must be a positive int; got {n_splits!r}")
    rng = as_generator(seed)
    values = np.empty((sizes.size, n_splits))
    for a, size in enumerate(sizes.tolist()):
        for s in range(n_splits):
            perm = rng.permutation(r)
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
