"""Fig. ClusterPull (paper Sec. IV.B): one pack forced on a cluster of beads, with the contact
forces that balance the load, and the distribution of the point forces' floppy projections.

:func:`plot_cluster_pull` draws beads, the cluster's beads and their applied forces (arrows,
the net force as a wider arrow from the centre bead), and the contact-force network: one line
per contact from bead i to i + R_ij (minimum image), width proportional to |f| (capped at the
``force_scale``), red for compression (f > 0) and blue for tension. Contacts that wrap around a
periodic axis are drawn a second time from the other bead's side, so both ends show.
:func:`plot_projection_distribution` histograms ``log10 |V^T F| / |F|`` of the point loads.

Each artist carries a ``gid`` (``"beads"``, ``"cluster_beads"``, ``"contact_forces"``,
``"contact_forces_wrapped"``, ``"applied_forces"``, ``"net_force"``, ``"cluster_circle"``) so
callers and tests can find the plotted data.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import EllipseCollection, LineCollection
from matplotlib.patches import Circle

from isostatic.experiments.cluster_pull import CARRYING, PROJECTION_FLOOR
from isostatic.network import ContactNetwork
from isostatic.plotting._figure import panels

__all__ = [
    "COMPRESSION_COLOUR",
    "PROJECTION_FLOOR",
    "TENSION_COLOUR",
    "contact_segments",
    "figure_cluster_pull",
    "force_widths",
    "plot_cluster_pull",
    "plot_projection_distribution",
]

#: Line colours of compressive (f > 0) and tensile contact forces.
COMPRESSION_COLOUR = "#c0392b"
TENSION_COLOUR = "#2e6fba"
# PROJECTION_FLOOR (isostatic.experiments.cluster_pull): projections below it (exact zeros
# included) are drawn in the first bin of the histogram, as the statistics count them.


def contact_segments(network: ContactNetwork) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Line segments of the contacts.

    Returns
    -------
    segments : ndarray, shape (n, 2, 2)
        ``[x_i, x_i + R_ij]`` for every contact (minimum image R_ij), mean diameters.
    wrapped : ndarray, shape (w,) int64
        Contacts whose minimum image differs from ``x_j`` (they cross a periodic boundary).
    wrapped_segments : ndarray, shape (w, 2, 2)
        ``[x_j - R_ij, x_j]`` of those contacts, the same contact seen from bead j.
    """
    i, j = network.contacts[:, 0], network.contacts[:, 1]
    r = network.contact_vectors()
    start = network.positions[i]
    segments = np.stack([start, start + r], axis=1)
    wrapped = np.flatnonzero(np.any(np.abs(start + r - network.positions[j]) > 1e-9, axis=1))
    end = network.positions[j[wrapped]]
    wrapped_segments = np.stack([end - r[wrapped], end], axis=1)
    return segments, wrapped, wrapped_segments


def force_widths(forces: np.ndarray, force_scale: float, max_width: float) -> np.ndarray:
    """Line widths (points): ``max_width * min(|f| / force_scale, 1)``, shape (n,)."""
    return max_width * np.minimum(np.abs(np.asarray(forces, dtype=np.float64)) / force_scale, 1.0)


