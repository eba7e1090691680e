"""Boundaries of contact networks: floor cut, hard ceiling, hyperstatic comparison packs
(paper Sec. IV.A, Fig. AddFloor; Sec. V, Fig. HardTopContours).

Every operation returns a new :class:`~isostatic.network.ContactNetwork` with the same beads in
the same order; boundaries are expressed only through ``fixed`` (no force-balance rows) and
``end_active`` (a contact end left out of one bead's force balance), so the rigidity and force
code needs no special cases.

Floor cut (Fig. AddFloor)
-------------------------
A horizontal line ``y = height`` crosses a pack periodic in x and y. The beads it crosses
(``|y_i - height| < r_i``, minimum image along y) are the *boundary beads*. A boundary bead's
force balance leaves out its contacts with non-boundary beads above the line, while those beads
keep the contact: the boundary bead is their floor. Contacts between two boundary beads and
between a boundary bead and beads below the line are unchanged, so the boundary layer is at the
same time the top of the pack (it rests on the beads just below the line). M keeps its 2N rows
and n columns; only the entries of the cut ends become zero.

Hard ceiling
------------
The boundary beads of a floor-cut pack absorb any force (``fixed``): they are a rigid floor and,
through the periodic y axis, a rigid ceiling on top of the pack. A sequential pack (fixed floor
beads, free top) gets a ceiling of the same kind: its top surface layer is fixed (see
:func:`top_surface_beads`).
"""

from __future__ import annotations

import math

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork

__all__ = [
    "check_periodic_without_boundary",
    "floor_cut",
    "hard_ceiling",
    "offset_from_line",
    "straight_floor_beads",
    "top_surface_beads",
    "with_floor_and_ceiling",
]


def _check_height(height: float) -> float:
    if isinstance(height, bool | str | bytes):
        raise InvalidArgumentError(f"height must be a finite number; got height={height!r}")
    try:
        h = float(height)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(
            f"height must be a finite number; got height={height!r}"
        ) from exc
    if not math.isfinite(h):
        raise InvalidArgumentError(f"height must be a finite number; got height={height!r}")
    return h


def _reduced_height(network: ContactNetwork, height: float) -> float:
    """A finite height reduced modulo L_y into ``[0, L_y)`` on a pack periodic in y.

    ``math.fmod`` is exact, so a line at 1e15 cuts the same beads as the line at its remainder;
    computing ``y_i - 1e15`` first (as the minimum image would) loses every digit of ``y_i``.
    """
    h = _check_height(height)
    if network.periodic[1]:
        ly = network.box[1]
        h = math.fmod(h, ly)
        if h < 0:
            h += ly
        if h >= ly:  # -tiny + L_y rounds to L_y
            h -= ly
    return h


def offset_from_line(network: ContactNetwork, height) -> np.ndarray:
    """``y_i - height``, minimum image along y when y is periodic, shape (N,).

    ``height`` is a float, or an array of shape (N,) (one reference height per bead, e.g. a
    floor path's profile at each bead's x).
    """
    dy = network.positions[:, 1] - height
    if network.periodic[1]:
        ly = network.box[1]
        dy = dy - ly * np.floor(dy / ly + 0.5)
    return dy


def check_periodic_without_boundary(network: ContactNetwork, who: str) -> None:
    """Raise ValueError unless the network is periodic in x and y and has no boundary yet.

    ``who`` starts the message, e.g. ``"floor_cut needs"``.
    """
    if network.periodic != (True, True):
        raise InvalidArgumentError(
            f"{who} a network periodic in x and y; got periodic={network.periodic}"
        )
    if not np.all(network.end_active) or np.any(network.fixed):
        raise InvalidArgumentError(
            f"{who} a network without cut ends or fixed beads (it already has a "
            f"boundary: info['boundary']={network.info.get('boundary')!r})"
        )


def straight_floor_beads(network: ContactNetwork, height: float) -> np.ndarray:
    """Beads crossed by the horizontal line ``y = height``.

    Parameters
    ----------
    network : ContactNetwork
    height : float
        Height of the line (mean diameters).

    Returns
    -------
    ndarray, shape (k,), int64
        Ascending indices of the beads with ``|y_i - height| < r_i`` (minimum image along y when
        y is periodic).
    """
    h = _check_height(height)
    dy = offset_from_line(network, h)
    return np.flatnonzero(np.abs(dy) < network.radii).astype(np.int64)


