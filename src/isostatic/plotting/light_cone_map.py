"""Map of the response G_y(x, depth) below the forcing point: the light cones at all depths.

:func:`plot_response_map` draws ``-G_y`` (compressive response to a downward force positive)
combined over realisations (mean or bin-wise median) as an image with x (offset from the forcing
point) across and depth down, and optionally the fitted cone lines ``x = +- depth tan(phi)`` of
:func:`~isostatic.observables.light_cone.light_cone_depths`. Lengths in mean bead diameters, G
per unit applied force per mean diameter.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels

__all__ = ["plot_response_map"]


def plot_response_map(
    depth_profiles: np.ndarray,
    bin_centres: np.ndarray,
    depths: Sequence[float] | np.ndarray,
    *,
    statistic: str = "mean",
    phi: float | None = None,
    paper_phi: float | None = None,
    phi_error: float | None = None,
    phi_label: str = "fit",
    title: str = "",
    ax: Axes | None = None,
) -> Axes:
    """Image of ``-G_y(x, depth)`` combined over realisations.

    Parameters
    ----------
    depth_profiles : ndarray, shape (R, D, nbins) or (R, D, nbins, 2)
        Profiles per realisation and depth (NaN rows: no profile at that depth); the last axis,
        when present, is (G_x, G_y).
    bin_centres : ndarray, shape (nbins,)
        x relative to the forcing point, equally spaced.
    depths : sequence of float, length D
        Depths (increasing), mean diameters.
    statistic : {"mean", "median"}
        Bin-wise combination over the realisations that have a profile at each depth.
    phi, paper_phi : float, optional
        Cone angles (degrees) drawn as lines through the forcing point: fitted (solid) and the
        paper's (dashed).
    phi_error : float, optional
        Error of ``phi`` (degrees), printed in the legend.
    phi_label : str
        Legend name of ``phi``: the estimator (e.g. "peak-vs-depth fit, mean profile, depths
        3-12, error over packs"), since two estimators of one ensemble can differ by many
        degrees.
    title : str
    ax : Axes, optional
        Drawn into; default a new figure.

    Returns
    -------
    Axes
        The image's colour scale is symmetric about 0 at the 99th percentile of ``|G_y|`` (its
        maximum when that percentile is 0); each depth row is a band of the height half-way to
        its neighbours. A median map that is zero in more than half of its cells says so on
        the figure, and a named estimator without a cone (``phi`` None or NaN) is listed in
        the legend as "no cone found".
    """
    arr = np.asarray(depth_profiles, dtype=np.float64)
    if arr.ndim == 4:
        arr = arr[..., 1]
    if arr.ndim != 3:
        raise ValueError(f"depth_profiles must have shape (R, D, nbins[, 2]); got {arr.shape}")
    x = np.asarray(bin_centres, dtype=np.float64)
    d = np.asarray(depths, dtype=np.float64).reshape(-1)
    if x.shape != (arr.shape[2],) or d.shape != (arr.shape[1],):
        raise ValueError(
            f"bin_centres ({x.shape}) and depths ({d.shape}) must match depth_profiles {arr.shape}"
        )
    if statistic not in ("mean", "median"):
        raise ValueError(f"statistic must be 'mean' or 'median'; got {statistic!r}")
    ax = panels(ax, 1, 1, figsize=(6.4, 4.0), name="plot_response_map")[0, 0]
    combine = np.nanmean if statistic == "mean" else np.nanmedian
    image = np.full((d.size, x.size), np.nan)
    for j in range(d.size):
        rows = np.all(np.isfinite(arr[:, j]), axis=1)
        if rows.any():
            image[j] = -combine(arr[rows, j], axis=0)
    h = x[1] - x[0] if x.size > 1 else 1.0
    x_edges = np.concatenate([x - 0.5 * h, [x[-1] + 0.5 * h]])
    if d.size > 1:
        mids = 0.5 * (d[1:] + d[:-1])
        d_edges = np.concatenate([[d[0] - (mids[0] - d[0])], mids, [d[-1] + (d[-1] - mids[-1])]])
    else:
        d_edges = np.array([d[0] - 0.5, d[0] + 0.5])
    finite = image[np.isfinite(image)]
    scale = float(np.percentile(np.abs(finite), 99)) if finite.size else 1.0
    # A median that vanishes in more than 99 % of the cells: scale to its largest value instead.
    scale = scale if scale > 0 else float(np.max(np.abs(finite), initial=0.0))
    scale = scale if scale > 0 else 1.0
    mesh = ax.pcolormesh(x_edges, d_edges, image, cmap="RdBu_r", vmin=-scale, vmax=scale)
    ax.figure.colorbar(mesh, ax=ax, label=rf"$-G_y$ ({statistic} over realisations)")
    err = f" +- {phi_error:.1f}" if phi_error is not None and math.isfinite(phi_error) else ""
    for angle, style, label, e in ((phi, "-", phi_label, err), (paper_phi, "--", "paper", "")):
        if angle is None or not math.isfinite(angle):
            if label is phi_label and phi_label != "fit":  # a named estimator found no cone
                ax.plot([], [], " ", label=f"{phi_label}: no cone found")
            continue
        t = math.tan(math.radians(angle))
        dd = np.array([0.0, d_edges[-1]])
        ax.plot(t * dd, dd, style, color="k", lw=1.0, label=f"{label}: {angle:.1f}{e} deg")
        ax.plot(-t * dd, dd, style, color="k", lw=1.0)
    ax.set_xlim(x_edges[0], x_edges[-1])
    ax.set_ylim(d_edges[-1], 0.0)  # depth increases downwards
    ax.set_xlabel("x - x_force (mean diameters)")
    ax.set_ylabel("depth below the forcing point (mean diameters)")
    zero = float(np.mean(np.abs(finite) < 1e-12)) if finite.size else 1.0
    if not np.any(finite):
        # A median of sparse realisations vanishes in every bin: say so instead of a blank map.
        ax.text(0.5, 0.5, f"the {statistic} over realisations is zero at every depth:\n"
                "no cone to show", ha="center", va="center", transform=ax.transAxes)  # fmt: skip
    elif zero > 0.5 and statistic == "median":
        # A nearly blank map needs its reason on it: most realisations put no force in a bin.
        ax.text(0.02, 0.97, f"the {statistic} is zero in {100 * zero:.0f} % of the cells\n"
                "(most realisations put no force in a given bin)", fontsize=8, va="top",
                transform=ax.transAxes)  # fmt: skip
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8, loc="lower right")
    if title:
        ax.set_title(title, fontsize=10)
    return ax
