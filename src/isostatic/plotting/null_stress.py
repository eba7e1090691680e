"""Figures of the null-stress test (issue 14): stress maps (paper Fig. HardTopContours), the
stress-ratio scatter with the uniform-load panel (Fig. NullStress, Head et al.), and pulling at
an angle (Fig. PullAtAngle).

Stress is compression-positive, per unit applied force (force per length); lengths in mean bead
diameters, relative to the forcing point.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels

__all__ = [
    "figure_stress_maps",
    "plot_null_stress",
    "plot_pull_at_angle",
    "plot_stress_maps",
    "plot_uniform_load",
]

#: Marker, colour and legend label per system of the scatter (paper: diamonds, squares, crosses).
SYSTEM_STYLES = {
    "sequential": ("D", "k", "sequential (free top)"),
    "isotropic_ceiling": ("s", "C0", "isotropic + ceiling"),
    "elastic_strip": ("x", "C3", "elastic strip"),
}


def plot_stress_maps(
    maps: Mapping[str, tuple[np.ndarray, np.ndarray, np.ndarray]],
    *,
    titles: Mapping[str, str] | None = None,
    axes=None,
) -> np.ndarray:
    """sigma_yy(x, y) around the forcing point, one panel per system, side by side.

    Parameters
    ----------
    maps : mapping name -> (x (nx,), y (ny,), sigma_yy (ny, nx))
        NaN where nothing was averaged. Each panel has its own symmetric colour scale, clipped at
        the 99th percentile of |sigma_yy| (the source's neighbourhood would otherwise take the
        whole scale).
    titles : mapping name -> str, optional
    axes : None or len(maps) Axes

    Returns
    -------
    ndarray of Axes, shape (1, len(maps))
    """
    names = list(maps)
    grid = panels(axes, 1, len(names), figsize=(4.2 * len(names), 4.0), name="plot_stress_maps")
    for ax, name in zip(grid.flat, names, strict=True):
        x, y, syy = (np.asarray(a, dtype=float) for a in maps[name])
        finite = syy[np.isfinite(syy)]
        vmax = float(np.percentile(np.abs(finite), 99)) if finite.size else 1.0
        vmax = vmax if vmax > 0 else 1.0
        mesh = ax.pcolormesh(x, y, syy, cmap="RdBu_r", vmin=-vmax, vmax=vmax, shading="nearest")
        ax.figure.colorbar(mesh, ax=ax, label=r"$\sigma_{yy}$ (per unit force)", shrink=0.85)
        ax.plot([0], [0], marker="v", color="k", markersize=7)
        ax.set_aspect("equal")
        ax.set_xlabel("x (bead diameters)")
        ax.set_ylabel("y (bead diameters)")
        ax.set_title((titles or {}).get(name, name), fontsize=9)
    return grid


def figure_stress_maps(maps: Mapping[str, Any], record: Mapping[str, Any]):
    """Fig. HardTopContours: :func:`plot_stress_maps` of the null-stress experiment's maps.

    Parameters
    ----------
    maps : mapping name -> StressMap
        :attr:`isostatic.experiments.null_stress.NullStressResult.maps` (``x``, ``y``, ``sigma``
        of shape (ny, nx, 2, 2)); sigma_yy is drawn.
    record : mapping
        The null-stress record (realisation counts and nu for the titles).

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = record["realisations"]
    titles = {
        "isotropic_ceiling": f"isotropic + ceiling ({n['isotropic_ceiling']} realisations)",
        "sequential_ceiling": f"sequential + ceiling ({n['sequential_ceiling']} realisations)",
        "elastic_strip": f"elastic strip, nu = {record['nu']['value']:.2f}",
    }
    drawn = {name: (m.x, m.y, m.sigma[..., 1, 1]) for name, m in maps.items()}
    return plot_stress_maps(drawn, titles=titles).flat[0].figure


def plot_uniform_load(record: Mapping[str, Any], ax: Axes | None = None) -> Axes:
    """sigma_xx / sigma_yy against sigma_xy / sigma_yy of the bulk under a uniform top load.

    Parameters
    ----------
    record : mapping
        ``record["uniform_load"]`` of the null-stress JSON: ``sequential`` and ``elastic_strip``
        rows with ``angle``, ``ratio_xx``, ``ratio_xy`` (and ``ratio_xx_stderr``).
    """
    if ax is None:
        ax = panels(None, 1, 1, figsize=(5.0, 4.0), name="plot_uniform_load")[0, 0]
    u = record["uniform_load"]
    seq = u["sequential"]
    xy = np.array([r["ratio_xy"] for r in seq])
    xx = np.array([r["ratio_xx"] for r in seq])
    err = np.array([r.get("ratio_xx_stderr") or 0.0 for r in seq])
    ax.errorbar(xy, xx, yerr=err, fmt="D", color="k", label="sequential, uniform top load")
    for r in seq:
        ax.annotate(
            f"{r['angle']:g}°",
            (r["ratio_xy"], r["ratio_xx"]),
            fontsize=7,
            textcoords="offset points",
            xytext=(4, 4),
        )
    st = u["elastic_strip"]
    ax.plot(
        [r["ratio_xy"] for r in st],
        [r["ratio_xx"] for r in st],
        "x",
        color="C3",
        markersize=8,
        label=r"elastic strip ($\sigma_{xx}/\sigma_{yy} = \nu$)",
    )
    ax.set_xlabel(r"$\sigma_{xy}/\sigma_{yy}$")
    ax.set_ylabel(r"$\sigma_{xx}/\sigma_{yy}$")
    ax.set_ylim(bottom=0.0, top=max(1.5, 1.2 * float(np.max(xx))))
    unit = u.get("error_unit", "packs")
    ax.set_title(
        f"uniform load (Head et al.): both constant; error bars: bootstrap over {unit}",
        fontsize=9,
    )
    ax.legend(fontsize=7, loc="lower left")
    return ax


