"""Contact-angle figures (paper Sec. VI): Figs. PeakedPofTheta, VeryBidisperseAngles, the P(theta)
panels of Fig. KagomeAngles, Fig. FixContactAngles and the progress of contact-swap runs.

* :func:`plot_p_theta`: end-resolved P(theta) on [0, 180] degrees of several ensembles;
* :func:`plot_size_resolved`: P(theta) of all contacts and of the small and large beads' ends;
* :func:`plot_kagome_angles`: P(theta) of the two kagome orientations above their light cones;
* :func:`plot_fix_contact_angles`: original, target and final folded P(theta) of one pack;
* :func:`plot_swap_progress`: acceptance rate and distance to the target against attempts.

Densities are per radian (as computed by :mod:`isostatic.observables.angles`); angles are drawn
in degrees.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels
from isostatic.plotting.response import plot_light_cone

__all__ = [
    "plot_fix_contact_angles",
    "plot_kagome_angles",
    "plot_p_theta",
    "plot_size_resolved",
    "plot_swap_progress",
]


def _steps(ax: Axes, edges: np.ndarray, density: np.ndarray, **style) -> None:
    deg = np.degrees(np.asarray(edges, dtype=float))
    ax.stairs(np.asarray(density, dtype=float), deg, **style)


def plot_p_theta(
    curves: Sequence[tuple[str, Any]],
    *,
    title: str | None = "Contact-angle distribution",
    marks: Sequence[float] = (45.0, 135.0),
    ax: Axes | None = None,
) -> Axes:
    """End-resolved P(theta) of several ensembles (paper Fig. PeakedPofTheta, right).

    Parameters
    ----------
    curves : sequence of (label, AngleDistribution)
        ``density`` (B,) per radian and ``edges`` (B+1,) in radians on [0, pi].
    marks : sequence of float
        Angles (degrees) drawn as dotted guides (the sequential packs' peaks near 45 and 135).
    title : str, optional
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6.0, 4.0), name="plot_p_theta")[0, 0]
    for k, (label, dist) in enumerate(curves):
        _steps(ax, dist.edges, dist.density, color=f"C{k}", lw=1.4, label=label)
    for m in marks:
        ax.axvline(m, color="0.5", ls=":", lw=0.8)
    ax.axhline(1.0 / np.pi, color="k", ls="--", lw=0.8, label=r"flat, $1/\pi$")
    ax.set_xlim(0, 180)
    ax.set_xticks(range(0, 181, 30))
    ax.set_xlabel(r"contact angle $\theta$ from the upward vertical (degrees)")
    ax.set_ylabel(r"$P(\theta)$ (per radian)")
    ax.set_ylim(bottom=0)
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return ax


