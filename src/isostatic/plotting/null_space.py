"""Null spaces of M created by a straight floor (paper Figs. HyperstaticNullVectors,
NumberNullVectors; Appendix B).

A doubly periodic isostatic pack cut by a straight floor (:func:`isostatic.floors.cuts.floor_cut`)
has states of self-stress, dim null M > 0, localised near the floor. For floors at several
heights (``spacing`` = 2 diameters apart, as in the paper) and several N this module computes

* the null vectors (orthonormal basis from :func:`isostatic.mechanics.rank.rank_analysis` with
  ``vectors=True``; each has unit L2 norm);
* the mean |f| of the null vectors' contact forces against the height of the contact point above
  the floor (mean over every basis vector of every floor and every contact in a height bin), with
  an exponential fit ``A exp(-z / xi)`` (paper: xi = 2-3 diameters). The mean |f| of a basis
  depends on the basis chosen within a null space of dimension > 1 (the SVD basis here, as any
  numerical code would produce); the root mean square |f|, which does not, is reported too;
* the mean null-space dimension against sqrt(N), the distribution of dimensions at each N against
  a Poisson law of the same mean, and the density ``alpha = dim / L_x`` per unit floor length
  (paper: about 0.3).

Heights above the floor are those of the contact points in the frame of ``floor_cut`` (floor at
``height``, pack running upward through the periodic y axis), in mean diameters, in
``[-r, L_y)``; contacts just below the floor, reached through y, sit near ``L_y``.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from isostatic.observables.null_space import NullSpaceStatistics

__all__ = ["plot_null_space"]


# --------------------------------------------------------------------------- figures and job
def plot_null_space(stats: NullSpaceStatistics, paths: Sequence[str | os.PathLike]) -> list[Path]:
    """Write the three figures (decay profile, mean dim vs sqrt N, histograms with Poisson).

    Parameters
    ----------
    paths : three paths
        PNG files for the decay profile, the dimension scaling and the histograms.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    paths = [Path(p) for p in paths]
    if len(paths) != 3:
        raise ValueError(f"plot_null_space needs 3 output paths; got {len(paths)}")
    for p in paths:
        p.parent.mkdir(parents=True, exist_ok=True)

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, prof in sorted(stats.profiles.items()):
        ok = prof.counts > 0
        ax.errorbar(
            prof.centres[ok],
            prof.mean_abs[ok],
            yerr=prof.sem_abs[ok],
            fmt="o",
            ms=3,
            capsize=2,
            label=f"N = {k}",
        )
    fit = stats.profile.fit
    if fit is not None:
        zz = np.linspace(*stats.profile.fit_range, 100)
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
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(paths[0], dpi=120)
    plt.close(fig)

    d = stats.dimensions
    fig, ax = plt.subplots(figsize=(5.0, 4.0))
    ax.errorbar(
        d.sqrt_n,
        d.mean_dimension,
        yerr=d.sem_dimension,
        fmt="o",
        capsize=3,
        label="straight floors",
    )
    xx = np.linspace(0, d.sqrt_n.max() * 1.05, 50)
    ax.plot(
        xx,
        d.slope * xx,
        "k--",
        label=f"dim = ({d.slope:.3f} $\\pm$ {d.slope_error:.3f}) $\\sqrt{{N}}$",
    )
    ax.set_xlabel(r"$\sqrt{N}$")
    ax.set_ylabel("mean dim null M")
    ax.set_title(f"alpha = dim / L = {d.alpha_all:.3f} $\\pm$ {d.sem_alpha_all:.3f} per d")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(paths[1], dpi=120)
    plt.close(fig)

    fig, ax = plt.subplots(figsize=(5.5, 4.0))
    for k, (n_beads, f) in enumerate(zip(d.n_beads, d.poisson, strict=True)):
        colour = f"C{k}"
        ax.plot(f.values, f.observed, "o", color=colour, label=f"N = {n_beads} (measured)")
        ax.plot(
            f.values, f.expected, "-", color=colour, alpha=0.7, label=f"Poisson, mean {f.mean:.2f}"
        )
    ax.set_xlabel("dim null M")
    ax.set_ylabel("probability")
    ax.set_title("Null-space dimensions of straight floors")
    ax.legend(fontsize=7, ncol=2)
    fig.tight_layout()
    fig.savefig(paths[2], dpi=120)
    plt.close(fig)
    return paths