def plot_cluster_pull(
    network: ContactNetwork,
    cluster: Any,
    forces: np.ndarray,
    ax: Axes | None = None,
    *,
    force_scale: float | None = None,
    max_width: float = 3.0,
    arrow_length: float = 2.0,
    show_applied: bool = True,
    show_net: bool = True,
    title: str | None = None,
) -> Axes:
    """Draw one cluster pull: beads, cluster, applied forces and the contact-force network.

    Parameters
    ----------
    network : ContactNetwork
        The forced network (e.g. a floor cut), N beads and n contacts.
    cluster : ClusterForce
        :func:`~isostatic.mechanics.cluster_forces.cluster_force` result: ``beads`` (b,),
        ``bead_forces`` (b, 2), ``net_force`` (2,), ``radius`` (mean diameters).
    forces : ndarray, shape (n,)
        Contact forces balancing ``cluster.applied`` (per unit net force, f > 0 compressive).
    ax : Axes, optional
        Drawn into; a new figure when None.
    force_scale : float, optional
        |f| drawn at ``max_width`` (larger forces are capped there); default max |f|.
    max_width : float
        Widest contact line (points).
    arrow_length : float
        Arrow length per unit applied force (mean diameters).
    show_applied, show_net : bool
        Draw the individual applied forces (black arrows) and the net force (green arrow from
        the centre bead); the paper's figure shows the net force on the pack and the individual
        forces on the enlarged cluster.
    title : str, optional
        Long titles are the caller's to wrap.

    Returns
    -------
    Axes
    """
    forces = np.asarray(forces, dtype=np.float64)
    if forces.shape != (network.n_contacts,):
        raise ValueError(
            f"forces must have shape ({network.n_contacts},), one per contact; got {forces.shape}"
        )
    if not np.all(np.isfinite(forces)):
        raise ValueError("forces must be finite")
    ax = panels(ax, 1, 1, figsize=(6.0, 6.0), name="plot_cluster_pull")[0, 0]
    scale = float(np.abs(forces).max()) if force_scale is None else float(force_scale)
    if not (np.isfinite(scale) and scale > 0):
        scale = 1.0  # all forces zero: nothing to scale, draw zero-width lines
    cl = np.asarray(cluster.beads, dtype=np.int64)
    _draw_beads(ax, network, cl)
    _draw_contacts(ax, network, forces, scale, max_width)
    _draw_arrows(ax, network, cluster, cl, arrow_length, show_applied, show_net)
    _frame(ax, network, show_applied, show_net)
    if title is not None:
        ax.set_title(title, fontsize=9)
    return ax


def _draw_beads(ax: Axes, network: ContactNetwork, cl: np.ndarray) -> None:
    """Every bead (fixed ones darker) and the cluster's beads highlighted."""
    pos = network.positions
    diameters = 2.0 * network.radii
    face = np.where(network.fixed, "#b0b0b0", "#ececec")
    beads = EllipseCollection(
        diameters,
        diameters,
        np.zeros_like(diameters),
        units="xy",
        offsets=pos,
        offset_transform=ax.transData,
        facecolors=face,
        edgecolors="#9a9a9a",
        linewidths=0.4,
        gid="beads",
        zorder=1,
    )
    ax.add_collection(beads)
    cd = diameters[cl]
    ax.add_collection(
        EllipseCollection(
            cd,
            cd,
            np.zeros_like(cd),
            units="xy",
            offsets=pos[cl],
            offset_transform=ax.transData,
            facecolors="#f6d55c",
            edgecolors="#8a6d00",
            linewidths=0.8,
            gid="cluster_beads",
            zorder=2,
        )
    )


def _draw_contacts(
    ax: Axes, network: ContactNetwork, forces: np.ndarray, scale: float, max_width: float
) -> None:
    """One line per contact (and again from the other side where it wraps), width ~ |f|."""
    segments, wrapped, wrapped_segments = contact_segments(network)
    colours = np.where(forces > 0, COMPRESSION_COLOUR, TENSION_COLOUR)
    widths = force_widths(forces, scale, max_width)
    ax.add_collection(
        LineCollection(
            segments,
            linewidths=widths,
            colors=list(colours),
            gid="contact_forces",
            capstyle="round",
            zorder=3,
        )
    )
    ax.add_collection(
        LineCollection(
            wrapped_segments,
            linewidths=widths[wrapped],
            colors=list(colours[wrapped]),
            gid="contact_forces_wrapped",
            capstyle="round",
            zorder=3,
        )
    )


