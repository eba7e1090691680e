"""Figures of the averaged response G (paper Figs. AveragingResponses and PullAtAngle: the light
cone; Fig. NoiseFunction; Fig. HardTopResponse).

* :func:`plot_profile`: averaged ``-G_y`` against ``x / depth`` with its standard-error band
  (Fig. AveragingResponses b);
* :func:`plot_light_cone`: the same with the fitted light-cone peaks and the paper's angle;
* :func:`plot_noise_function`: the noise function c(N_R) of several ensembles, log-log
  (Fig. NoiseFunction);
* :func:`plot_hard_top`: two panels, responses with a hard ceiling (each normalised to its
  maximum) and with a free top (Fig. HardTopResponse).

Lengths in mean bead diameters, G per unit applied force per mean diameter.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels

__all__ = [
    "ProfileCurve",
    "plot_hard_top",
    "plot_light_cone",
    "plot_noise_function",
    "plot_profile",
]

_NO_REALISATION = "no realisation:\npack too small for this depth"


def _g_y(values, nbins: int, name: str) -> np.ndarray:
    """The G_y profile of ``values``: (nbins,) as it is, (nbins, 2) its second column."""
    arr = np.asarray(values, dtype=float)
    if arr.ndim == 2 and arr.shape == (nbins, 2):
        return arr[:, 1]
    if arr.shape != (nbins,):
        raise ValueError(
            f"{name} must have shape ({nbins},) or ({nbins}, 2) (G_x, G_y per bin); got {arr.shape}"
        )
    return arr


def plot_profile(
    x: np.ndarray,
    mean: np.ndarray,
    sem: np.ndarray,
    depth: float,
    *,
    n_realisations: int,
    peaks: Sequence[float] = (),
    peak_label: str = "",
    paper_angle: float | None = None,
    title: str | None = None,
    ax: Axes | None = None,
) -> Axes:
    """Averaged response ``-G_y`` against ``x / depth`` with its standard error band.

    Parameters
    ----------
    x : ndarray (nbins,)
        Bin centres relative to the forcing point (mean diameters).
    mean, sem : ndarray (nbins,) or (nbins, 2)
        Mean G_y and its standard error (per unit force per mean diameter); a (nbins, 2) array
        (G_x, G_y per bin, as the response stores and ``open_responses`` hold them) is reduced
        to its G_y column. The line drawn is ``(x / depth, -mean)``.
    depth : float
        Depth of the line below the forcing point (mean diameters).
    n_realisations : int
        Realisations in the mean (for the legend).
    peaks : sequence of float
        x positions (mean diameters) of fitted peaks, drawn as dashed lines (non-finite ones
        are skipped).
    peak_label : str
        Legend entry of the peak lines.
    paper_angle : float, optional
        Light-cone angle of the paper (degrees), drawn as dotted lines at ``x / depth = +-tan``.
    title : str, optional
    ax : Axes, optional
        Axes to draw into; a new figure when None.

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6.4, 4.2), name="plot_profile")[0, 0]
    u = np.asarray(x, dtype=float) / depth
    y = -_g_y(mean, u.size, "mean")
    e = _g_y(sem, u.size, "sem")
    ax.fill_between(u, y - e, y + e, color="C0", alpha=0.3, lw=0, label="standard error")
    ax.plot(u, y, "o-", color="C0", ms=3, lw=1.2, label=f"mean of {n_realisations} realisations")
    first = True
    for p in peaks:
        if math.isfinite(p):
            ax.axvline(p / depth, color="C3", ls="--", lw=1, label=peak_label if first else None)
            first = False
    if paper_angle is not None and math.isfinite(paper_angle):
        t = math.tan(math.radians(paper_angle))
        ax.axvline(-t, color="k", ls=":", lw=1, label=f"paper: $\\phi$ = {paper_angle:g} deg")
        ax.axvline(t, color="k", ls=":", lw=1)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("x / depth  (horizontal offset from the forcing point / depth)")
    ax.set_ylabel(r"$-G_y$ (per unit force per mean diameter)")
    if title:
        ax.set_title(title, fontsize=10)
    # Head room for a two-column legend above the curve, whose peaks sit left and right.
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + 0.3 * (hi - lo))
    ax.legend(fontsize=8, loc="upper center", ncol=2)
    return ax


