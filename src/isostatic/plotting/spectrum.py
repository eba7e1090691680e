"""Density of states of isotropic packs before and after the hard ceiling, and of their
hyperstatic versions (paper Sec. V, Figs. HardTopDoS and CompareDensityOfStates).

For each of the first ``n_packs`` packs of an isotropic ensemble store (store order, no random
choice) three networks are built with the boundary preparations of the response experiments
(:data:`~isostatic.floors.preparations.ISOTROPIC_PREPARE`):

``floor``
    the floor cut (:func:`~isostatic.floors.cuts.floor_cut` at y = 0): 2N rows, the floor-cut
    zero modes (floppy modes, dim null M^T) included;
``ceiling``
    floor cut + hard ceiling (:func:`~isostatic.floors.cuts.hard_ceiling`): the boundary beads
    lose their rows, which removes the zero modes;
``hyperstatic_ceiling``
    floor cut + contacts between all nearest-neighbour pairs
    (:func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts`, factor
    :data:`~isostatic.floors.preparations.HYPERSTATIC_FACTOR`, Z ~ 5.7) + hard ceiling.

The eigenvalues of D = M M^T come from :func:`~isostatic.observables.spectrum.density_of_states` (dense SVD
of M, exact zero-mode rule). Every pack and network is histogrammed on common linear frequency
bins ``[0, omega_max]`` (omega_max the largest frequency of all of them) so that the zero modes
fall in the first bin, as in the paper, and on logarithmic bins of the non-zero frequencies
(for the low-frequency onset). Per-pack densities ``counts / (2N d_omega)`` are averaged over
packs with equal weight; the error is the standard error over packs. Frequencies are in units of
sqrt(k / m) with unit spring constant k and unit bead mass m.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np


def _plot(summary: Mapping[str, Any], title: str, path: str | os.PathLike) -> Path:
    """Three panels: floor vs floor + ceiling, isostatic vs hyperstatic (linear bins, zero
    modes in the first bin), and all three on logarithmic bins of the non-zero modes."""
    from isostatic.plotting.response import _pyplot, _save

    plt = _pyplot()
    fig, axes = plt.subplots(1, 3, figsize=(16.0, 5.0))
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
    axes[2].axvspan(lo, hi, color="0.9", zorder=0, label="onset fit range, D ~ omega^a")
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
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return _save(fig, path)
