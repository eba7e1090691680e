"""Statistics of the null-stress experiment (paper Sec. V): pooled mean stresses and their
bootstrap over packs, the stress-ratio block of one system, the symmetry-line ratios, sqrt(eta)
against tan(phi), and the uniform top load of Head et al.

Every error here is a bootstrap over packs (:func:`isostatic.resampling.bootstrap`): the
realisations of one pack share its contact network and are correlated.
"""

from __future__ import annotations

import dataclasses
import math
import warnings
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.observables.elastic_strip import elastic_strip
from isostatic.observables.null_stress import fit_null_stress, stress_ratios, zero_shear_branches
from isostatic.observables.stress_maps import StressSum
from isostatic.resampling import BootstrapEstimate, bootstrap

__all__ = [
    "ERROR_UNIT",
    "bootstrap_means",
    "line_ratios",
    "ratio_block",
    "sqrt_eta_vs_tan_phi",
    "strip_uniform_load",
    "sum_stress",
    "symmetry_line_block",
    "symmetry_lines",
    "uniform_load_rows",
    "uniform_ratio_bootstrap",
]

#: The resampling unit of every error of the null-stress experiment.
ERROR_UNIT = "packs"


def sum_stress(parts: Sequence[StressSum | None]) -> StressSum:
    """Sum of the per-pack StressSums that exist (None: a pack whose factorisation failed)."""
    parts = [p for p in parts if p is not None]
    total = parts[0]
    for p in parts[1:]:
        total = total + p
    return total


def bootstrap_means(
    per_pack: Sequence[StressSum], n_boot: int, rng: np.random.Generator
) -> np.ndarray:
    """Pooled mean stress of ``n_boot`` resamples of the packs, shape (B, P, 2, 2).

    NaN at a point where a resample counts no realisation (the caller takes ``nanstd``).
    """
    totals = np.stack([p.total for p in per_pack])
    counts = np.stack([p.count for p in per_pack])

    def pooled(units: np.ndarray) -> np.ndarray:
        c = counts[units].sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            return totals[units].sum(axis=0) / np.where(c > 0, c, np.nan)[:, None, None]

    return bootstrap(pooled, len(per_pack), unit=ERROR_UNIT, n_resamples=n_boot, rng=rng).samples


def ratio_block(
    points: np.ndarray,
    sigma: np.ndarray,
    s: Any,
    *,
    boot: np.ndarray | None = None,
    source: tuple[float, float] = (0.0, 0.0),
    samples: bool = False,
) -> dict[str, Any]:
    """Ratios, the eta fit, the zero-shear branches and the scatter of one system.

    Parameters
    ----------
    points : ndarray, shape (P, 2)
        Locations relative to the source (mean diameters).
    sigma : ndarray, shape (P, 2, 2)
        Mean stress there (compression positive, per unit force).
    s : NullStressSettings
    boot : ndarray, shape (B, P, 2, 2), optional
        Bootstrap means over packs; then locations whose |sigma_yy| is below ``min_sigma_yy_z``
        standard errors are dropped as well (before the fraction rule), and eta's standard
        error is also taken over the resamples (same locations).
    source : (float, float)
        Where distances for the near/far Spearman test are measured from.
    samples : bool
        With ``boot`` and a fit, also return eta on every resample (``"eta_bootstrap_samples"``,
        shape (B,), NaN where a resample has no finite ratio): for fits across ensembles.
    """
    from scipy.stats import spearmanr

    finite = np.all(np.isfinite(sigma.reshape(sigma.shape[0], -1)), axis=1)
    if boot is not None:
        se_yy = np.nanstd(boot[:, :, 1, 1], axis=0, ddof=1)
        finite &= np.abs(sigma[:, 1, 1]) >= s.min_sigma_yy_z * se_yy
    pts, sig = points[finite], sigma[finite]
    rxx, rxy, keep = stress_ratios(sig, s.min_sigma_yy_fraction)
    bxx, bxy, _ = stress_ratios(sig, s.branch_min_sigma_yy_fraction)
    fit = fit_null_stress(rxx, rxy) if rxx.size >= 3 and np.ptp(rxy) > 0 else None
    dist = np.hypot(pts[keep, 0] - source[0], pts[keep, 1] - source[1])
    near_far = None
    if rxx.size >= 3:
        rho = spearmanr(dist, rxx)
        near_far = {
            "spearman_rho_ratio_xx_vs_distance": float(rho.statistic),
            "p_value": float(rho.pvalue),
        }
    out = {
        "n_locations": int(points.shape[0]),
        "n_kept": int(keep.sum()),
        "n_dropped_noise": int(points.shape[0] - finite.sum()),
        "n_dropped_small_sigma_yy": int((~keep).sum()),
        "fit": None if fit is None else fit.as_dict(),
        "median_ratio_xx": float(np.median(rxx)) if rxx.size else None,
        "zero_shear_branches": [
            dataclasses.asdict(b) for b in zero_shear_branches(bxx, bxy, s.zero_shear_tol)
        ],
        "ratio_vs_distance": near_far,
        "points": pts[keep],
        "ratio_xx": rxx,
        "ratio_xy": rxy,
    }
    if boot is not None and fit is not None:
        idx = np.flatnonzero(finite)[keep]
        b_sig = boot[:, idx]
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN resample: NaN
            all_etas = np.nanmean(b_sig[:, :, 0, 0] / b_sig[:, :, 1, 1], axis=1)
        if samples:
            out["eta_bootstrap_samples"] = all_etas
        etas = all_etas[np.isfinite(all_etas)]
        out["eta_bootstrap_stderr"] = float(etas.std(ddof=1)) if etas.size > 1 else None
        out["n_bootstrap"] = int(etas.size)
        out["error_unit"] = ERROR_UNIT
    return out