def plot_light_cone(
    x: np.ndarray,
    mean: np.ndarray,
    sem: np.ndarray,
    depth: float,
    cone: Any,
    *,
    title: str | None = None,
    paper_phi: float | None = None,
    estimator: str | None = None,
    error_unit: str | None = None,
    max_error: float | None = None,
    headline: Mapping[str, Any] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """:func:`plot_profile` with the fitted peaks of a light-cone fit.

    Parameters
    ----------
    x, mean, sem, depth
        As in :func:`plot_profile`.
    cone : LightCone or None
        A :class:`~isostatic.observables.light_cone.LightCone` (its ``status``, ``phi``,
        ``phi_error`` in degrees, ``x_left``/``x_right`` in mean diameters, ``n_realisations``),
        or None when no fit was possible (no peak lines, 0 realisations in the legend).
    paper_phi : float, optional
        The paper's light-cone angle (degrees).
    estimator : str, optional
        Name of the estimator of ``cone.phi`` (e.g. "depth-5 mean-profile peak"), printed in
        the legend: two estimators of one ensemble can differ by many degrees.
    error_unit : str, optional
        Resampling unit of ``cone.phi_error`` (e.g. "packs"), printed in the legend.
    max_error : float, optional
        A cone whose ``phi_error`` (degrees) exceeds this is not a resolved cone: its lines are
        labelled as the profile's largest excursions, "unresolved", not as fitted peaks.
    headline : mapping, optional
        The table's headline phi: ``estimator``, ``phi_deg``, ``phi_err_deg`` (degrees) and
        ``resolved`` (as :class:`~isostatic.experiments.angle_table.LightConeFigure`
        gives it), added to the legend (with "unresolved" when not resolved), so the figure
        states the number the table reports beside the paper's estimator it draws.
    """
    # The estimator and the error unit on a second line: one line overflows the axes.
    parts = [p for p in (estimator, f"error over {error_unit}" if error_unit else "") if p]
    unit = ("\n(" + ", ".join(parts) + ")") if parts else ""
    if cone is None:
        peaks, label = (), ""
    else:
        if cone.status == "two_peaks":
            peaks, what = (cone.x_left, cone.x_right), "fitted peaks"
        else:
            t = depth * math.tan(math.radians(cone.phi))
            peaks, what = ((t,) if t == 0 else (-t, t)), "single peak"
        if max_error is not None and not cone.phi_error <= max_error:
            what = f"largest excursions (unresolved: error > {max_error:g} deg)"
        label = f"{what}: $\\phi$ = {cone.phi:.1f} $\\pm$ {cone.phi_error:.1f} deg{unit}"
    n = cone.n_realisations if cone is not None else 0
    ax = plot_profile(
        x, mean, sem, depth, n_realisations=n, peaks=peaks, peak_label=label,
        paper_angle=paper_phi, title=title, ax=ax,
    )  # fmt: skip
    if headline is not None:
        name, phi, err = headline["estimator"], headline["phi_deg"], headline["phi_err_deg"]
        flag = "" if headline["resolved"] else ", unresolved"
        ax.plot([], [], " ", label=f"headline: $\\phi$ = {phi:.1f} $\\pm$ {err:.1f} deg{flag}"
                                   f"\n({name})")  # fmt: skip
        # Five entries do not fit above the curve: the legend goes below the axes, and the head
        # room plot_profile left for it is taken back.
        lo, top = ax.get_ylim()
        ax.set_ylim(lo, (top + 0.3 * lo) / 1.3)
        ax.legend(fontsize=8, loc="upper center", ncol=2, bbox_to_anchor=(0.5, -0.14))
    return ax


def plot_noise_function(
    curves: Sequence[tuple[str, Any]],
    *,
    title: str | None = "Noise function of the averaged response",
    ax: Axes | None = None,
) -> Axes:
    """c(N_R) with error bars (standard deviation over random splits), log-log
    (Fig. NoiseFunction).

    Parameters
    ----------
    curves : sequence of (label, NoiseFunction)
        :class:`~isostatic.observables.noise.NoiseFunction` objects (``n_realisations`` (k,),
        ``mean`` (k,), ``std`` (k,), ``values`` (k, n_splits)), each drawn with its own marker
        as the line ``(n_realisations, mean)``. A dotted ``N_R^-1/2`` guide goes through the
        first point of the first curve whose label contains "sequential" (else the first curve).
    title : str, optional
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6.0, 4.4), name="plot_noise_function")[0, 0]
    guide = None
    for k, (label, nf) in enumerate(curves):
        n = np.asarray(nf.n_realisations, dtype=float)
        n_splits = np.asarray(nf.values).shape[1]
        ax.errorbar(
            n, nf.mean, yerr=nf.std, fmt="os^vD"[k % 5] + "-", capsize=3, ms=5, lw=1,
            label=f"{label} ({n_splits} splits)",
        )  # fmt: skip
        if guide is None or ("sequential" in label and "sequential" not in guide[0]):
            guide = (label, n, np.asarray(nf.mean, dtype=float))
    if guide is not None and guide[1].size:
        n = guide[1]
        ax.plot(n, guide[2][0] * np.sqrt(n[0] / n), "k:", lw=1, label=r"$\propto N_R^{-1/2}$")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(r"$N_R$ (realisations per half)")
    ax.set_ylabel(r"noise function $c(N_R)$ (dimensionless)")
    if title:
        ax.set_title(title, fontsize=10)
    if curves:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no ensemble with two or more realisations", ha="center",
                va="center", transform=ax.transAxes)  # fmt: skip
    return ax


@dataclasses.dataclass(frozen=True)
class ProfileCurve:
    """One averaged response for :func:`plot_hard_top`.

    Attributes
    ----------
    label : str
        Legend text (the realisation count and Z are appended).
    x : ndarray (nbins,)
        Bin centres relative to the forcing point (mean diameters).
    mean, sem : ndarray (nbins,)
        Mean G_y over realisations and its standard error (per unit force per mean diameter).
    n_realisations : int
        0 for an experiment without realisation (drawn as a note instead of a line).
    coordination : float, optional
        Mean coordination Z = 2n/N of the prepared networks.
    """

    label: str
    x: np.ndarray
    mean: np.ndarray
    sem: np.ndarray
    n_realisations: int
    coordination: float | None = None


def _curve_label(c: ProfileCurve) -> str:
    z = f", Z = {c.coordination:.2f}" if c.coordination is not None else ""
    return f"{c.label}{z} ({c.n_realisations} realisations)"


def plot_hard_top(
    ceiling: Sequence[ProfileCurve],
    free_top: ProfileCurve | None,
    depth: float,
    *,
    title: str | None = None,
    axes: Sequence[Axes] | None = None,
) -> np.ndarray:
    """Responses with a hard ceiling and with a free top (Fig. HardTopResponse).

    Left panel: each curve of ``ceiling`` as ``(x / depth, -mean / max(-mean))`` (the paper's
    normalisation to the maximum) with its normalised standard-error band; right panel:
    ``free_top`` as ``(x / depth, -mean)`` on its own scale (its average does not converge and is
    far larger). Curves without realisations are named in a note instead.

    Parameters
    ----------
    ceiling : sequence of ProfileCurve
        Drawn in the colours C3, C2, C1, ... with markers o, s, ^.
    free_top : ProfileCurve or None
    depth : float
        Depth of the line below the forcing point (mean diameters).
    title : str, optional
        Figure title (set on the figure of the axes).
    axes : two Axes, optional
        Left and right panel; a new figure when None.

    Returns
    -------
    ndarray of Axes, shape (2,)
    """
    axes = panels(axes, 1, 2, figsize=(11.0, 4.2), name="plot_hard_top")[0]
    left, right = axes
    empty = []
    for k, c in enumerate(ceiling):
        if not c.n_realisations:
            empty.append(c.label)
            continue
        colour, style = ("C3", "C2", "C1", "C4")[k % 4], ("o-", "s--", "^-.", "v:")[k % 4]
        y = -np.asarray(c.mean, dtype=float)
        e = np.asarray(c.sem, dtype=float)
        peak = float(np.max(y))
        u = np.asarray(c.x, dtype=float) / depth
        left.fill_between(u, (y - e) / peak, (y + e) / peak, color=colour, alpha=0.2, lw=0)
        left.plot(u, y / peak, style, ms=3, color=colour, label=_curve_label(c))
    if empty:
        left.text(0.5, 0.5, f"{_NO_REALISATION}\n({', '.join(empty)})", ha="center",
                  va="center", transform=left.transAxes, fontsize=8)  # fmt: skip
    left.set_ylabel(r"$-G_y$ / its maximum (dimensionless)")
    left.set_title("hard ceiling (each curve normalised to its maximum)", fontsize=10)
    if free_top is not None and free_top.n_realisations:
        y = -np.asarray(free_top.mean, dtype=float)
        e = np.asarray(free_top.sem, dtype=float)
        u = np.asarray(free_top.x, dtype=float) / depth
        right.fill_between(u, y - e, y + e, color="C0", alpha=0.25, lw=0, label="standard error")
        right.plot(u, y, "o-", ms=3, color="C0", label=_curve_label(free_top))
    else:
        right.text(0.5, 0.5, _NO_REALISATION, ha="center", va="center",
                   transform=right.transAxes)  # fmt: skip
    right.set_ylabel(r"$-G_y$ (per unit force per mean diameter)")
    right.set_title("free top (no ceiling)", fontsize=10)
    for ax in axes:
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_xlabel("x / depth  (offset from the forcing point / depth)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    if title:
        left.figure.suptitle(title, fontsize=10)
    return axes
