"""The noise function c(N_R) of several ensembles (paper Fig. NoiseFunction), each with its
log-log slope by the package's one estimator,
:func:`~isostatic.observables.noise.noise_slope` (weighted by the spread over splits, error
scaled by sqrt(chi^2/dof) when above 1)."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from isostatic.experiments.angle_table import noise_curve
from isostatic.observables.noise import NoiseFunction, noise_slope

__all__ = ["SLOPE_ESTIMATOR", "noise_record"]

#: How every noise-function slope the package reports is estimated.
SLOPE_ESTIMATOR = (
    "isostatic.observables.noise.noise_slope: weighted least squares of log c against log N_R, "
    "sigma(log c) = std(c) / mean(c) over splits, error scaled by sqrt(chi^2/dof) when above 1"
)


def noise_record(
    label: str, responses: Mapping[str, Any], seed: int, n_splits: int
) -> tuple[NoiseFunction | None, dict[str, Any]]:
    """c(N_R) of one ensemble's G_y profiles (powers of two up to R // 2) and its JSON record.

    Returns ``(noise function or None, record)``; the record holds ``n_realisations_total`` and,
    with a curve, ``N_R``, ``c_mean``, ``c_std`` and (3 or more usable N_R) ``log_log_slope``,
    ``log_log_slope_err``, ``log_log_slope_chi2_dof``.
    """
    nf = noise_curve(responses, seed, label, n_splits=n_splits)
    entry: dict[str, Any] = {
        "label": label,
        "n_realisations_total": int(np.asarray(responses["profiles"]).shape[0]),
    }
    if nf is None or not nf.n_realisations.size:
        return None, entry
    entry.update(N_R=nf.n_realisations.tolist(), c_mean=nf.mean.tolist(), c_std=nf.std.tolist())
    fit = noise_slope(nf)
    if np.isfinite(fit.slope):
        entry.update(log_log_slope=fit.slope, log_log_slope_err=fit.slope_error,
                     log_log_slope_chi2_dof=fit.chi2_dof)  # fmt: skip
    return nf, entry