def plot_null_stress(record: Mapping[str, Any], axes=None) -> np.ndarray:
    """Fig. NullStress (left) and the uniform-load panel (right) from the null-stress JSON.

    Left: sigma_xx / sigma_yy against sigma_xy / sigma_yy at the random locations of each
    system (``record[system]["ratio_xy"]``, ``["ratio_xx"]``), with the fitted eta of the
    sequential packs as a line and eta = tan^2(phi) of the measured light cone dashed.

    Returns
    -------
    ndarray of Axes, shape (1, 2)
    """
    grid = panels(axes, 1, 2, figsize=(10.5, 4.3), name="plot_null_stress")
    ax = grid[0, 0]
    for name, (marker, colour, label) in SYSTEM_STYLES.items():
        block = record.get(name)
        if not block:
            continue
        rxy = np.asarray(block["ratio_xy"], dtype=float)
        rxx = np.asarray(block["ratio_xx"], dtype=float)
        extra = f" (nu = {record['nu']['value']:.2f})" if name == "elastic_strip" else ""
        ax.plot(
            rxy,
            rxx,
            marker,
            color=colour,
            markersize=3.5,
            alpha=0.6,
            markerfacecolor="none" if marker != "x" else None,
            label=label + extra,
        )
    seq = record.get("sequential") or {}
    fit = seq.get("fit")
    if fit:
        ax.axhline(
            fit["eta"],
            color="k",
            lw=1,
            label=rf"sequential $\eta$ = {fit['eta']:.2f} (spread "
            rf"{100 * fit['relative_spread']:.0f}%)",
        )
    cmp = record.get("sqrt_eta_vs_tan_phi")
    if cmp:
        ax.axhline(
            cmp["eta_from_phi"],
            color="k",
            lw=1,
            ls="--",
            label=rf"$\tan^2\phi$ = {cmp['eta_from_phi']:.2f} ($\phi$ = "
            rf"{cmp['phi_measured']:.1f}°)",
        )
    ax.set_xlim(-3, 3)
    ax.set_ylim(-0.5, 3.0)
    ax.set_xlabel(r"$\sigma_{xy}/\sigma_{yy}$")
    ax.set_ylabel(r"$\sigma_{xx}/\sigma_{yy}$")
    w = record["settings"]["w_ratio"]
    ax.set_title(f"stress ratios at random locations, w = {w:g} d", fontsize=9)
    ax.legend(fontsize=7, loc="upper right")
    plot_uniform_load(record, ax=grid[0, 1])
    return grid


def plot_pull_at_angle(
    x: np.ndarray,
    mean: np.ndarray,
    sem: np.ndarray,
    angles: Sequence[float],
    peaks: np.ndarray,
    peak_errors: np.ndarray,
    *,
    depth: float,
    n_realisations: int,
    ax: Axes | None = None,
) -> Axes:
    """Fig. PullAtAngle: mean G_y ``depth`` below point forces at several angles.

    Parameters
    ----------
    x : ndarray (nbins,)
    mean, sem : ndarray (A, nbins)
        Mean G_y and its standard error per angle.
    angles : sequence of float (A,)
        Degrees from -y.
    peaks, peak_errors : ndarray (A, 2)
        Left and right cone positions and their bootstrap errors (drawn as bars at the top).
    """
    if ax is None:
        ax = panels(None, 1, 1, figsize=(6.0, 4.2), name="plot_pull_at_angle")[0, 0]
    mean = np.asarray(mean, dtype=float)
    sem = np.asarray(sem, dtype=float)
    top = float(np.max(-mean)) if mean.size else 1.0
    for a, angle in enumerate(angles):
        colour = f"C{a % 10}"
        ax.plot(x, -mean[a], color=colour, lw=1.3, label=rf"$\theta$ = {angle:g}°")
        ax.fill_between(x, -mean[a] - sem[a], -mean[a] + sem[a], color=colour, alpha=0.2, lw=0)
        yb = top * (1.08 + 0.05 * a)
        ax.errorbar(peaks[a], [yb, yb], xerr=peak_errors[a], fmt="|", color=colour, capsize=2)
    ax.axvline(0.0, color="0.6", lw=0.8)
    ax.set_xlabel("x relative to the forcing bead (bead diameters)")
    ax.set_ylabel(r"$-G_y$ (per unit force)")
    ax.set_title(
        f"pulling at an angle: depth {depth:g} d, {n_realisations} realisations per "
        "angle; bars: cone positions (errors: bootstrap over packs)",
        fontsize=9,
    )
    ax.set_ylim(top=top * (1.2 + 0.05 * len(angles)))
    ax.legend(fontsize=7, loc="center left")
    return ax
