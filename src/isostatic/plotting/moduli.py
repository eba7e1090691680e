"""Effective moduli against pack size (paper Fig. ModulusDecay).

:func:`plot_moduli` draws the bulk modulus K, the shear modulus G of Eqn. IndividualModuli and
the shear-load modulus G_shear, each averaged per pack size (mean +- standard error over packs),
against N on log-log axes, with the power-law fits ``A N^-B`` and the paper's exponents in the
title. Moduli per unit spring constant k.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.ticker import FixedLocator, FormatStrFormatter, NullFormatter

from isostatic.plotting._figure import panels

__all__ = ["MODULUS_STYLES", "moduli_by_size", "plot_moduli"]

#: Colour, marker and legend name of each modulus, in drawing order.
MODULUS_STYLES = {
    "K": ("C0", "o", "K"),
    "G": ("C3", "s", "G (Eqn. IndividualModuli)"),
    "G_shear": ("C2", "^", "G (shear forcing)"),
}


def moduli_by_size(
    n_beads: np.ndarray, values: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mean and standard error of one modulus per pack size, as :func:`plot_moduli` draws them.

    Parameters
    ----------
    n_beads, values : ndarray (P,)
        Pack size and modulus of each pack (non-finite values are left out).

    Returns
    -------
    sizes, mean, sem : ndarray (S,)
        Sizes with at least one finite value and a positive mean (log axes), in increasing
        order; the standard error is 0 for a single pack.
    """
    n_beads = np.asarray(n_beads, dtype=float)
    values = np.asarray(values, dtype=float)
    xs, means, sems = [], [], []
    for s in np.unique(n_beads):
        v = values[(n_beads == s) & np.isfinite(values)]
        if v.size == 0 or v.mean() <= 0:
            continue
        xs.append(s)
        means.append(v.mean())
        sems.append(v.std(ddof=1) / math.sqrt(v.size) if v.size > 1 else 0.0)
    return np.array(xs), np.array(means), np.array(sems)


def plot_moduli(
    n_beads: np.ndarray,
    moduli: Mapping[str, np.ndarray],
    fits: Mapping[str, Mapping[str, Any]],
    *,
    paper: Mapping[str, Mapping[str, float]] | None = None,
    ax: Axes | None = None,
) -> Axes:
    """K, G and G_shear (mean +- s.e.m. per N) against N, log-log, with their power-law fits.

    Parameters
    ----------
    n_beads : ndarray (P,)
        The N of each pack (the sweep point's requested bead count).
    moduli : mapping name -> ndarray (P,)
        Per-pack moduli (per unit spring constant) under the keys of :data:`MODULUS_STYLES`
        (missing keys are skipped). Each is drawn as the points
        :func:`moduli_by_size` returns.
    fits : mapping name -> mapping
        Per modulus ``{"status": "ok", "A": .., "B": .., "B_err": ..}`` (the fit
        ``A N^-B``, drawn dashed over the range of N) or ``{"status": "failed", ...}``.
    paper : mapping, optional
        The paper's exponents, ``paper["K"]["B"]``, ``paper["K"]["B_err"]`` and the same for
        ``"G"``, shown in the title.
    ax : Axes, optional
        A new figure when None.

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(5.5, 4.2), name="plot_moduli")[0, 0]
    n_beads = np.asarray(n_beads, dtype=float)
    sizes = np.unique(n_beads)
    for key, (colour, marker, label) in MODULUS_STYLES.items():
        if key not in moduli:
            continue
        xs, means, sems = moduli_by_size(n_beads, moduli[key])
        if xs.size:
            ax.errorbar(xs, means, yerr=sems, fmt=marker, color=colour, capsize=3, label=label)
        f = fits.get(key, {})
        if f.get("status") == "ok" and sizes.size:
            grid = np.geomspace(sizes.min(), sizes.max(), 50)
            b_err = f.get("B_err")
            ax.plot(
                grid,
                f["A"] * grid ** -f["B"],
                "--",
                color=colour,
                label=f"{key} fit: B = {f['B']:.2f} ± {math.nan if b_err is None else b_err:.2f}",
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    if sizes.size:
        # The sizes themselves as ticks: a decade rarely holds more than one of them.
        ax.xaxis.set_major_locator(FixedLocator(sizes))
        ax.xaxis.set_major_formatter(FormatStrFormatter("%g"))
        ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_xlabel("number of beads N")
    ax.set_ylabel("modulus / spring constant k")
    counts = [int(np.count_nonzero(n_beads == s)) for s in sizes]
    lines = [
        f"packs per size: {', '.join(map(str, counts))} (mean ± s.e.m.); fit errors: bootstrap "
        "over packs, x sqrt(chi2/dof) when > 1"
    ]
    if paper is not None:
        lines.insert(
            0,
            f"paper: $B_K$ = {paper['K']['B']} ± {paper['K']['B_err']}, "
            f"$B_G$ = {paper['G']['B']} ± {paper['G']['B_err']}",
        )
    ax.set_title("\n".join(lines), fontsize=9)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7)
    return ax