def _cut_ends(network: ContactNetwork, boundary: np.ndarray, dy: np.ndarray) -> np.ndarray:
    """end_active after the floor-cut rule, shape (n, 2), for the given boundary mask."""
    c = network.contacts
    active = np.array(network.end_active, dtype=bool, copy=True)
    if c.shape[0] == 0:
        return active
    b0, b1 = boundary[c[:, 0]], boundary[c[:, 1]]
    above0, above1 = dy[c[:, 0]] > 0, dy[c[:, 1]] > 0
    # end 0 is a boundary bead, end 1 a non-boundary bead above the line: cut end 0.
    active[b0 & ~b1 & above1, 0] = False
    active[b1 & ~b0 & above0, 1] = False
    return active


def floor_cut(network: ContactNetwork, height: float = 0.0) -> ContactNetwork:
    """Cut a doubly periodic pack along ``y = height`` (paper Fig. AddFloor).

    Parameters
    ----------
    network : ContactNetwork
        Periodic in x and y, with no cut ends yet.
    height : float
        Height of the cutting line (mean diameters); finite. It is reduced modulo L_y into
        ``[0, L_y)`` first (the pack is periodic in y, so the line is the same), which keeps
        heights like 1e15 exact; heights already in ``[0, L_y)`` are used as given.

    Returns
    -------
    ContactNetwork
        Same beads (same order), same contacts (same order), ``periodic=(True, True)`` and the
        same box, so that contact vectors (minimum image) stay right for contacts across the cut.
        For every contact between a boundary bead A and a non-boundary bead C whose centre is
        above the line (minimum image), A's end is inactive; all other ends are unchanged.

        Frame: x is unchanged; y is unwrapped so that the floor is at the bottom and the pack
        runs upward. Boundary beads have ``y - height`` in ``(-r_i, r_i)`` (their minimum image
        offset from the line) and every other bead ``y - height = (y_i - height) mod Ly``, in
        ``[r_i, Ly - r_i]``. The pack thus spans ``height - r`` to ``height + Ly``; the beads at
        the top rest against the boundary beads from below, through the periodic y axis.

        ``info`` gains ``boundary="floor"``, ``floor_height`` (float, the reduced height) and
        ``boundary_beads`` (list of int).

    Raises
    ------
    InvalidArgumentError
        If the height is not a finite number.
    ValueError
        If the network is not periodic in both axes, already has cut ends or fixed beads, or the
        line crosses no bead.
    """
    _check_height(height)
    check_periodic_without_boundary(network, "floor_cut needs")
    h = _reduced_height(network, height)
    dy = offset_from_line(network, h)
    boundary = np.abs(dy) < network.radii
    if not np.any(boundary):
        raise InvalidArgumentError(f"the line y = height = {h!r} crosses no bead")
    ly = network.box[1]
    y_new = np.where(boundary, h + dy, h + np.mod(network.positions[:, 1] - h, ly))
    positions = np.column_stack([network.positions[:, 0], y_new])
    info = dict(network.info)
    info.update(
        boundary="floor",
        floor_height=h,
        boundary_beads=[int(i) for i in np.flatnonzero(boundary)],
    )
    return network.replace(
        positions=positions, end_active=_cut_ends(network, boundary, dy), info=info
    )


def top_surface_beads(network: ContactNetwork, *, depth: float = 1.0) -> np.ndarray:
    """Beads of the top surface layer of a pack with a free top.

    Bead i belongs to the layer when its top ``y_i + r_i`` lies within ``depth`` of the local top
    of the pack above it, ``h_i = max_j (y_j + r_j)`` over beads j whose horizontal distance
    (minimum image along periodic x) is below ``r_i + r_j`` (beads that overlap bead i's column).
    Only beads that are not already ``fixed`` are returned.

    Parameters
    ----------
    network : ContactNetwork
    depth : float
        Thickness of the layer (mean diameters), > 0; default 1 (one mean diameter).

    Returns
    -------
    ndarray, shape (k,), int64
        Ascending bead indices.
    """
    depth = float(depth)
    if not (math.isfinite(depth) and depth > 0):
        raise InvalidArgumentError(f"depth must be finite and positive; got depth={depth!r}")
    top = network.positions[:, 1] + network.radii
    layer = (top >= _local_tops(network, top) - depth) & ~network.fixed
    return np.flatnonzero(layer).astype(np.int64)


