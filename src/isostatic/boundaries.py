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
from scipy.spatial import cKDTree

from .network import ContactNetwork, minimum_image

__all__ = [
    "check_periodic_without_boundary",
    "floor_cut",
    "hard_ceiling",
    "nearest_neighbour_contacts",
    "offset_from_line",
    "periodic_triangular_lattice",
    "straight_floor_beads",
    "top_surface_beads",
]


def _check_height(height: float) -> float:
    try:
        h = float(height)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"height must be a finite number; got height={height!r}") from exc
    if not math.isfinite(h):
        raise ValueError(f"height must be a finite number; got height={height!r}")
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
        raise ValueError(f"{who} a network periodic in x and y; got periodic={network.periodic}")
    if not np.all(network.end_active) or np.any(network.fixed):
        raise ValueError(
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
        Height of the cutting line (mean diameters).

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

        ``info`` gains ``boundary="floor"``, ``floor_height`` (float) and ``boundary_beads``
        (list of int).

    Raises
    ------
    ValueError
        If the network is not periodic in both axes, already has cut ends or fixed beads, or the
        line crosses no bead.
    """
    h = _check_height(height)
    check_periodic_without_boundary(network, "floor_cut needs")
    dy = offset_from_line(network, h)
    boundary = np.abs(dy) < network.radii
    if not np.any(boundary):
        raise ValueError(f"the line y = height = {h!r} crosses no bead")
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
        raise ValueError(f"depth must be finite and positive; got depth={depth!r}")
    x = network.positions[:, 0]
    top = network.positions[:, 1] + network.radii
    r = network.radii
    local_top = np.empty(x.size)
    for start in range(0, x.size, 512):  # blocks keep the memory at 512 N
        sl = slice(start, start + 512)
        dx = x[None, :] - x[sl, None]
        if network.periodic[0]:
            lx = network.box[0]
            dx -= lx * np.floor(dx / lx + 0.5)
        overlap = np.abs(dx) < (r[sl, None] + r[None, :])
        local_top[sl] = np.max(np.where(overlap, top[None, :], -np.inf), axis=1)
    layer = (top >= local_top - depth) & ~network.fixed
    return np.flatnonzero(layer).astype(np.int64)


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
        raise ValueError(f"kind must be 'auto', 'floor_cut' or 'sequential'; got kind={kind!r}")
    if kind == "auto":
        if network.info.get("boundary") == "floor":
            kind = "floor_cut"
        elif network.info.get("builder") == "sequential" and "boundary" not in network.info:
            kind = "sequential"
        else:
            raise ValueError(
                "hard_ceiling needs a floor-cut network (info['boundary']='floor') or a "
                f"sequential pack; got builder={network.info.get('builder')!r}, "
                f"boundary={network.info.get('boundary')!r}"
            )
    fixed = np.array(network.fixed, dtype=bool, copy=True)
    info = dict(network.info)
    if kind == "floor_cut":
        if network.info.get("boundary") != "floor":
            raise ValueError(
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


def nearest_neighbour_contacts(network: ContactNetwork, *, factor: float = 1.2) -> ContactNetwork:
    """Hyperstatic comparison pack: add contacts between all nearest-neighbour pairs.

    A pair (i, j) is a nearest-neighbour pair when its centre distance (minimum image) is below
    ``factor * (r_i + r_j)``. Existing contacts keep their order and ends; the new pairs are
    appended in ascending (i, j) order. Pairs of two fixed beads are not added (they carry no
    force). On a floor-cut network the floor-cut rule is applied to the new contacts too.
    Measured coordination Z = 2 n / N on a jammed bidisperse (alpha = 1.4) pack of N' = 247
    (seed 3; isostatic Z = 4): factor 1.1 -> 4.73, 1.2 -> 5.09, 1.3 -> 5.34, 1.35 -> 5.54,
    1.4 -> 5.68. The paper's hyperstatic packs have Z ~ 5.6-5.7, i.e. ``factor ~ 1.4``; the
    default 1.2 (Z ~ 5.1) is kept for API compatibility. On a perfect triangular lattice any
    factor below sqrt(3) adds nothing (second neighbours are sqrt(3) apart).

    Parameters
    ----------
    network : ContactNetwork
    factor : float
        Distance threshold relative to the sum of radii, >= 1 (default 1.2).

    Returns
    -------
    ContactNetwork
        ``info["hyperstatic_factor"]`` and ``info["added_contacts"]`` are recorded.
    """
    factor = float(factor)
    if not (math.isfinite(factor) and factor >= 1.0):
        raise ValueError(f"factor must be finite and >= 1; got factor={factor!r}")
    pos = np.array(network.positions, copy=True)
    n_beads = network.n_beads
    r = network.radii
    reach = factor * 2.0 * float(r.max())
    span = pos.max(axis=0) - pos.min(axis=0) + 4.0 * reach + 1.0
    boxsize = np.empty(2)
    for axis in (0, 1):
        if network.periodic[axis]:
            boxsize[axis] = network.box[axis]
            pos[:, axis] = np.mod(pos[:, axis], boxsize[axis])
        else:
            boxsize[axis] = 2.0 * span[axis]
            pos[:, axis] = pos[:, axis] - pos[:, axis].min() + reach
    tree = cKDTree(pos, boxsize=boxsize)
    pairs = tree.query_pairs(reach, output_type="ndarray")
    if pairs.size:
        pairs = np.sort(pairs, axis=1)
        d = minimum_image(
            network.positions[pairs[:, 1]] - network.positions[pairs[:, 0]],
            network.box,
            network.periodic,
        )
        keep = np.hypot(d[:, 0], d[:, 1]) < factor * (r[pairs[:, 0]] + r[pairs[:, 1]])
        keep &= ~(network.fixed[pairs[:, 0]] & network.fixed[pairs[:, 1]])
        pairs = pairs[keep]
        existing = np.sort(network.contacts, axis=1)
        key_old = existing[:, 0] * n_beads + existing[:, 1]
        key_new = pairs[:, 0] * n_beads + pairs[:, 1]
        pairs = pairs[~np.isin(key_new, key_old)]
        pairs = pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]
    else:
        pairs = np.zeros((0, 2), dtype=np.int64)
    contacts = np.vstack([network.contacts, pairs.astype(np.int64)])
    end_active = np.vstack([network.end_active, np.ones((pairs.shape[0], 2), dtype=bool)])
    info = dict(network.info)
    info.update(hyperstatic_factor=factor, added_contacts=int(pairs.shape[0]))
    out = network.replace(contacts=contacts, end_active=end_active, info=info)
    if network.info.get("boundary") in ("floor", "floor+ceiling") and "floor_height" in info:
        boundary = np.zeros(n_beads, dtype=bool)
        boundary[np.asarray(info["boundary_beads"], dtype=np.int64)] = True
        dy = offset_from_line(out, float(info["floor_height"]))
        cut = _cut_ends(out, boundary, dy)
        cut[: network.n_contacts] = network.end_active
        out = out.replace(end_active=cut)
    return out


def periodic_triangular_lattice(columns: int, rows: int) -> ContactNetwork:
    """A perfect doubly periodic triangular lattice of equal touching disks.

    Parameters
    ----------
    columns : int
        Beads per horizontal row (>= 3).
    rows : int
        Number of rows, even (>= 4) so that the stacking closes periodically.

    Returns
    -------
    ContactNetwork
        ``N = columns * rows`` beads of radius 1/2 (diameter 1, the length unit), row r at
        ``y = (r + 1/2) sqrt(3)/2``, with the odd rows shifted by 1/2 in x; box
        ``(columns, rows sqrt(3)/2)``, periodic in x and y; the ``3 N`` nearest-neighbour
        contacts (Z = 6). Horizontal rows of bead centres lie at heights ``(r + 1/2) sqrt(3)/2``
        so that ``y = 0`` falls between rows.
    """
    columns, rows = int(columns), int(rows)
    if columns < 3:
        raise ValueError(f"columns must be >= 3; got columns={columns}")
    if rows < 4 or rows % 2:
        raise ValueError(f"rows must be even and >= 4; got rows={rows}")
    h = math.sqrt(3.0) / 2.0
    r_idx, c_idx = np.divmod(np.arange(rows * columns), columns)
    x = c_idx + 0.5 * (r_idx % 2) + 0.25
    y = (r_idx + 0.5) * h
    index = r_idx * columns + c_idx

    def at(rr, cc):
        return np.mod(rr, rows) * columns + np.mod(cc, columns)

    # Even rows: up-left neighbour is column c-1 of the next row; odd rows: column c.
    shift = r_idx % 2
    right = at(r_idx, c_idx + 1)
    up_left = at(r_idx + 1, c_idx - 1 + shift)
    up_right = at(r_idx + 1, c_idx + shift)
    contacts = np.vstack(
        [
            np.column_stack([index, right]),
            np.column_stack([index, up_left]),
            np.column_stack([index, up_right]),
        ]
    )
    return ContactNetwork(
        positions=np.column_stack([x, y]),
        radii=np.full(rows * columns, 0.5),
        contacts=contacts,
        box=(float(columns), rows * h),
        periodic=(True, True),
        info={"builder": "triangular_lattice", "columns": columns, "rows": rows},
    )
