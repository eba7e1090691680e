"""Figures of the response analysis (matplotlib, Agg backend, PNG).

Every function takes plain arrays (as read from the stores) and a path, writes one PNG and returns
the path. Axes carry units: lengths in mean bead diameters, G per unit applied force.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

__all__ = ["plot_light_cone", "plot_noise_function", "plot_profile"]


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig, path: str | os.PathLike) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    _pyplot().close(fig)
    return path


def plot_profile(
    x: np.ndarray,
    mean: np.ndarray,
    sem: np.ndarray,
    depth: float,
    path: str | os.PathLike,
    *,
    title: str,
    n_realisations: int,
    peaks: Sequence[float] = (),
    peak_label: str = "",
    paper_angle: float | None = None,
) -> Path:
    """Averaged response ``-G_y`` against ``x / depth`` with its standard error band.

    Parameters
    ----------
    x : ndarray (nbins,)
        Bin centres relative to the forcing point (mean diameters).
    mean, sem : ndarray (nbins,)
        Mean G_y and its standard error (per unit force per mean diameter).
    depth : float
        Depth of the line below the forcing point (mean diameters).
    peaks : sequence of float
        x positions (mean diameters) of fitted peaks, drawn as dashed lines.
    paper_angle : float, optional
        Light-cone angle of the paper (degrees), drawn as dotted lines at ``+-tan``.
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    u = np.asarray(x) / depth
    y = -np.asarray(mean)
    e = np.asarray(sem)
    ax.fill_between(u, y - e, y + e, color="C0", alpha=0.3, lw=0, label="standard error")
    ax.plot(u, y, "o-", color="C0", ms=3, lw=1.2, label=f"mean of {n_realisations} realisations")
    for k, p in enumerate(peaks):
        if math.isfinite(p):
            ax.axvline(p / depth, color="C3", ls="--", lw=1, label=peak_label if k == 0 else None)
    if paper_angle is not None and math.isfinite(paper_angle):
        t = math.tan(math.radians(paper_angle))
        ax.axvline(-t, color="k", ls=":", lw=1, label=f"paper: phi = {paper_angle:g} deg")
        ax.axvline(t, color="k", ls=":", lw=1)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("x / depth  (horizontal offset from the forcing point / depth)")
    ax.set_ylabel(r"$-G_y$ (per unit force per mean diameter)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper right")
    fig.tight_layout()
    return _save(fig, path)


def plot_light_cone(
    x: np.ndarray,
    mean: np.ndarray,
    sem: np.ndarray,
    depth: float,
    cone,
    path: str | os.PathLike,
    *,
    title: str,
    paper_phi: float | None = None,
) -> Path:
    """:func:`plot_profile` with the fitted light-cone peaks of a
    :class:`~isostatic.observables.light_cone.LightCone` (or None when no fit was possible)."""
    if cone is None:
        peaks, label = (), ""
    elif cone.status == "two_peaks":
        peaks = (cone.x_left, cone.x_right)
        label = f"fitted peaks: phi = {cone.phi:.1f} +- {cone.phi_error:.1f} deg"
    else:
        t = depth * math.tan(math.radians(cone.phi))
        peaks = (t,) if t == 0 else (-t, t)
        label = f"single peak: phi = {cone.phi:.1f} +- {cone.phi_error:.1f} deg"
    n = cone.n_realisations if cone is not None else 0
    return plot_profile(
        x, mean, sem, depth, path, title=title, n_realisations=n, peaks=peaks,
        peak_label=label, paper_angle=paper_phi,
    )  # fmt: skip


def plot_noise_function(
    curves: Sequence[tuple[str, object]],
    path: str | os.PathLike,
    *,
    title: str = "Noise function of the averaged response",
) -> Path:
    """c(N_R) with error bars (standard deviation over random splits), log-log.

    Parameters
    ----------
    curves : sequence of (label, NoiseFunction)
        Each drawn with its own marker; a dotted ``N_R^-1/2`` guide goes through the first point
        of the first curve whose label contains "sequential" (else the first curve).
    """
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.0, 4.4))
    guide = None
    for k, (label, nf) in enumerate(curves):
        n = np.asarray(nf.n_realisations, dtype=float)
        n_splits = np.asarray(nf.values).shape[1]
        ax.errorbar(
            n, nf.mean, yerr=nf.std, fmt="os^vD"[k % 5] + "-", capsize=3, ms=5, lw=1,
            label=f"{label} ({n_splits} splits)",
        )  # fmt: skip
        if guide is None or ("sequential" in label and "sequential" not in guide[0]):
            guide = (label, n, nf.mean)
    if guide is not None and guide[1].size:
        n = guide[1]
        ax.plot(n, guide[2][0] * np.sqrt(n[0] / n), "k:", lw=1, label=r"$\propto N_R^{-1/2}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$N_R$ (realisations per half)")
    ax.set_ylabel(r"noise function $c(N_R)$ (dimensionless)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return _save(fig, path)
