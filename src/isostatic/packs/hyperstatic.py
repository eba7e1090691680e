"""Hyperstatic comparison packs (paper Sec. V, Figs. HardTopResponse and
CompareDensityOfStates): the same beads with contacts between all nearest-neighbour pairs.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from isostatic.errors import InvalidArgumentError
from isostatic.floors.cuts import _cut_ends, offset_from_line
from isostatic.network import ContactNetwork, minimum_image

__all__ = ["nearest_neighbour_contacts"]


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
        raise InvalidArgumentError(f"factor must be finite and >= 1; got factor={factor!r}")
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
