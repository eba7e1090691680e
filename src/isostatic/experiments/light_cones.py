"""Light-cone angles of an ensemble with errors from a bootstrap over packs.

The library's estimators (:func:`~isostatic.observables.light_cone.light_cone_angle` at one depth,
:func:`~isostatic.observables.light_cone.light_cone_depths` over several) bootstrap the
realisations; the realisations of one pack share its contact network and are correlated, so that
error is 1.3-1.6x too narrow on the sequential ensembles (issue 27). Here the estimators are
called without their own bootstrap (``n_bootstrap=0``) inside
:func:`isostatic.resampling.bootstrap` over packs; the bin resolution is added in quadrature
exactly as the library does. The results keep the library's dataclasses (same fields, so JSON
records keep their keys) with the bootstrap fields holding the pack bootstrap.

With fewer than two packs there is no spread over packs to resample: the realisations are then
the unit (the library's own bootstrap), and :func:`error_unit` says so.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from isostatic.observables.light_cone import (
    ConeDepthFit,
    LightCone,
    light_cone_angle,
    light_cone_depths,
)
from isostatic.resampling import bootstrap, rows_of_units

__all__ = [
    "depth_fit_chi2",
    "error_unit",
    "pack_groups",
    "pack_light_cone",
    "pack_light_cone_depths",
]


def pack_groups(pack_index: np.ndarray | None, n_rows: int) -> tuple[np.ndarray, np.ndarray]:
    """Rows grouped by pack: ``(order, offsets)`` for :func:`~isostatic.resampling.rows_of_units`.

    Parameters
    ----------
    pack_index : ndarray of int, shape (R,), or None
        Pack of each realisation; None makes every realisation its own unit.
    n_rows : int
        R.

    Returns
    -------
    order : ndarray of int64, shape (R,)
        Row order with the realisations of each pack contiguous (stable: the store's order
        within a pack).
    offsets : ndarray of int64, shape (P+1,)
        Pack p owns ``order[offsets[p]:offsets[p+1]]``.
    """
    if pack_index is None:
        return np.arange(n_rows, dtype=np.int64), np.arange(n_rows + 1, dtype=np.int64)
    packs = np.asarray(pack_index, dtype=np.int64).reshape(-1)
    if packs.shape != (n_rows,):
        raise ValueError(f"pack_index must have shape ({n_rows},); got {packs.shape}")
    order = np.argsort(packs, kind="stable").astype(np.int64)
    _, counts = np.unique(packs[order], return_counts=True)
    return order, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64)


def error_unit(pack_index: np.ndarray | None) -> str:
    """Resampling unit of the errors of :func:`pack_light_cone` for these rows."""
    if pack_index is None or np.unique(np.asarray(pack_index)).size < 2:
        return "realisations"
    return "packs"


def pack_light_cone(
    profiles: np.ndarray,
    bin_centres: np.ndarray,
    depth: float,
    pack_index: np.ndarray | None,
    *,
    rng: np.random.Generator,
    n_resamples: int = 200,
    central_window: float = 0.0,
    statistic: str = "mean",
) -> LightCone:
    """:func:`~isostatic.observables.light_cone.light_cone_angle` with a bootstrap over packs.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins) or (R, nbins, 2)
        Per-realisation profiles (G_y is component 1), per unit force per mean diameter.
    bin_centres : ndarray, shape (nbins,)
        Mean diameters, relative to the forcing point.
    depth : float
        Depth of the profiles below the forcing point (mean diameters).
    pack_index : ndarray of int, shape (R,), or None
        Pack of each realisation (None, or a single pack: the realisations are resampled).
    rng : numpy.random.Generator
    n_resamples : int
        Bootstrap resamples (>= 2).
    central_window : float
        Half-width of the excluded central window, fraction of the depth.
    statistic : {"mean", "median"}

    Returns
    -------
    LightCone
        ``phi`` as :func:`light_cone_angle` on all rows; ``bootstrap_std`` the standard
        deviation of phi over pack resamples (finite resamples only), ``phi_error`` its
        quadrature sum with the bin resolution, ``single_peak_fraction`` over the resamples,
        ``n_bootstrap = n_resamples``.
    """
    arr = np.asarray(profiles, dtype=np.float64)
    kwargs = {"central_window": central_window, "statistic": statistic}
    if error_unit(pack_index) == "realisations":
        return light_cone_angle(arr, bin_centres, depth, seed=rng, n_bootstrap=n_resamples,
                                **kwargs)  # fmt: skip
    base = light_cone_angle(arr, bin_centres, depth, n_bootstrap=0, **kwargs)
    order, offsets = pack_groups(pack_index, arr.shape[0])
    grouped = arr[order]

    def phi_and_two(units: np.ndarray) -> np.ndarray:
        sample = grouped[rows_of_units(offsets, units)]
        if not np.any(sample[..., 1] if sample.ndim == 3 else sample):
            return np.array([math.nan, 0.0])  # an all-zero resample has no cone to measure
        cone = light_cone_angle(sample, bin_centres, depth, n_bootstrap=0, **kwargs)
        return np.array([cone.phi, float(cone.status == "two_peaks")])

    est = bootstrap(phi_and_two, offsets.size - 1, unit="packs", n_resamples=n_resamples,
                    rng=rng)  # fmt: skip
    phis = est.samples[:, 0]
    finite = phis[np.isfinite(phis)]
    boot_std = float(np.std(finite, ddof=1)) if finite.size > 1 else 0.0
    singles = float(np.mean(est.samples[:, 1] != 1.0))
    return dataclasses.replace(
        base, phi_error=float(np.hypot(boot_std, base.resolution)), bootstrap_std=boot_std,
        single_peak_fraction=singles, n_bootstrap=int(n_resamples),
    )  # fmt: skip


def depth_fit_chi2(
    x_peak: np.ndarray, samples: np.ndarray, depths: np.ndarray, bin_width: float
) -> float:
    """chi^2/dof of ``x_peak = s depth`` against the scatter between packs: the per-depth errors
    are the spread of the pack resamples' peak positions with the bin resolution
    ``bin_width / sqrt(12)`` in quadrature (the straightness test of the headline rule).

    Parameters
    ----------
    x_peak : ndarray, shape (D,)
        Peak positions of all realisations (NaN at a depth without two peaks), mean diameters.
    samples : ndarray, shape (B, D)
        The same for B pack resamples (NaN where a resample lost its two peaks).
    depths : ndarray, shape (D,)
    bin_width : float

    Returns
    -------
    float
        NaN with fewer than 3 usable depths.
    """
    x = np.asarray(x_peak, dtype=np.float64)
    samples = np.asarray(samples, dtype=np.float64)
    columns = [samples[np.isfinite(samples[:, j]), j] for j in range(x.size)]
    boot = np.array([c.std(ddof=1) if c.size > 1 else np.nan for c in columns])
    err = np.hypot(boot, bin_width / math.sqrt(12.0))
    use = np.isfinite(x) & np.isfinite(err) & (err > 0)
    if np.count_nonzero(use) < 3:
        return math.nan
    d, xv, w = np.asarray(depths)[use], x[use], 1.0 / err[use] ** 2
    slope = np.sum(w * d * xv) / np.sum(w * d * d)
    return float(np.sum(w * (xv - slope * d) ** 2) / (np.count_nonzero(use) - 1))


def pack_light_cone_depths(
    profiles: np.ndarray,
    bin_centres: np.ndarray,
    depths: np.ndarray,
    pack_index: np.ndarray | None,
    *,
    rng: np.random.Generator,
    n_resamples: int = 100,
    central_window: float = 0.0,
    statistic: str = "mean",
) -> ConeDepthFit:
    """:func:`~isostatic.observables.light_cone.light_cone_depths` with a bootstrap over packs.

    The one peak-vs-depth estimator of the package (the headline rule's ``depth_fit`` in
    :mod:`isostatic.experiments.phi_estimators` is the same fit): the library's fit without
    its own bootstrap (every depth weighted by the bin resolution alone), refitted on every
    pack resample. ``phi_error`` is the spread of the resamples' phi with the fit's bin
    resolution (the fit's own ``phi_error`` without a bootstrap) in quadrature, as
    :func:`~isostatic.experiments.phi_estimators.headline_phi` combines them; ``x_peak_error``
    the spread of each depth's peak position with ``h / sqrt(12)``; ``chi2_dof`` is
    :func:`depth_fit_chi2` (straightness against the scatter between packs).

    Parameters
    ----------
    profiles : ndarray, shape (R, D, nbins) or (R, D, nbins, 2)
        NaN rows where a realisation has no profile at a depth.
    bin_centres : ndarray, shape (nbins,)
    depths : ndarray, shape (D,)
        Mean diameters below the forcing point.
    pack_index, rng, n_resamples, central_window, statistic
        As in :func:`pack_light_cone`.

    Returns
    -------
    ConeDepthFit
    """
    arr = np.asarray(profiles, dtype=np.float64)
    d = np.asarray(depths, dtype=np.float64)
    kwargs = {"central_window": central_window, "statistic": statistic}
    if error_unit(pack_index) == "realisations":
        return light_cone_depths(arr, bin_centres, d, seed=rng, n_bootstrap=n_resamples, **kwargs)
    base = light_cone_depths(arr, bin_centres, d, n_bootstrap=0, **kwargs)
    order, offsets = pack_groups(pack_index, arr.shape[0])
    grouped = arr[order]

    def fit(units: np.ndarray) -> np.ndarray:
        f = light_cone_depths(grouped[rows_of_units(offsets, units)], bin_centres, d,
                              n_bootstrap=0, **kwargs)  # fmt: skip
        return np.concatenate([[f.phi], np.where(f.used, f.x_peak, np.nan)])

    boot = bootstrap(fit, offsets.size - 1, unit="packs", n_resamples=n_resamples,
                     rng=rng).samples  # fmt: skip
    x = np.asarray(bin_centres, dtype=np.float64)
    quant = float(x[1] - x[0]) / math.sqrt(12.0)
    columns = [boot[np.isfinite(boot[:, j]), j] for j in range(boot.shape[1])]
    spread = np.array([c.std(ddof=1) if c.size > 1 else 0.0 for c in columns])
    phis = boot[:, 0][np.isfinite(boot[:, 0])]
    s_boot = float(np.std(np.tan(np.radians(phis)), ddof=1)) if phis.size > 1 else 0.0
    x_peak = np.where(base.used, base.x_peak, np.nan)
    return dataclasses.replace(
        base, phi_error=float(np.hypot(spread[0], base.phi_error)),
        slope_error=float(np.hypot(s_boot, base.slope_resolution)), slope_bootstrap_std=s_boot,
        chi2_dof=depth_fit_chi2(x_peak, boot[:, 1:], d, float(x[1] - x[0])),
        x_peak_error=np.hypot(spread[1:], quant), n_bootstrap=int(n_resamples),
    )  # fmt: skip