def symmetry_lines(width: float, y_range: tuple[float, float], w: float) -> np.ndarray:
    """Points every 1 d on x = 0 and x = width / 2 inside ``y_range`` shrunk by w, at least
    w + 1 from the source (the sampling rule of the scatter), shape (m, 2)."""
    ys = np.arange(np.ceil(y_range[0] + w), np.floor(y_range[1] - w) + 0.5, 1.0)
    axis = ys[np.abs(ys) >= w + 1.0]
    return np.concatenate(
        [
            np.column_stack([np.zeros_like(axis), axis]),
            np.column_stack([np.full_like(ys, 0.5 * width), ys]),
        ]
    )


def line_ratios(
    points: np.ndarray, sigma: np.ndarray, se_yy: np.ndarray | None, z: float
) -> dict[str, Any]:
    """sigma_xx / sigma_yy along one symmetry line (where the mean sigma_xy vanishes); points
    with |sigma_yy| below ``z`` standard errors ``se_yy`` (when given) are dropped."""
    ok = np.isfinite(sigma[:, 1, 1]) & (sigma[:, 1, 1] != 0)
    if se_yy is not None:
        ok &= np.abs(sigma[:, 1, 1]) >= z * se_yy
    r = sigma[ok, 0, 0] / sigma[ok, 1, 1]
    return {
        "y": points[ok, 1],
        "ratio_xx": r,
        "ratio_xy": sigma[ok, 0, 1] / sigma[ok, 1, 1],
        "median_ratio_xx": float(np.median(r)) if r.size else None,
        "n": int(r.size),
    }


def symmetry_line_block(
    pts: np.ndarray,
    per_pack: Sequence[StressSum] | None,
    s: Any,
    rng: np.random.Generator,
    stress: Callable[[np.ndarray], np.ndarray] | None = None,
) -> dict[str, Any]:
    """The ratios on x = 0 and x = W/2: from the packs' pooled mean (``per_pack``, |sigma_yy|
    tested against its bootstrap error over packs, when there are 2 or more) or from a closed
    form ``stress(points)``."""
    if per_pack is not None:
        mean = sum_stress(per_pack).mean
        se = None
        if len(per_pack) > 1:
            boot = bootstrap_means(per_pack, s.bootstrap, rng)
            se = np.nanstd(boot[:, :, 1, 1], axis=0, ddof=1)
    else:
        mean, se = stress(pts), None
    on_axis = np.abs(pts[:, 0]) < 1e-12
    return {
        name: line_ratios(pts[sel], mean[sel], None if se is None else se[sel], s.min_sigma_yy_z)
        for name, sel in (("x = 0", on_axis), ("x = W/2", ~on_axis))
    }