def _draw_arrows(ax, network, cluster, cl, arrow_length, show_applied, show_net) -> None:
    """The applied forces, the net force from the centre bead, and the cluster's circle."""
    pos = network.positions
    bead_forces = np.asarray(cluster.bead_forces, dtype=np.float64).reshape(-1, 2)
    net = np.asarray(cluster.net_force, dtype=np.float64)
    centre = pos[cl[0]]
    if show_applied:
        ax.quiver(
            pos[cl, 0],
            pos[cl, 1],
            bead_forces[:, 0],
            bead_forces[:, 1],
            angles="xy",
            scale_units="xy",
            scale=1.0 / arrow_length,
            color="#222222",
            width=0.004,
            zorder=5,
            gid="applied_forces",
        )
    if show_net:
        ax.quiver(
            [centre[0]],
            [centre[1]],
            [net[0]],
            [net[1]],
            angles="xy",
            scale_units="xy",
            scale=1.0 / arrow_length,
            color="#2ca02c",
            width=0.009,
            alpha=0.8,
            zorder=4,
            gid="net_force",
        )
    ring = Circle(
        tuple(centre),
        float(cluster.radius) + float(network.radii[cl].max()) + 0.25,
        fill=False,
        edgecolor="#2ca02c",
        linewidth=1.2,
        linestyle="--",
        gid="cluster_circle",
        zorder=4,
    )
    ax.add_patch(ring)


def _frame(ax: Axes, network: ContactNetwork, show_applied: bool, show_net: bool) -> None:
    """Limits, labels, the floor line and the legend."""
    pos = network.positions
    lo = pos.min(axis=0) - network.radii.max()
    hi = pos.max(axis=0) + network.radii.max()
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (mean diameters)")
    ax.set_ylabel("y (mean diameters)")
    ax.plot([], [], color=COMPRESSION_COLOUR, lw=2, label="compressive f > 0")
    ax.plot([], [], color=TENSION_COLOUR, lw=2, label="tensile f < 0")
    if show_applied:
        ax.plot([], [], color="#222222", lw=1, label="applied forces")
    if show_net:
        ax.plot([], [], color="#2ca02c", lw=3, label="net force")
    floor = network.info.get("floor_height") if network.info else None
    if floor is not None:
        ax.axhline(float(floor), color="#555555", lw=0.8, ls=":", gid="floor", label="floor cut")
    ax.legend(loc="upper left", fontsize=7, framealpha=0.85)


def plot_projection_distribution(
    projections: np.ndarray | Mapping[str, np.ndarray] | Sequence[float],
    ax: Axes | None = None,
    *,
    bins: np.ndarray | None = None,
    threshold: float | None = None,
    gap: tuple[float, float] | None = None,
    title: str | None = None,
) -> Axes:
    """Histogram of ``log10`` of point-force floppy projections ``|V^T F| / |F|``.

    Parameters
    ----------
    projections : array_like (m,) or mapping label -> array_like
        Projections (dimensionless, in [0, 1]); NaN entries are dropped, values below
        :data:`PROJECTION_FLOOR` (exact zeros included) are counted at the floor. A mapping
        draws one step histogram per label on common bins (e.g. loads accepted alone, loads
        that needed a cluster, unreachable loads).
    ax : Axes, optional
    bins : ndarray, optional
        Bin edges in log10 (default: 0.25-decade bins over the data).
    threshold : float, optional
        A projection to mark with a vertical line (e.g. the largest accepted alone).
    gap : (float, float), optional
        Projections bounding an interval to shade (e.g. the widest empty interval).
    title : str, optional

    Returns
    -------
    Axes
    """
    groups = (
        {str(k): v for k, v in projections.items()}
        if isinstance(projections, Mapping)
        else {"point loads": projections}
    )
    logs = {}
    for label, values in groups.items():
        v = np.asarray(values, dtype=np.float64).reshape(-1)
        v = v[np.isfinite(v)]
        if np.any(v < 0):
            raise ValueError(f"projections must be >= 0; {label!r} has {v.min()!r}")
        logs[label] = np.log10(np.maximum(v, PROJECTION_FLOOR))
    ax = panels(ax, 1, 1, figsize=(6.0, 4.0), name="plot_projection_distribution")[0, 0]
    every = np.concatenate([v for v in logs.values()] or [np.zeros(0)])
    if bins is None:
        lo = np.floor(every.min() * 4) / 4 if every.size else -17.0
        hi = np.ceil(every.max() * 4) / 4 + 0.25 if every.size else 0.0
        bins = np.arange(lo, hi + 1e-9, 0.25)
    bins = np.asarray(bins, dtype=np.float64)
    for label, v in logs.items():
        ax.hist(v, bins=bins, histtype="step", linewidth=1.5, label=f"{label} ({v.size})")
    if gap is not None and gap[0] > 0 and gap[1] > 0:
        ax.axvspan(np.log10(gap[0]), np.log10(gap[1]), color="#dddddd", zorder=0, gid="gap")
    if threshold is not None and threshold > 0:
        ax.axvline(np.log10(threshold), color="k", linestyle=":", linewidth=1, gid="threshold")
    ax.set_xlabel(r"$\log_{10}\,|V^T F|/|F|$ of the point force (floppy projection)")
    ax.set_ylabel("loads per bin")
    ax.legend(fontsize=7)
    if title is not None:
        ax.set_title(title, fontsize=9)
    return ax


