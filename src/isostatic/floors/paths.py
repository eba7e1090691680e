"""Floor paths: cycles of contacts that wrap once around a periodic pack, and the floors they
cut (paper Sec. IV.C, Fig. ModifyFloor).

Floors from paths
-----------------
A *floor path* is a cycle of bead indices of a doubly periodic pack, consecutive beads in
contact, that wraps the periodic x direction exactly once from left to right and does not wrap
y. Its beads are the boundary beads. At a path bead A with path neighbours P (previous) and N
(next), a contact to a non-path bead C is *above* the path when the direction A->C lies in the
sector swept counter-clockwise from A->N to A->P (for a straight path P is to the left, N to the
right and the sector is the upper half plane). For each such contact A's end is made inactive,
exactly as in :func:`isostatic.floors.cuts.floor_cut`; contacts between path beads and contacts
to beads below are unchanged. M keeps its rows and columns; only entries of path-bead rows
change.


The annealing of floor paths is :mod:`isostatic.floors.annealing`; their fast null-space count
is :mod:`isostatic.floors.null_count`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.floors.cuts import check_periodic_without_boundary, offset_from_line
from isostatic.network import ContactNetwork, minimum_image

__all__ = [
    "band_beads",
    "canonical_path",
    "floor_cut_ends",
    "floor_frame",
    "floor_from_path",
    "floor_key",
    "path_band",
    "path_winding",
]


# --------------------------------------------------------------------------- paths and floors
def _check_base(network: ContactNetwork) -> None:
    check_periodic_without_boundary(network, "floors from paths need")


def _path_steps(network: ContactNetwork, p: np.ndarray) -> np.ndarray:
    """Minimum-image steps from each path bead to the next around the cycle, shape (p, 2)."""
    return minimum_image(
        network.positions[np.roll(p, -1)] - network.positions[p], network.box, network.periodic
    )


def _contact_lookup(network: ContactNetwork) -> dict[tuple[int, int], int]:
    return {
        (int(a), int(b)): k
        for k, (a, b) in enumerate(network.contacts)
        for a, b in ((a, b), (b, a))
    }


def path_winding(network: ContactNetwork, path: Sequence[int]) -> tuple[int, int]:
    """Winding numbers of a closed bead path, ``(w_x, w_y)``.

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y.
    path : sequence of int, length p >= 2
        Cycle of bead indices (the last bead joins the first).

    Returns
    -------
    (int, int)
        Sum of the minimum-image steps along the cycle divided by the box lengths (rounded).
    """
    total = _path_steps(network, np.asarray(path, dtype=np.int64)).sum(axis=0)
    return round(float(total[0] / network.box[0])), round(float(total[1] / network.box[1]))


def _validated_path(network: ContactNetwork, path: Sequence[int]) -> np.ndarray:
    p = np.asarray(path)
    if p.ndim != 1 or p.size < 2 or not np.issubdtype(p.dtype, np.integer):
        raise InvalidArgumentError(
            f"path must be a 1-d sequence of at least 2 bead indices; got {path!r}"
        )
    p = p.astype(np.int64)
    if p.min() < 0 or p.max() >= network.n_beads:
        raise InvalidArgumentError(f"path refers to beads outside 0..{network.n_beads - 1}")
    if np.unique(p).size != p.size:
        raise InvalidArgumentError("path repeats a bead: a floor path must be a simple cycle")
    lookup = _contact_lookup(network)
    for a, b in zip(p, np.roll(p, -1), strict=True):
        if (int(a), int(b)) not in lookup:
            raise InvalidArgumentError(
                f"path beads {int(a)} and {int(b)} are consecutive but not in contact"
            )
    winding = path_winding(network, p)
    if winding != (1, 0):
        raise InvalidArgumentError(
            f"path must wrap x exactly once left to right and not wrap y; winding={winding}"
        )
    return p


def floor_cut_ends(network: ContactNetwork, path: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """The contact ends a floor path cuts (module docstring), without validating the path.

    Returns
    -------
    contacts : ndarray, shape (k,), int64
        Contact indices.
    ends : ndarray, shape (k,), int64
        0 or 1: which end (the path bead's) becomes inactive.
    """
    p = np.asarray(path, dtype=np.int64)
    on_path = np.zeros(network.n_beads, dtype=bool)
    on_path[p] = True
    c = network.contacts
    pos = network.positions
    prev_of = np.full(network.n_beads, -1, dtype=np.int64)
    next_of = np.full(network.n_beads, -1, dtype=np.int64)
    prev_of[p] = np.roll(p, 1)
    next_of[p] = np.roll(p, -1)
    out_c, out_e = [], []
    for end in (0, 1):
        a = c[:, end]
        other = c[:, 1 - end]
        sel = np.flatnonzero(on_path[a] & ~on_path[other])
        if sel.size == 0:
            continue
        a_s, o_s = a[sel], other[sel]

        def angle(target, a_s=a_s):
            d = minimum_image(pos[target] - pos[a_s], network.box, network.periodic)
            return np.arctan2(d[:, 1], d[:, 0])

        t_next = angle(next_of[a_s])
        sweep_p = np.mod(angle(prev_of[a_s]) - t_next, 2 * np.pi)
        sweep_c = np.mod(angle(o_s) - t_next, 2 * np.pi)
        up = sweep_c < sweep_p
        out_c.append(sel[up])
        out_e.append(np.full(int(up.sum()), end, dtype=np.int64))
    if not out_c:
        return np.zeros(0, np.int64), np.zeros(0, np.int64)
    return np.concatenate(out_c).astype(np.int64), np.concatenate(out_e)


def floor_from_path(network: ContactNetwork, path: Sequence[int]) -> ContactNetwork:
    """The floor network of a once-wrapping contact path (module docstring).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y, no cut ends, no fixed beads.
    path : sequence of int
        Cycle of beads, consecutive beads in contact, winding (1, 0).

    Returns
    -------
    ContactNetwork
        Same beads, contacts, positions and box; ``end_active`` with the path beads' ends of
        contacts to non-path beads above the path set to False. ``info`` gains
        ``boundary="floor"``, ``boundary_beads`` (path beads, ascending), ``floor_path`` (the
        cycle) and ``floor_height`` (mean centre height of the path beads, mean diameters).

    Raises
    ------
    ValueError
        If the network already has a boundary or the path is not a valid floor path.
    """
    _check_base(network)
    p = _validated_path(network, path)
    cut_c, cut_e = floor_cut_ends(network, p)
    active = np.ones((network.n_contacts, 2), dtype=bool)
    active[cut_c, cut_e] = False
    y = network.positions[p, 1]
    dy = minimum_image(np.column_stack([np.zeros_like(y), y - y[0]]), network.box, network.periodic)
    info = dict(network.info)
    info.update(
        boundary="floor",
        boundary_beads=sorted(int(i) for i in p),
        floor_path=[int(i) for i in p],
        floor_height=float(y[0] + dy[:, 1].mean()),
    )
    return network.replace(end_active=active, info=info)


def _path_profile(network: ContactNetwork, p: np.ndarray):
    """Unwrapped path nodes: x offsets from the first bead in [0, Lx] and heights, (p + 1,)."""
    steps = _path_steps(network, p)
    xy = network.positions[p[0]] + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    return xy[:, 0] - xy[0, 0], xy[:, 1], xy


def floor_frame(floor: ContactNetwork) -> ContactNetwork:
    """A floor network of :func:`floor_from_path` in the frame of its floor: floor at the bottom.

    The analogue of :func:`isostatic.floors.cuts.floor_cut`'s frame for a curved floor: x is
    unchanged; the path beads get their heights unwrapped along the cycle (consecutive path
    beads at their minimum-image offsets), and every other bead is moved by a multiple of Ly to
    lie in ``[y_p(x), y_p(x) + Ly)`` above the path's piecewise-linear height profile y_p
    (:func:`path_band`). Only positions change, by whole periods in y, so contact vectors
    (minimum image), M and every count are unchanged; the frame is what depth profiles and the
    choice of forcing beads ("interior": above the floor, upper half) need. The beads at the
    top rest against the floor from below through the periodic y axis, as for a straight cut.

    Parameters
    ----------
    floor : ContactNetwork
        Output of :func:`floor_from_path` (``info["floor_path"]``).

    Returns
    -------
    ContactNetwork
        ``info["floor_height"]`` is the mean unwrapped height of the path beads (mean
        diameters); ``info["frame"] = "floor"``.
    """
    if "floor_path" not in floor.info:
        raise InvalidArgumentError(
            "floor_frame needs a network from floor_from_path (info['floor_path'])"
        )
    p = np.asarray(floor.info["floor_path"], dtype=np.int64)
    xs, ys, xy = _path_profile(floor, p)
    lx, ly = floor.box
    x0 = xy[0, 0]
    dx_bead = np.mod(floor.positions[:, 0] - x0, lx)
    prof = np.interp(dx_bead, xs, ys)
    y = prof + np.mod(floor.positions[:, 1] - prof, ly)
    y[p] = ys[:-1]
    positions = np.column_stack([floor.positions[:, 0], y])
    info = dict(floor.info)
    info.update(floor_height=float(ys[:-1].mean()), frame="floor")
    return floor.replace(positions=positions, info=info)


# --------------------------------------------------------------------------- fast exact count
def band_beads(network: ContactNetwork, height: float, half_width: float) -> np.ndarray:
    """Beads whose centres lie within ``half_width`` of ``y = height`` (minimum image in y).

    Returns
    -------
    ndarray, shape (N,), bool
    """
    _check_band_fits(network, half_width)
    return np.abs(offset_from_line(network, float(height))) <= half_width


def path_band(network: ContactNetwork, path: Sequence[int], half_width: float) -> np.ndarray:
    """Beads within ``half_width`` in y of a floor path's height profile (a band that follows it).

    The path's bead centres, unwrapped along the cycle, define a piecewise-linear height
    y_p(x) over one period in x (single valued: every path step has dx > 0). A bead is in the
    band when ``|y - y_p(x)| <= half_width`` (minimum image in y); the path beads always are
    (for a path with a step of dx <= 0, e.g. a user's start path, the profile is not single
    valued and the band may be ragged, but it still holds the path, which is all a
    :class:`FloorNullCounter` needs to count exactly).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y.
    path : sequence of int, length p
        Floor cycle winding x once (not validated here).
    half_width : float
        Half height of the band (mean diameters).

    Returns
    -------
    ndarray, shape (N,), bool
    """
    _check_band_fits(network, half_width)
    p = np.asarray(path, dtype=np.int64)
    steps = _path_steps(network, p)
    xy = network.positions[p[0]] + np.vstack([np.zeros(2), np.cumsum(steps, axis=0)])
    x0 = xy[0, 0]
    # Node q sits at x offset xy[q, 0] - x0 in [0, Lx]; the closing node repeats node 0 at Lx.
    xs, ys = xy[:, 0] - x0, xy[:, 1]
    dx_bead = np.mod(network.positions[:, 0] - x0, network.box[0])
    band = np.abs(offset_from_line(network, np.interp(dx_bead, xs, ys))) <= half_width
    band[p] = True
    return band


def _check_band_fits(network: ContactNetwork, half_width: float) -> None:
    if not (math.isfinite(half_width) and half_width > 0):
        raise InvalidArgumentError(
            f"half_width must be finite and positive; got half_width={half_width!r}"
        )
    # Paths inside the band cannot wrap y as long as no contact bridges the gap the band
    # leaves in the periodic y direction.
    longest = float(np.linalg.norm(network.contact_vectors(), axis=1).max(initial=0.0))
    if 2 * half_width + 2 * longest >= network.box[1]:
        raise InvalidArgumentError(
            f"half_width={half_width!r} is too large for the box height {network.box[1]:.3g}: "
            f"the band must leave a gap of more than two contact lengths ({2 * longest:.3g}) "
            "so that paths cannot wrap y"
        )


def floor_key(network: ContactNetwork, path: Sequence[int]) -> tuple[int, ...]:
    """One key per distinct floor *network*: the sorted cut contact ends ``2 * contact + end``.

    Different cycles can cut exactly the same ends (a bead whose only contacts above lead to
    other path beads cuts nothing), and then give the same M; they are one floor.
    """
    contacts, ends = floor_cut_ends(network, path)
    return tuple(sorted((2 * contacts + ends).tolist()))


def canonical_path(path: Sequence[int]) -> tuple[int, ...]:
    """A floor cycle rotated to start at its smallest bead index: one key per distinct floor."""
    p = list(path)
    k = p.index(min(p))
    return tuple(p[k:] + p[:k])