def sqrt_eta_vs_tan_phi(block: Mapping[str, Any], cone: Mapping[str, Any]) -> dict | None:
    """sqrt(eta) of the free-top packs against tan(phi) of the light-cone fit (None without a
    positive eta); the eta error is the bootstrap over packs where there is one."""
    if block["fit"] is None or block["fit"]["eta"] <= 0:
        return None
    eta = block["fit"]["eta"]
    se = block.get("eta_bootstrap_stderr") or block["fit"]["eta_stderr"]
    root = math.sqrt(eta)
    root_se = se / (2.0 * root)
    err = math.hypot(root_se, cone["tan_phi_error"])
    return {
        "sqrt_eta": root,
        "sqrt_eta_stderr": root_se,
        "tan_phi": cone["tan_phi"],
        "tan_phi_error": cone["tan_phi_error"],
        "difference": root - cone["tan_phi"],
        "z": (root - cone["tan_phi"]) / err if err > 0 else math.nan,
        "phi_from_eta": math.degrees(math.atan(root)),
        "phi_measured": cone["phi"],
        "eta_from_phi": cone["tan_phi"] ** 2,
        "error_unit": ERROR_UNIT if block.get("eta_bootstrap_stderr") else "fit",
        "note": "sqrt_eta_stderr from the bootstrap over packs of the mean ratio",
    }


def uniform_ratio_bootstrap(
    uni: np.ndarray, n_boot: int, rng: np.random.Generator
) -> BootstrapEstimate:
    """sigma_xx / sigma_yy of the pack-mean bulk stress under the uniform top load, per angle,
    bootstrapped over packs.

    Parameters
    ----------
    uni : ndarray, shape (packs, A, 2, 2)
        Bulk stress of each pack at each of A angles (total load 1; packs >= 2).
    n_boot : int
        Resamples of the packs.
    rng : numpy.random.Generator

    Returns
    -------
    BootstrapEstimate
        Estimate and samples of shape (A,) and (n_boot, A); unit ``"packs"``.
    """

    def ratio(units: np.ndarray) -> np.ndarray:
        m = uni[units].mean(axis=0)
        return m[:, 0, 0] / m[:, 1, 1]

    return bootstrap(ratio, uni.shape[0], unit=ERROR_UNIT, n_resamples=n_boot, rng=rng)


def uniform_load_rows(
    uni: np.ndarray, angles: Sequence[float], n_boot: int, rng: np.random.Generator
) -> list[dict[str, Any]]:
    """One row per angle of the uniform top load on the packs.

    Parameters
    ----------
    uni : ndarray, shape (packs, A, 2, 2)
        Bulk stress of each pack at each angle (total load 1).
    angles : sequence of float, (A,)
        Degrees from -y.

    The ratio is that of the pack-mean stresses, its error from resampling packs (a per-pack
    ratio is ruled by the packs whose bulk sigma_yy happens to be small). With one pack the
    errors are None.
    """
    uni_mean = uni.mean(axis=0)
    uni_se = uni.std(axis=0, ddof=1) / math.sqrt(uni.shape[0]) if uni.shape[0] > 1 else None
    boot = uniform_ratio_bootstrap(uni, n_boot, rng) if uni.shape[0] > 1 else None
    pack_ratio = uni[:, :, 0, 0] / uni[:, :, 1, 1]
    rows = []
    for a_i, angle in enumerate(angles):
        m = uni_mean[a_i]
        rows.append(
            {
                "angle": float(angle),
                "ratio_xx": float(m[0, 0] / m[1, 1]),
                "ratio_xx_stderr": None
                if boot is None
                else float(boot.samples[:, a_i].std(ddof=1)),
                "error_unit": None if boot is None else ERROR_UNIT,
                "pack_ratio_xx_median": float(np.median(pack_ratio[:, a_i])),
                "ratio_xy": float(m[0, 1] / m[1, 1]),
                "expected_ratio_xy": -math.tan(math.radians(angle)),
                "sigma": m,
                "sigma_stderr": None if uni_se is None else uni_se[a_i],
            }
        )
    return rows


def strip_uniform_load(
    nu: float, width: float, height: float, angles: Sequence[float]
) -> list[dict[str, float]]:
    """The elastic strip under a uniform top load, one row per angle.

    The uniform mode (load_width >> width) gives the vertical part (sigma_xx / sigma_yy = nu);
    a uniform tangential load on the same strip adds only sigma_xy (u_x linear in y, u_xx =
    u_yy = 0), split between the two halves in the same proportion as the vertical load (equal
    halves), so sigma_xy / sigma_yy = -tan(theta) exactly, whatever nu.
    """
    wide = elastic_strip(nu, width, height, load_width=100.0 * width, modes=0)
    sv = wide.stress(np.array([[0.0, -height / 4]]))[0]
    return [
        {
            "angle": float(a),
            "ratio_xx": float(sv[0, 0] / sv[1, 1]),
            "ratio_xy": -math.tan(math.radians(a)),
        }
        for a in angles
    ]
