"""Summaries of a realisation-averaged response profile (paper Fig. HardTopResponse): the mean
G_y with its standard error, its peak, the fraction of the line integral within one depth of the
forcing point."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["mean_profile", "profile_summary"]


def mean_profile(profiles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of G_y over realisations.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins, 2)

    Returns
    -------
    mean, sem : ndarray, shape (nbins,)
        NaN for no realisation; the error is 0 for one realisation.
    """
    g = np.asarray(profiles)[:, :, 1]
    if g.shape[0] == 0:
        nb = g.shape[1]
        return np.full(nb, np.nan), np.full(nb, np.nan)
    sem = g.std(axis=0, ddof=1) / math.sqrt(g.shape[0]) if g.shape[0] > 1 else 0 * g[0]
    return g.mean(axis=0), sem


def profile_summary(responses: Mapping[str, Any], depth: float) -> dict[str, Any]:
    """Peak position and height of the averaged ``-G_y``, the fraction of its sum within one
    depth of the forcing point, the mean cluster size and the largest residual (empty for no
    realisation). Lengths in mean diameters."""
    r = int(np.asarray(responses["profiles"]).shape[0])
    if not r:
        return {}
    mean, _ = mean_profile(responses["profiles"])
    x = np.asarray(responses["bin_centres"])
    k = int(np.argmax(-mean))
    total = float(-mean.sum())
    near = float(-mean[np.abs(x) <= depth].sum())
    return {
        "peak_x": float(x[k]),
        "peak_value": float(-mean[k]),
        "fraction_within_one_depth": near / total if total else math.nan,
        "mean_cluster_beads": float(np.mean(responses["cluster_beads"])),
        "max_residual": float(np.max(responses["residual"])),
    }