def plot_size_resolved(
    dist: Any,
    *,
    title: str | None = None,
    ax: Axes | None = None,
) -> Axes:
    """P(theta) of all contacts and of the ends at small and at large beads
    (paper Fig. VeryBidisperseAngles).

    Parameters
    ----------
    dist : SizeResolvedAngles
        ``edges`` (B+1,) radians on [0, pi]; ``total``, ``small``, ``large`` (B,) per radian
        (``small + large == total``); ``fraction_large``.
    title : str, optional
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6.0, 4.0), name="plot_size_resolved")[0, 0]
    _steps(ax, dist.edges, dist.total, color="k", lw=1.6, label="all contacts")
    _steps(
        ax,
        dist.edges,
        dist.large,
        color="C3",
        lw=1.2,
        label=f"ends at large beads ({100 * dist.fraction_large:.0f} % of ends)",
    )
    _steps(
        ax,
        dist.edges,
        dist.small,
        color="C0",
        lw=1.2,
        label=f"ends at small beads ({100 * (1 - dist.fraction_large):.0f} % of ends)",
    )
    ax.set_xlim(0, 180)
    ax.set_xticks(range(0, 181, 30))
    ax.set_ylim(bottom=0)
    ax.set_xlabel(r"contact angle $\theta$ from the upward vertical (degrees)")
    ax.set_ylabel(r"$P(\theta)$ (per radian; the two classes sum to the total)")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return ax


def plot_kagome_angles(
    panels_data: Sequence[Mapping[str, Any]],
    *,
    axes: Any = None,
) -> np.ndarray:
    """P(theta) of each kagome orientation above its averaged response (paper Fig. KagomeAngles).

    Parameters
    ----------
    panels_data : sequence of mapping, one per orientation
        ``label`` (str); ``angles`` (AngleDistribution on [0, pi], per radian); ``mean_angle``
        (float, degrees, the folded <theta> of the non-horizontal, non-vertical contacts or
        NaN); ``x``, ``mean``, ``sem``, ``depth``, ``cone`` as for
        :func:`~isostatic.plotting.response.plot_light_cone` (``x`` None: no response, a note).
    axes : array of Axes (2, k), optional

    Returns
    -------
    ndarray of Axes, shape (2, k)
    """
    k = len(panels_data)
    grid = panels(axes, 2, max(k, 1), figsize=(5.0 * max(k, 1), 7.5), name="plot_kagome_angles")
    for col, data in enumerate(panels_data):
        top, bottom = grid[0, col], grid[1, col]
        _steps(
            top,
            data["angles"].edges,
            data["angles"].density,
            color="C0",
            lw=1.4,
            label=r"$P(\theta)$",
        )
        mean_angle = data.get("mean_angle", math.nan)
        if mean_angle is not None and math.isfinite(mean_angle):
            for a in (mean_angle, 180.0 - mean_angle):
                top.axvline(
                    a,
                    color="C3",
                    ls="--",
                    lw=1,
                    label=rf"$\langle\theta\rangle$ = {mean_angle:.1f} deg"
                    if a == mean_angle
                    else None,
                )
        top.set_xlim(0, 180)
        top.set_xticks(range(0, 181, 30))
        top.set_ylim(bottom=0)
        top.set_xlabel(r"contact angle $\theta$ from the upward vertical (degrees)")
        top.set_ylabel(r"$P(\theta)$ (per radian)")
        top.set_title(data["label"], fontsize=10)
        top.legend(fontsize=8)
        if data.get("x") is None:
            bottom.text(
                0.5, 0.5, "no response store", ha="center", va="center", transform=bottom.transAxes
            )
            continue
        plot_light_cone(
            data["x"],
            data["mean"],
            data["sem"],
            data["depth"],
            data["cone"],
            title=f"{data['label']}: response at depth {data['depth']:g}",
            ax=bottom,
        )
        if mean_angle is not None and math.isfinite(mean_angle):
            t = math.tan(math.radians(mean_angle))
            bottom.axvline(
                -t, color="C2", ls="-.", lw=1, label=r"$x/d = \pm\tan\langle\theta\rangle$"
            )
            bottom.axvline(t, color="C2", ls="-.", lw=1)
            bottom.legend(fontsize=7, loc="upper right")
    return grid


def plot_fix_contact_angles(
    edges: np.ndarray,
    original: np.ndarray,
    target: np.ndarray,
    final: np.ndarray,
    *,
    labels: Sequence[str] = ("original", "target", "final"),
    title: str | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Folded P(theta) of one pack before and after contact swaps, and the target
    (paper Fig. FixContactAngles).

    Parameters
    ----------
    edges : ndarray (B+1,)
        Bin edges on [0, pi/2] (radians).
    original, target, final : ndarray (B,)
        Densities per radian (each integrates to 1 over [0, pi/2]).
    labels : three str
        Legend entries.
    title : str, optional
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6.0, 4.0), name="plot_fix_contact_angles")[0, 0]
    _steps(ax, edges, original, color="C0", lw=1.4, label=labels[0])
    _steps(ax, edges, target, color="k", lw=1.2, ls="--", label=labels[1])
    _steps(ax, edges, final, color="C3", lw=1.6, label=labels[2])
    ax.set_xlim(0, 90)
    ax.set_xticks(range(0, 91, 15))
    ax.set_ylim(bottom=0)
    ax.set_xlabel(r"folded contact angle $\theta$ from the vertical (degrees)")
    ax.set_ylabel(r"$P(\theta)$ on $[0, \pi/2]$ (per radian)")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8)
    return ax


def plot_swap_progress(
    runs: Sequence[tuple[str, Mapping[str, Any]]],
    *,
    axes: Any = None,
) -> np.ndarray:
    """Acceptance rate and distance to the target during contact-swap runs.

    Parameters
    ----------
    runs : sequence of (label, mapping)
        Each mapping has ``accepted_at`` (A,) (attempt number of each accepted move),
        ``distance`` (A+1,) (rad^-1/2), ``stop_rate`` (float) and either ``window`` and
        ``attempts`` (the left panel then shows the accepted fraction of the last ``window``
        attempts, the stop rule's statistic) or ``curve_attempts`` (k,) and ``curve_rate`` (k,)
        (accepted fraction per block).
    axes : array of Axes (1, 2), optional

    Returns
    -------
    ndarray of Axes, shape (1, 2)
    """
    grid = panels(axes, 1, 2, figsize=(11.0, 4.0), name="plot_swap_progress")
    left, right = grid[0, 0], grid[0, 1]
    stop = None
    for k, (label, run) in enumerate(runs):
        colour = f"C{k % 10}"
        at = np.asarray(run["accepted_at"], dtype=float)
        window = run.get("window")
        if window:
            # The stop statistic itself: accepted fraction of the last `window` attempts.
            ends = np.arange(window, int(run["attempts"]) + 1, max(1, int(window) // 20))
            rate = (
                np.searchsorted(at, ends, side="right")
                - np.searchsorted(at, ends - window, side="right")
            ) / window
            left.plot(ends, rate, "-", color=colour, lw=1, label=label)
        else:
            left.plot(
                run["curve_attempts"], run["curve_rate"], "-", color=colour, lw=1, label=label
            )
        right.step(
            np.concatenate([[0], at]),
            run["distance"],
            where="post",
            color=colour,
            lw=1,
            label=label,
        )
        stop = run.get("stop_rate", stop)
    if stop is not None:
        left.axhline(stop, color="k", ls=":", lw=1, label=f"stop rate {stop:g}")
    left.set_yscale("log")
    left.set_xlabel("attempted moves")
    left.set_ylabel("accepted fraction of the last window of attempts")
    right.set_xlabel("attempted moves")
    right.set_ylabel(r"L2 distance to the target (rad$^{-1/2}$)")
    right.set_ylim(bottom=0)
    for a in (left, right):
        a.legend(fontsize=7)
    return grid
