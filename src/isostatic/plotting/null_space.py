"""Null spaces of M created by a straight floor (paper Fig. HyperstaticNullVectors, right panel,
and Fig. NumberNullVectors a and b; Appendix B).

* :func:`plot_null_vector_decay`: mean |f| of unit-norm null vectors against height above the
  floor, per N, with the exponential fit of all N pooled (Fig. HyperstaticNullVectors, right);
* :func:`plot_null_dimension_scaling`: mean dim null M against sqrt(N) with the fit through the
  origin (Fig. NumberNullVectors a);
* :func:`plot_null_dimension_histograms`: distribution of dim null M per N against a Poisson law
  of the same mean (Fig. NumberNullVectors b).

The inputs are the result objects of :mod:`isostatic.observables.null_space`. Heights in mean
bead diameters d.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import MaxNLocator

from isostatic.observables.null_space import DecayProfile, DimensionStatistics
from isostatic.plotting._figure import panels

__all__ = [
    "plot_null_dimension_histograms",
    "plot_null_dimension_scaling",
    "plot_null_vector_decay",
]


def plot_null_vector_decay(
    profiles: Mapping[int, DecayProfile],
    pooled: DecayProfile | None = None,
    *,
    ax: Axes | None = None,
) -> Axes:
    """Mean |f| of unit-norm null vectors against height z above the floor, log y axis.

    Parameters
    ----------
    profiles : mapping N -> DecayProfile
        One set of error bars per N (``NullSpaceStatistics.profiles``), drawn as the points
        ``(centres, mean_abs)`` of the bins with ``counts > 0``, in increasing N.
    pooled : DecayProfile, optional
        The profile of all N pooled (``NullSpaceStatistics.profile``); its exponential fit
        ``A exp(-z / xi)``, when there is one, is drawn dashed over its ``fit_range``.
    ax : Axes, optional
        A new figure when None.

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(5.5, 4.0), name="plot_null_vector_decay")[0, 0]
    for n_beads, prof in sorted(profiles.items()):
        ok = np.asarray(prof.counts) > 0
        ax.errorbar(
            np.asarray(prof.centres)[ok],
            np.asarray(prof.mean_abs)[ok],
            yerr=np.asarray(prof.sem_abs)[ok],
            fmt="o",
            ms=3,
            capsize=2,
            label=f"N = {n_beads}",
        )
    fit = pooled.fit if pooled is not None else None
    if fit is not None:
        zz = np.linspace(*pooled.fit_range, 100)
        ax.plot(
            zz,
            fit.amplitude * np.exp(-zz / fit.decay_length),
            "k--",
            label=f"fit, all N: $\\xi$ = {fit.decay_length:.2f} $\\pm$ "
            f"{fit.decay_length_error_scaled:.2f} d",
        )
    ax.set_yscale("log")
    ax.set_xlabel("height above floor z (mean bead diameters d)")
    ax.set_ylabel("mean |f| of unit-norm null vectors")
    ax.set_title("Null vectors of M with a straight floor")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return ax


def plot_null_dimension_scaling(dimensions: DimensionStatistics, *, ax: Axes | None = None) -> Axes:
    """Mean dim null M against sqrt(N) with the fitted line through the origin.

    Parameters
    ----------
    dimensions : DimensionStatistics
        Drawn as the points ``(sqrt_n, mean_dimension)`` with ``sem_dimension`` error bars and
        the line ``slope * sqrt(N)``; the title gives alpha = dim / L_x over every floor.
    ax : Axes, optional
        A new figure when None.

    Returns
    -------
    Axes
    """
    d = dimensions
    ax = panels(ax, 1, 1, figsize=(5.0, 4.0), name="plot_null_dimension_scaling")[0, 0]
    ax.errorbar(
        d.sqrt_n, d.mean_dimension, yerr=d.sem_dimension, fmt="o", capsize=3,
        label="straight floors (mean $\\pm$ s.e.m.)",
    )  # fmt: skip
    xx = np.linspace(0, float(np.max(d.sqrt_n)) * 1.05, 50)
    ax.plot(
        xx,
        d.slope * xx,
        "k--",
        label=f"dim = ({d.slope:.3f} $\\pm$ {d.slope_error:.3f}) $\\sqrt{{N}}$",
    )
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    ax.set_xlabel(r"$\sqrt{N}$ (N beads)")
    ax.set_ylabel("mean dim null M")
    ax.set_title(
        f"$\\alpha$ = dim / $L_x$ = {d.alpha_all:.3f} $\\pm$ {d.sem_alpha_all:.3f} per d",
        fontsize=10,
    )
    ax.legend(fontsize=8)
    return ax


def plot_null_dimension_histograms(
    dimensions: DimensionStatistics, *, ax: Axes | None = None
) -> Axes:
    """Observed probability of each dim null M per N against the Poisson law of the same mean.

    Parameters
    ----------
    dimensions : DimensionStatistics
        Each ``poisson`` fit (one per N, colours C0, C1, ...) is drawn as the points
        ``(values, observed)`` and the line ``(values, expected)``.
    ax : Axes, optional
        A new figure when None.

    Returns
    -------
    Axes
    """
    d = dimensions
    ax = panels(ax, 1, 1, figsize=(5.5, 4.0), name="plot_null_dimension_histograms")[0, 0]
    for k, (n_beads, f) in enumerate(zip(d.n_beads, d.poisson, strict=True)):
        colour = f"C{k}"
        ax.plot(f.values, f.observed, "o", color=colour, label=f"N = {n_beads} (measured)")
        ax.plot(
            f.values, f.expected, "-", color=colour, alpha=0.7, label=f"Poisson, mean {f.mean:.2f}"
        )
    ax.xaxis.set_major_locator(MaxNLocator(integer=True))
    ax.set_ylim(bottom=0)
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi * 1.3)  # head room for the legend
    ax.set_xlabel("dim null M")
    ax.set_ylabel("probability")
    ax.set_title("Null-space dimensions of straight floors")
    ax.legend(fontsize=7, ncol=2, loc="upper right")
    return ax
