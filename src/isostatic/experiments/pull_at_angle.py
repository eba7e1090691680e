"""Pulling at an angle (paper Sec. III, Fig. PullAtAngle), in memory: packs in, a frozen
:class:`PullAtAngleResult` out.

Unit point forces at each of ``settings.angles`` on the same ``"surface"`` beads
(:mod:`isostatic.forcing`) of every pack (draws from ``derive_rng(config seed, "null_stress",
"pull_at_angle", point id, pack index)``); G_y ``response.depth`` below. The two cone positions
at each angle are the maxima of |mean G_y| on either side of the source after a Gaussian running
mean of standard deviation ``settings.peak_smoothing``, outside ``|x| <= settings.peak_window``
(the forced bead's near field) (:func:`~isostatic.observables.stress_maps.side_peaks`). Their
uncertainties and covariances across angles come from ``settings.bootstrap`` resamples of the
packs (:func:`isostatic.resampling.bootstrap`; all angles resampled together: the estimates share
packs and beads). The test of Fig. PullAtAngle: ``chi^2`` of each cone's positions against one
constant with the full bootstrap covariance plus the bin quantisation h^2/12 on the diagonal
(:func:`~isostatic.observables.stress_maps.constant_chi2`), dof = A - 1.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.forcing import ResponseSettings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import common_x_range
from isostatic.observables.stress_maps import (
    angle_profiles,
    cone_height_ratio,
    constant_chi2,
    side_peaks,
    smooth_profile,
)
from isostatic.resampling import bootstrap
from isostatic.seeding import derive_rng

from . import serial_map
from .null_stress import PAPER, NullStressSettings, choose_beads

__all__ = ["ERROR_UNIT", "PullAtAngleResult", "pull_at_angle", "pull_task"]

#: The resampling unit of the cone-position and height-ratio errors.
ERROR_UNIT = "packs"


@dataclasses.dataclass(frozen=True)
class PullAtAngleResult:
    """What :func:`pull_at_angle` measured.

    Attributes
    ----------
    x : ndarray, shape (nbins,)
        Bin centres relative to the forcing bead (mean diameters).
    mean, sem : ndarray, shape (A, nbins)
        Mean G_y per angle (per unit force) and its standard error over realisations.
    peaks, peak_errors : ndarray, shape (A, 2)
        Left and right cone positions and their bootstrap errors over packs.
    record : dict
        The JSON record (without the workflow's provenance and timings).
    failures : list of str
        The packs whose profiles failed.
    """

    x: np.ndarray
    mean: np.ndarray
    sem: np.ndarray
    peaks: np.ndarray
    peak_errors: np.ndarray
    record: dict[str, Any]
    failures: list[str]


def pull_task(network, beads, angles, rs: ResponseSettings, x_range) -> dict[str, Any]:
    """One pack: G profiles at every angle (sums over the pack's realisations of G_y)."""
    try:
        prof = angle_profiles(
            network,
            beads,
            angles,
            depth=rs.depth,
            bin_width=rs.bin_width,
            strip_height=rs.strip_height,
            x_range=x_range,
        )
    except IsostaticError as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    return {
        "sum": prof[..., 1].sum(axis=1),
        "sumsq": (prof[..., 1] ** 2).sum(axis=1),
        "n": int(prof.shape[1]),
    }


def _profiles(networks, s, response, seed, point_id, map_fn):
    """Per-pack G_y sums (P, A, nbins), sums of squares, realisation counts (P,), bin centres,
    and the failures."""
    rule = dataclasses.replace(response, forcings=s.forcings_per_pack, rule="surface")
    x_range = common_x_range(networks, response.bin_width)
    beads = [
        choose_beads(
            forcing_candidates(n, rule), s.forcings_per_pack, seed, "pull_at_angle", point_id, i
        )
        for i, n in enumerate(networks)
    ]
    args = [
        (n, b, s.angles, response, x_range) for n, b in zip(networks, beads, strict=True) if len(b)
    ]
    res = map_fn(pull_task, args)
    bad = [r["error"] for r in res if "error" in r]
    good = [r for r in res if "error" not in r]
    if not good:
        raise IsostaticError(f"pull_at_angle: every pack failed, e.g. {bad[:2]}")
    sums = np.stack([r["sum"] for r in good])
    sumsq = np.stack([r["sumsq"] for r in good])
    counts = np.array([r["n"] for r in good], dtype=np.float64)
    edges = np.linspace(x_range[0], x_range[1], sums.shape[-1] + 1)
    return sums, sumsq, counts, 0.5 * (edges[:-1] + edges[1:]), bad


def _rows(s, peaks, err, x, mean, ratio, ratio_err, c0) -> list[dict[str, Any]]:
    return [
        {
            "angle": float(angle),
            "x_left": float(peaks[a, 0]),
            "x_left_error": float(err[a, 0]),
            "x_right": float(peaks[a, 1]),
            "x_right_error": float(err[a, 1]),
            "G_y_left": float(np.interp(peaks[a, 0], x, mean[a])),
            "G_y_right": float(np.interp(peaks[a, 1], x, mean[a])),
            "height_ratio_left_right": float(ratio[a]),
            "height_ratio_error": float(ratio_err[a]),
            "height_ratio_null_stress": cone_height_ratio(angle, c0),
        }
        for a, angle in enumerate(s.angles)
    ]


def _constancy_tests(samples: np.ndarray, peaks: np.ndarray, bin_width: float) -> dict:
    """chi^2 of each cone's positions against one constant (module docstring)."""
    finite = np.isfinite(samples).reshape(samples.shape[0], -1).all(axis=1)
    boot = samples[finite]
    n_angles = peaks.shape[0]
    tests = {}
    for side, name in ((0, "left"), (1, "right")):
        cov = np.cov(boot[:, :, side], rowvar=False, ddof=1)
        # A peak that sits on the same bin in every resample has zero variance: the bin
        # quantisation (h^2 / 12) is the floor of any position error.
        cov = cov + np.eye(n_angles) * (bin_width**2 / 12.0)
        tests[name] = dataclasses.asdict(constant_chi2(peaks[:, side], cov))
    return tests


def pull_at_angle(
    networks: Sequence[ContactNetwork],
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    point_id: str,
    map_fn: Callable[[Callable, Sequence[tuple]], list] = serial_map,
) -> PullAtAngleResult:
    """Fig. PullAtAngle on packs in memory (module docstring).

    Parameters
    ----------
    networks : sequence of ContactNetwork
        The sequential point's packs (the first ``settings.packs`` are used).
    settings, response : NullStressSettings, ResponseSettings
    seed : int
        The config seed.
    point_id : str
        The sequential point's id (identity of the random draws).
    map_fn : callable
        ``map_fn(func, arguments) -> list``, one task per pack.

    Raises
    ------
    InsufficientDataError
        Fewer than 2 packs with profiles (no bootstrap over packs).
    """
    s = settings
    nets = list(networks if s.packs is None else networks[: s.packs])
    sums, sumsq, counts, x, bad = _profiles(nets, s, response, seed, point_id, map_fn)
    n_tot = counts.sum()
    mean = sums.sum(axis=0) / n_tot
    sem = np.sqrt(np.clip(sumsq.sum(axis=0) / n_tot - mean**2, 0, None) / max(n_tot - 1, 1))
    n_angles = len(s.angles)

    def peaks_of(units: np.ndarray) -> np.ndarray:
        m = sums[units].sum(axis=0) / counts[units].sum()
        return np.array(
            [
                side_peaks(m[a], x, s.peak_window, smoothing=s.peak_smoothing)
                for a in range(n_angles)
            ]
        )

    rng = derive_rng(seed, "null_stress", "pull_at_angle_bootstrap", point_id)
    peak_boot = bootstrap(peaks_of, len(counts), unit=ERROR_UNIT, n_resamples=s.bootstrap, rng=rng)
    peaks, err = peak_boot.estimate, peak_boot.error
    # Relative cone heights: the smoothed profiles read at the theta = 0 cone positions,
    # against the null-stress prediction with c from those positions.
    x0 = peaks[0]
    c0 = 0.5 * (abs(x0[0]) + x0[1]) / response.depth

    def heights(units: np.ndarray) -> np.ndarray:
        m = sums[units].sum(axis=0) / counts[units].sum()
        sm = [smooth_profile(m[a], x, s.peak_smoothing) for a in range(n_angles)]
        return np.array([np.interp(x0[0], x, p) / np.interp(x0[1], x, p) for p in sm])

    ratio_boot = bootstrap(heights, len(counts), unit=ERROR_UNIT, n_resamples=s.bootstrap, rng=rng)
    tests = _constancy_tests(peak_boot.samples, peaks, response.bin_width)
    record = {
        "point": point_id,
        "depth": response.depth,
        "bin_width": float(x[1] - x[0]),
        "angles": list(s.angles),
        "n_packs": len(counts),
        "n_failed_packs": len(bad),
        "n_realisations_per_angle": int(n_tot),
        "n_bootstrap": s.bootstrap,
        "error_unit": ERROR_UNIT,
        "n_bootstrap_failed": {"peaks": peak_boot.n_failed, "height_ratio": ratio_boot.n_failed},
        "peaks": _rows(s, peaks, err, x, mean, ratio_boot.estimate, ratio_boot.error, c0),
        "constancy_test": tests,
        "positions_agree_across_angles": all(t["p_value"] > 0.05 for t in tests.values()),
        "speed_of_light_theta0": c0,
        "height_ratio_rule": "G_y(left) / G_y(right) of the smoothed mean profile at the "
        "theta = 0 cone positions; null-stress prediction cone_height_ratio(theta, c) with c "
        "= mean |x_peak| / depth at theta = 0",
        "peak_smoothing": s.peak_smoothing,
        "peak_window": s.peak_window,
        "test_rule": "chi^2 of the A peak positions of each cone against their GLS constant, "
        "covariance from the joint bootstrap over packs plus the bin quantisation h^2/12 on "
        "the diagonal; agree when p > 0.05 for both cones",
        "x": x,
        "mean_G_y": mean,
        "sem_G_y": sem,
        "paper": {
            "realisations": PAPER["pull_at_angle_realisations"],
            "statement": PAPER["pull_at_angle"],
        },
    }
    return PullAtAngleResult(x, mean, sem, peaks, err, record, bad)