def figure_cluster_pull(
    network: ContactNetwork,
    cluster: Any,
    forces: np.ndarray,
    groups: Mapping[str, np.ndarray],
    pooled: Mapping[str, Any],
    *,
    title: str = "",
):
    """Fig. ClusterPull, three panels: the pack with the net force, the cluster enlarged with its
    individual forces, the point projections by outcome (the widest empty interval shaded).

    Parameters
    ----------
    network, cluster, forces
        As :func:`plot_cluster_pull` (:class:`~isostatic.experiments.cluster_pull.ClusterPullResult`
        ``cut``, ``cluster``, ``forces``).
    groups : mapping label -> ndarray
        Point projections by outcome (``ClusterPullResult.groups``).
    pooled : mapping
        The pooled response statistics (``n_alone``, ``n_decided``, ``gap``).
    title : str
        Title of the first panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(
        1, 3, figsize=(18.0, 6.6), layout="constrained", width_ratios=[1.0, 1.0, 1.15]
    )
    # The 99th percentile keeps the few largest forces deep in the pack from thinning the rest.
    scale = float(np.quantile(np.abs(forces), 0.99)) or None
    plot_cluster_pull(
        network, cluster, forces, axes[0], force_scale=scale, show_applied=False, title=title
    )
    centre = network.positions[int(cluster.beads[0])]
    half = max(3.0, cluster.radius + 2.5)
    # Enlarged: widths on the scale of the forces near the cluster.
    d = np.abs(network.positions - centre)
    near = np.flatnonzero(np.all(d <= half, axis=1))
    local = np.isin(network.contacts, near).any(axis=1)
    local_scale = float(np.abs(forces[local]).max()) if np.any(local) else scale
    net_size = float(np.hypot(*cluster.net_force))
    carrying = int(np.count_nonzero(np.hypot(*cluster.bead_forces.T) > CARRYING * net_size))
    plot_cluster_pull(
        network,
        cluster,
        forces,
        axes[1],
        force_scale=local_scale or None,
        arrow_length=1.0,
        show_net=False,
        title=f"the cluster enlarged: applied forces (min |f|^2, net (0, -1)) on "
        f"{cluster.n_beads} beads, {carrying} above 1e-6 |F_net|;\nwidths to max |f| = "
        f"{local_scale:.2g} here; bare point force's floppy projection "
        f"{cluster.point_projection:.2g}",
    )
    axes[1].set_xlim(centre[0] - half, centre[0] + half)
    axes[1].set_ylim(centre[1] - half, centre[1] + half)
    gap = pooled["gap"]
    plot_projection_distribution(
        groups,
        axes[2],
        threshold=gap["largest_alone"],
        gap=(gap["lower"], gap["upper"]) if gap.get("lower") else None,
        title=f"point projections, all isotropic floor stores: {pooled['n_alone']} of "
        f"{pooled['n_decided']} loads accepted alone\n(shaded: widest empty interval; dotted: "
        "largest projection accepted alone)",
    )
    return fig
