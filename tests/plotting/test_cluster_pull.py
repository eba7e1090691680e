"""Fig. ClusterPull plotting: the drawn beads, contact lines, widths, colours and arrows are the
inputs (positions, minimum-image contact vectors, |f|, sign, applied forces)."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.colors import to_rgba

from isostatic.mechanics.cluster_forces import ClusterForce
from isostatic.network import ContactNetwork
from isostatic.plotting.cluster_pull import (
    COMPRESSION_COLOUR,
    PROJECTION_FLOOR,
    TENSION_COLOUR,
    plot_cluster_pull,
    plot_projection_distribution,
)


def by_gid(ax, gid):
    found = [a for a in [*ax.collections, *ax.patches] if a.get_gid() == gid]
    assert len(found) == 1, (gid, [a.get_gid() for a in ax.collections])
    return found[0]


@pytest.fixture
def toy():
    """Four beads in a 4 x 4 periodic box; contact (3, 0) crosses the periodic x boundary."""
    pos = np.array([[0.5, 1.0], [1.5, 1.0], [2.5, 1.2], [3.6, 1.0]])
    net = ContactNetwork(
        positions=pos,
        radii=np.array([0.5, 0.5, 0.55, 0.45]),
        contacts=np.array([[0, 1], [1, 2], [2, 3], [3, 0]]),
        box=(4.0, 4.0),
        periodic=(True, True),
    )
    forces = np.array([2.0, -0.5, 1.0, -4.0])
    applied = np.zeros((4, 2))
    applied[[1, 2]] = [[0.3, -0.6], [-0.3, -0.4]]
    cluster = ClusterForce(
        applied=applied,
        beads=np.array([1, 2]),
        bead_forces=applied[[1, 2]],
        net_force=np.array([0.0, -1.0]),
        n_beads=2,
        floppy_mode_count=2,
        radius=1.02,
    )
    return net, cluster, forces


def test_contact_lines_are_the_minimum_image_contacts_with_width_and_sign(toy):
    net, cluster, forces = toy
    ax = plot_cluster_pull(net, cluster, forces, max_width=4.0, force_scale=2.0)
    lines = by_gid(ax, "contact_forces")
    segs = np.array(lines.get_segments())
    expected = np.array(
        [
            [[0.5, 1.0], [1.5, 1.0]],
            [[1.5, 1.0], [2.5, 1.2]],
            [[2.5, 1.2], [3.6, 1.0]],
            [[3.6, 1.0], [4.5, 1.0]],  # 3 -> 0 through the boundary: x_0 + L_x
        ]
    )
    np.testing.assert_allclose(segs, expected, atol=1e-12)
    # width 4 |f| / 2, capped at 4 (|f| = 4 is above the scale)
    np.testing.assert_allclose(lines.get_linewidths(), [4.0, 1.0, 2.0, 4.0])
    colours = lines.get_colors()
    want = [COMPRESSION_COLOUR, TENSION_COLOUR, COMPRESSION_COLOUR, TENSION_COLOUR]
    np.testing.assert_allclose(colours, [to_rgba(c) for c in want])
    wrapped = by_gid(ax, "contact_forces_wrapped")
    np.testing.assert_allclose(
        np.array(wrapped.get_segments()), [[[-0.4, 1.0], [0.5, 1.0]]], atol=1e-12
    )
    np.testing.assert_allclose(wrapped.get_linewidths(), [4.0])
    plt.close(ax.figure)


def test_beads_cluster_and_arrows_are_the_inputs(toy):
    net, cluster, forces = toy
    ax = plot_cluster_pull(net, cluster, forces)
    beads = by_gid(ax, "beads")
    np.testing.assert_allclose(beads.get_offsets(), net.positions)
    np.testing.assert_allclose(beads.get_widths(), 2 * net.radii)  # diameters, data units
    np.testing.assert_allclose(by_gid(ax, "cluster_beads").get_offsets(), net.positions[[1, 2]])
    arrows = by_gid(ax, "applied_forces")
    np.testing.assert_allclose(arrows.get_offsets(), net.positions[[1, 2]])
    np.testing.assert_allclose(np.c_[arrows.U, arrows.V], cluster.bead_forces)
    net_arrow = by_gid(ax, "net_force")
    np.testing.assert_allclose(net_arrow.get_offsets(), net.positions[[1]])
    np.testing.assert_allclose([net_arrow.U[0], net_arrow.V[0]], [0.0, -1.0])
    ring = by_gid(ax, "cluster_circle")
    np.testing.assert_allclose(ring.center, net.positions[1])
    # default scale: max |f| = 4 drawn at the default max width 3
    np.testing.assert_allclose(
        by_gid(ax, "contact_forces").get_linewidths(), 3.0 * np.abs(forces) / 4.0
    )
    plt.close(ax.figure)


def test_bad_forces_are_refused(toy):
    net, cluster, _ = toy
    with pytest.raises(ValueError, match="one per contact"):
        plot_cluster_pull(net, cluster, np.zeros(3))
    with pytest.raises(ValueError, match="finite"):
        plot_cluster_pull(net, cluster, np.array([1.0, np.nan, 0.0, 0.0]))


def test_projection_histogram_counts_are_the_inputs():
    alone = np.array([0.0, 1e-16, 3e-13, 2e-12, np.nan])
    cluster = np.array([1e-5, 0.02, 0.03, 0.4])
    bins = np.arange(-17.0, 0.5, 0.5)
    ax = plot_projection_distribution(
        {"alone": alone, "cluster": cluster}, bins=bins, threshold=2e-12
    )
    patches = [p for p in ax.patches if p.get_label() and not p.get_label().startswith("_")]
    assert [p.get_label() for p in patches] == ["alone (4)", "cluster (4)"]
    for patch, values in zip(patches, (alone, cluster), strict=True):
        v = values[np.isfinite(values)]
        counts, _ = np.histogram(np.log10(np.maximum(v, PROJECTION_FLOOR)), bins=bins)
        # a step histogram's outline: the y of the top edge of each bin, twice per bin
        xy = patch.get_xy()
        tops = xy[1 : 2 * counts.size : 2, 1]
        np.testing.assert_allclose(tops, counts)
        np.testing.assert_allclose(xy[1 : 2 * counts.size : 2, 0], bins[:-1])  # left edges
        assert xy[2 * counts.size, 0] == bins[-1]
    (line,) = [ln for ln in ax.lines if ln.get_gid() == "threshold"]
    np.testing.assert_allclose(line.get_xdata(), [np.log10(2e-12)] * 2)
    plt.close(ax.figure)


def test_projection_histogram_of_one_array_and_bad_values():
    ax = plot_projection_distribution(np.array([1e-3, 1e-2]))
    assert [p.get_label() for p in ax.patches if not p.get_label().startswith("_")] == [
        "point loads (2)"
    ]
    plt.close(ax.figure)
    with pytest.raises(ValueError, match=">= 0"):
        plot_projection_distribution(np.array([-1.0]))


def test_optional_arrows_floor_line_and_gap(toy):
    net, cluster, forces = toy
    floored = net.replace(info={"floor_height": 0.7})
    ax = plot_cluster_pull(floored, cluster, forces, show_applied=False, show_net=True)
    gids = [a.get_gid() for a in ax.collections]
    assert "applied_forces" not in gids and "net_force" in gids
    (floor,) = [ln for ln in ax.lines if ln.get_gid() == "floor"]
    np.testing.assert_allclose(floor.get_ydata(), [0.7, 0.7])
    plt.close(ax.figure)
    ax = plot_cluster_pull(net, cluster, forces, show_net=False)
    gids = [a.get_gid() for a in ax.collections]
    assert "net_force" not in gids and "applied_forces" in gids
    assert not [ln for ln in ax.lines if ln.get_gid() == "floor"]  # no floor_height in info
    plt.close(ax.figure)
    ax = plot_projection_distribution(np.array([1e-14, 1e-2]), gap=(1e-12, 1e-5))
    (span,) = [p for p in ax.patches if p.get_gid() == "gap"]
    np.testing.assert_allclose([span.get_x(), span.get_x() + span.get_width()], [-12.0, -5.0])
    plt.close(ax.figure)
