"""Densities of states of D = M M^T (paper Figs. HardTopDoS and CompareDensityOfStates).

:func:`plot_density_of_states` draws three panels from the record of
:func:`isostatic.experiments.density_of_states.spectra_summary`: floor only against floor + hard
ceiling (Fig. HardTopDoS), isostatic against hyperstatic with a hard ceiling (Fig.
CompareDensityOfStates), both on linear frequency bins whose first bin holds the zero modes, and
all three networks on logarithmic bins of the non-zero modes (the low-frequency onset).
Frequencies in units of sqrt(k / m) (unit spring constant and bead mass).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels

__all__ = ["plot_density_of_states"]


def plot_density_of_states(
    summary: Mapping[str, Any],
    *,
    title: str | None = None,
    axes: Sequence[Axes] | None = None,
) -> np.ndarray:
    """Three panels: floor vs floor + ceiling, isostatic vs hyperstatic (linear bins, zero
    modes in the first bin), and all three on logarithmic bins of the non-zero modes.

    Parameters
    ----------
    summary : mapping
        The record of :func:`~isostatic.experiments.density_of_states.spectra_summary`:
        ``bin_edges`` (nbins+1,) and ``log_bin_edges`` (nlog+1,) in sqrt(k/m),
        ``onset_fit_range`` (lo, hi), and ``variants``, a mapping from ``"floor"``,
        ``"ceiling"``, ``"hyperstatic_ceiling"`` to entries with ``density``,
        ``density_sem`` (nbins,), ``log_density``, ``log_density_sem`` (nlog,) (fraction of the
        2N modes per unit omega), ``coordination`` (per pack), ``zero_modes_mean`` and
        ``onset_exponent``. Each variant is drawn as the line (bin centres, density);
        logarithmic bins with zero density are left out (log axis).
    title : str, optional
        Figure title (set on the figure of the axes).
    axes : three Axes, optional
        A new figure when None.

    Returns
    -------
    ndarray of Axes, shape (3,)
    """
    axes = panels(axes, 1, 3, figsize=(16.0, 5.0), name="plot_density_of_states")[0]
    edges = np.asarray(summary["bin_edges"])
    centres = 0.5 * (edges[:-1] + edges[1:])
    log_edges = np.asarray(summary["log_bin_edges"])
    log_centres = np.sqrt(log_edges[:-1] * log_edges[1:])
    styles = {
        "floor": ("C0", "o-", "isostatic, floor only"),
        "ceiling": ("C3", "s-", "isostatic, floor + ceiling"),
        "hyperstatic_ceiling": ("C2", "^-", "hyperstatic, floor + ceiling"),
    }
    var = summary["variants"]

    def draw(ax, names, log=False):
        top = 0.0
        for v in names:
            if v not in var:
                continue
            e = var[v]
            colour, style, name = styles.get(v, ("k", "o-", v))
            x = log_centres if log else centres
            y = np.asarray(e["log_density" if log else "density"], dtype=float)
            err = np.asarray(e["log_density_sem" if log else "density_sem"], dtype=float)
            label = f"{name}: Z = {np.mean(e['coordination']):.2f}"
            if not log:
                label += f", {e['zero_modes_mean']:.1f} zero modes/pack"
            else:
                label += f", fit a = {e['onset_exponent']:.2f}"
            if log:
                keep = y > 0
                x, y, err = x[keep], y[keep], err[keep]
            ax.errorbar(x, y, yerr=np.nan_to_num(err), fmt=style, ms=3, lw=1, capsize=2,
                        color=colour, label=label)  # fmt: skip
            top = max(top, float(np.max(y + np.nan_to_num(err)))) if y.size else top
        return top

    for ax, names, name in (
        (axes[0], ("floor", "ceiling"), "before / after the hard ceiling"),
        (axes[1], ("ceiling", "hyperstatic_ceiling"), "isostatic vs hyperstatic"),
    ):
        top = draw(ax, names)
        ax.set_xlim(0, edges[-1])
        ax.set_ylim(0, 1.35 * top)
        ax.set_title(f"{name} (first bin: zero modes)", fontsize=10)
        ax.legend(fontsize=8, loc="upper left")
    draw(axes[2], ("floor", "ceiling", "hyperstatic_ceiling"), log=True)
    lo, hi = summary["onset_fit_range"]
    axes[2].axvspan(lo, hi, color="0.9", zorder=0, label=r"onset fit range, $D \sim \omega^a$")
    if "hyperstatic_ceiling" in var:
        y = np.asarray(var["hyperstatic_ceiling"]["log_density"], dtype=float)
        k = int(np.argmin(np.abs(log_centres - np.sqrt(lo * hi))))
        if y[k] > 0:
            axes[2].plot(log_centres, y[k] * log_centres / log_centres[k], "k:", lw=1,
                         label=r"$\propto\omega^{d-1}=\omega$ (d = 2)")  # fmt: skip
    axes[2].set_xscale("log")
    axes[2].set_yscale("log")
    axes[2].set_ylim(bottom=1e-3)
    axes[2].set_title("non-zero modes, logarithmic bins", fontsize=10)
    axes[2].legend(fontsize=8, loc="lower right")
    for ax in axes:
        ax.set_xlabel(r"$\omega$ (units of $\sqrt{k/m}$)")
        ax.set_ylabel(r"$D(\omega)$ (fraction of the 2N modes per unit $\omega$)")
    if title:
        axes[0].figure.suptitle(title, fontsize=10)
    return axes