def _local_tops(network: ContactNetwork, top: np.ndarray) -> np.ndarray:
    """``h_i = max_j top_j`` over beads j with ``|x_j - x_i| < r_i + r_j`` (minimum image along
    a periodic x), shape (N,).

    Only beads within ``r_i + max(r)`` in x can qualify, so the candidates of bead i are a window
    of the beads sorted by x (three copies shifted by -L, 0, +L when x is periodic), scanned
    one offset at a time for all beads at once: O(N w) for windows of w beads, against O(N^2)
    for all pairs. The pair test itself is the all-pairs one, on the same minimum-image
    difference.
    """
    x, r = network.positions[:, 0], network.radii
    order = np.argsort(x, kind="stable")
    periodic, lx = bool(network.periodic[0]), float(network.box[0])
    shifts = (-lx, 0.0, lx) if periodic else (0.0,)
    cand = np.concatenate([order] * len(shifts))
    xc = np.concatenate([x[order] + s for s in shifts])
    # A margin of 1e-9 diameters around the window: the exact test below decides.
    reach = r + float(r.max()) + 1e-9
    lo = np.searchsorted(xc, x - reach, side="left")
    hi = np.searchsorted(xc, x + reach, side="right")
    local = np.full(x.size, -np.inf)
    for k in range(int((hi - lo).max(initial=0))):
        i = np.flatnonzero(lo + k < hi)
        j = cand[lo[i] + k]
        dx = x[j] - x[i]
        if periodic:
            dx -= lx * np.floor(dx / lx + 0.5)
        hit = np.abs(dx) < r[i] + r[j]
        i, j = i[hit], j[hit]  # one candidate per bead and offset: no repeated index
        local[i] = np.maximum(local[i], top[j])
    return local


def hard_ceiling(
    network: ContactNetwork, *, kind: str = "auto", depth: float = 1.0
) -> ContactNetwork:
    """Add a hard ceiling: boundary beads that absorb any force (``fixed``, no rows at all).

    Parameters
    ----------
    network : ContactNetwork
        A floor-cut network (``info["boundary"] == "floor"``) or a sequential pack (fixed floor,
        free top; ``info["builder"] == "sequential"``).
    kind : {"auto", "floor_cut", "sequential"}
        Which construction to use; ``"auto"`` decides from ``info``.
    depth : float
        Sequential packs only: thickness of the fixed top layer (:func:`top_surface_beads`),
        mean diameters.

    Returns
    -------
    ContactNetwork
        ``floor_cut``: the boundary beads become fixed (floor and, through periodic y, ceiling);
        every end and contact is unchanged. ``info["boundary"] = "floor+ceiling"`` and
        ``info["ceiling_beads"]`` = the boundary beads.
        ``sequential``: the top surface layer becomes fixed (Sec. V, Fig. HardTopContours);
        ``info["boundary"] = "floor+ceiling"``, ``info["ceiling_beads"]`` and
        ``info["ceiling_depth"]``.
        Contacts among fixed beads are kept (their columns are zero; they carry no force).
    """
    if kind not in ("auto", "floor_cut", "sequential"):
        raise InvalidArgumentError(
            f"kind must be 'auto', 'floor_cut' or 'sequential'; got kind={kind!r}"
        )
    if kind == "auto":
        if network.info.get("boundary") == "floor":
            kind = "floor_cut"
        elif network.info.get("builder") == "sequential" and "boundary" not in network.info:
            kind = "sequential"
        else:
            raise InvalidArgumentError(
                "hard_ceiling needs a floor-cut network (info['boundary']='floor') or a "
                f"sequential pack; got builder={network.info.get('builder')!r}, "
                f"boundary={network.info.get('boundary')!r}"
            )
    fixed = np.array(network.fixed, dtype=bool, copy=True)
    info = dict(network.info)
    if kind == "floor_cut":
        if network.info.get("boundary") != "floor":
            raise InvalidArgumentError(
                "kind='floor_cut' needs info['boundary']='floor'; got "
                f"{network.info.get('boundary')!r}"
            )
        beads = np.asarray(network.info["boundary_beads"], dtype=np.int64)
    else:
        beads = top_surface_beads(network, depth=depth)
        info["ceiling_depth"] = float(depth)
    fixed[beads] = True
    info.update(boundary="floor+ceiling", ceiling_beads=[int(i) for i in beads])
    return network.replace(fixed=fixed, info=info)


def with_floor_and_ceiling(network: ContactNetwork, *, floor_height: float = 0.0) -> ContactNetwork:
    """The network with a floor and a hard ceiling, as the moduli procedure needs it.

    A doubly periodic network without boundary is cut at ``floor_height`` and its boundary beads
    fixed; a floor-cut network gets its ceiling; a ``"floor+ceiling"`` network is returned as is.
    """
    boundary = network.info.get("boundary")
    if boundary == "floor+ceiling":
        if "floor_height" not in network.info:
            raise InvalidArgumentError(
                "the moduli procedure needs a floor-cut network (info['floor_height'] missing); "
                "sequential packs with a ceiling are not supported"
            )
        return network
    if boundary == "floor":
        return hard_ceiling(network)
    if boundary is None:
        return hard_ceiling(floor_cut(network, floor_height))
    raise InvalidArgumentError(f"unsupported boundary info['boundary']={boundary!r}")
