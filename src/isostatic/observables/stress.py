"""Coarse-grained stress from contact forces (paper Eqns. StressFromContactForces and
CoarseGrainDefinition) and region-averaged stress (paper Sec. V.A).

With the disk kernel ``Phi = 1 / (pi w^2)`` for ``r < w``, the stress at x is

    sigma_ab(x) = sum_c f_c |R_c| (n_c)_a (n_c)_b * chord_c(x) / (|R_c| pi w^2)
                = sum_c f_c (n_c)_a (n_c)_b * chord_c(x) / (pi w^2),

where chord_c(x) is the length of the centre-to-centre segment of contact c inside the disk of
radius w about x, computed exactly. Stress is compression-positive (f > 0 compressive) and has
units of force per length (2-D), lengths in the network's units (mean bead diameters).
Across a horizontal line, ``integral dx sigma_{y b} = -T_b`` with T the force exerted by the
material above the line on the material below (so ``+1`` in sigma_yy for a unit downward load).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork

__all__ = ["chord_length", "coarse_grained_stress", "region_average_stress"]


def chord_length(
    centres: np.ndarray, starts: np.ndarray, ends: np.ndarray, radius: float
) -> np.ndarray:
    """Length of each segment ``[start, end]`` inside the disk of ``radius`` about its centre.

    Parameters
    ----------
    centres, starts, ends : ndarray, shape (m, 2)
        Disk centres and segment end points (broadcastable against each other).
    radius : float
        Disk radius (> 0).

    Returns
    -------
    ndarray, shape (m,)
        Chord lengths, in the same unit as the inputs.
    """
    c = np.asarray(centres, dtype=np.float64)
    a = np.asarray(starts, dtype=np.float64)
    b = np.asarray(ends, dtype=np.float64)
    d = b - a
    length = np.hypot(d[..., 0], d[..., 1])
    safe = np.where(length > 0, length, 1.0)
    u = d / safe[..., None]
    rel = c - a
    t0 = rel[..., 0] * u[..., 0] + rel[..., 1] * u[..., 1]
    perp2 = rel[..., 0] ** 2 + rel[..., 1] ** 2 - t0**2
    half2 = radius**2 - perp2
    half = np.sqrt(np.clip(half2, 0.0, None))
    lo = np.maximum(t0 - half, 0.0)
    hi = np.minimum(t0 + half, length)
    chord = np.clip(hi - lo, 0.0, None)
    return np.where((half2 > 0) & (length > 0), chord, 0.0)


def _stacked(network: ContactNetwork, forces: np.ndarray) -> tuple[np.ndarray, bool]:
    f = np.asarray(forces, dtype=np.float64)
    n = network.n_contacts
    if f.ndim == 1 and f.shape == (n,):
        stacked = False
        f = f[None]
    elif f.ndim == 2 and f.shape[1] == n:
        stacked = True
    else:
        raise InvalidArgumentError(
            f"forces must have shape (n,) = ({n},) or (k, {n}); got shape {f.shape}"
        )
    if not np.all(np.isfinite(f)):
        raise InvalidArgumentError("forces must be finite")
    return f, stacked


def _dyads(network: ContactNetwork) -> np.ndarray:
    """(n, 3): n_x n_x, n_x n_y, n_y n_y."""
    nrm = network.contact_normals()
    return np.column_stack([nrm[:, 0] ** 2, nrm[:, 0] * nrm[:, 1], nrm[:, 1] ** 2])


def _to_tensor(comp: np.ndarray) -> np.ndarray:
    """(..., 3) -> (..., 2, 2)."""
    out = np.empty((*comp.shape[:-1], 2, 2))
    out[..., 0, 0] = comp[..., 0]
    out[..., 0, 1] = comp[..., 1]
    out[..., 1, 0] = comp[..., 1]
    out[..., 1, 1] = comp[..., 2]
    return out


def _weighted_sum(weights: sp.spmatrix, f: np.ndarray, dyads: np.ndarray) -> np.ndarray:
    """sum_c W[p, c] f[k, c] dyad[c, :] -> (k, P, 3)."""
    k, n = f.shape
    rhs = (f.T[:, :, None] * dyads[:, None, :]).reshape(n, k * 3)
    out = np.asarray(weights @ rhs).reshape(weights.shape[0], k, 3)
    return out.transpose(1, 0, 2)


def coarse_grained_stress(
    network: ContactNetwork, forces: np.ndarray, points: np.ndarray, width: float
) -> np.ndarray:
    """Coarse-grained stress with the paper's disk kernel of radius ``width``, computed exactly.

    Parameters
    ----------
    network : ContactNetwork
    forces : ndarray, shape (n,) or (k, n)
        Contact forces (f > 0 compressive).
    points : ndarray, shape (P, 2)
        Where to evaluate sigma (network length units). Along periodic axes the points and the
        segments are compared through all periodic images, so points near (or outside) an edge
        see the segments across it.
    width : float
        Kernel radius w (> 0), network length units.

    Returns
    -------
    ndarray, shape (P, 2, 2) or (k, P, 2, 2)
        sigma_ab in force per length; symmetric.

    Notes
    -----
    Candidate (point, segment) pairs come from a KD-tree on the segment midpoints (and their
    periodic images) queried with radius ``w + max |R| / 2``; the chord of each pair is then
    exact (segment-circle intersection).
    """
    f, stacked = _stacked(network, forces)
    w = float(width)
    if not (np.isfinite(w) and w > 0):
        raise InvalidArgumentError(f"width must be finite and positive; got {width!r}")
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or not np.all(np.isfinite(pts)):
        raise InvalidArgumentError(
            f"points must be a finite array of shape (P, 2); got shape {pts.shape}"
        )
    n = network.n_contacts
    n_pts = pts.shape[0]
    if n == 0 or n_pts == 0:
        out = np.zeros((f.shape[0], n_pts, 2, 2))
        return out if stacked else out[0]

    vec = network.contact_vectors()
    starts = network.positions[network.contacts[:, 0]].copy()
    mids = starts + 0.5 * vec
    half_len = 0.5 * np.hypot(vec[:, 0], vec[:, 1])
    reach = w + float(half_len.max())

    pts_w = pts.copy()
    shifts_per_axis = []
    for axis in (0, 1):
        if network.periodic[axis]:
            length = network.box[axis]
            # Wrap both points and midpoints into [0, L) and add enough images of the segments
            # that every copy within ``reach`` of a wrapped point is present.
            pts_w[:, axis] = np.mod(pts_w[:, axis], length)
            wrapped = np.mod(mids[:, axis], length)
            starts[:, axis] += wrapped - mids[:, axis]
            mids[:, axis] = wrapped
            m = int(np.ceil(reach / length))
            shifts_per_axis.append(length * np.arange(-m, m + 1, dtype=np.float64))
        else:
            shifts_per_axis.append(np.zeros(1))
    sx, sy = np.meshgrid(shifts_per_axis[0], shifts_per_axis[1], indexing="ij")
    shifts = np.column_stack([sx.ravel(), sy.ravel()])  # (S, 2)
    img_mids = (mids[None, :, :] + shifts[:, None, :]).reshape(-1, 2)
    img_starts = (starts[None, :, :] + shifts[:, None, :]).reshape(-1, 2)
    img_contact = np.tile(np.arange(n), shifts.shape[0])

    from scipy.spatial import cKDTree  # lazy: keeps `import isostatic` light

    seg_tree = cKDTree(img_mids)
    pt_tree = cKDTree(pts_w)
    pairs = pt_tree.sparse_distance_matrix(seg_tree, reach, output_type="ndarray")
    p_idx = pairs["i"].astype(np.int64)
    s_idx = pairs["j"].astype(np.int64)
    c_idx = img_contact[s_idx]
    a = img_starts[s_idx]
    chord = chord_length(pts_w[p_idx], a, a + vec[c_idx], w)
    keep = chord > 0
    weights = sp.csr_matrix(
        (chord[keep] / (np.pi * w * w), (p_idx[keep], c_idx[keep])), shape=(n_pts, n)
    )
    comp = _weighted_sum(weights, f, _dyads(network))
    out = _to_tensor(comp)
    return out if stacked else out[0]


def _segment_fraction_in_box(
    a: np.ndarray, d: np.ndarray, lo: np.ndarray, hi: np.ndarray
) -> np.ndarray:
    """Fraction s in [0, 1] of ``a + s d`` inside [lo, hi) per axis (Liang-Barsky clipping)."""
    s0 = np.zeros(a.shape[0])
    s1 = np.ones(a.shape[0])
    inside = np.ones(a.shape[0], dtype=bool)
    for axis in (0, 1):
        da = d[:, axis]
        pa = a[:, axis]
        flat = da == 0
        inside &= ~flat | ((pa >= lo[axis]) & (pa < hi[axis]))
        with np.errstate(divide="ignore", invalid="ignore"):
            t_lo = (lo[axis] - pa) / da
            t_hi = (hi[axis] - pa) / da
        enter = np.where(flat, 0.0, np.minimum(t_lo, t_hi))
        leave = np.where(flat, 1.0, np.maximum(t_lo, t_hi))
        s0 = np.maximum(s0, enter)
        s1 = np.minimum(s1, leave)
    return np.where(inside, np.clip(s1 - s0, 0.0, None), 0.0)


def region_average_stress(
    network: ContactNetwork,
    forces: np.ndarray,
    region: tuple[float, float, float, float],
    *,
    weighting: str = "point",
) -> np.ndarray:
    """Average stress over a rectangle, ``sigma_ab = (1/A) sum_c w_c f_c |R_c| n_a n_b``.

    Parameters
    ----------
    network : ContactNetwork
    forces : ndarray, shape (n,) or (k, n)
    region : (x0, x1, y0, y1)
        Rectangle ``x0 <= x < x1``, ``y0 <= y < y1`` (network length units), area A. Along a
        periodic axis positions are compared modulo the box length (the extent must not exceed it).
    weighting : {"point", "segment"}
        ``"point"`` (paper Sec. V.A): w_c = 1 when contact c's contact point lies in the region,
        else 0. ``"segment"``: w_c = fraction of the centre-to-centre segment inside the region
        (summed over periodic images), i.e. the disk-kernel formula with the rectangle's
        indicator as kernel, exact for the region's integral of the stress.

    Returns
    -------
    ndarray, shape (2, 2) or (k, 2, 2)
        Force per length, compression-positive.
    """
    f, stacked = _stacked(network, forces)
    try:
        x0, x1, y0, y1 = (float(v) for v in region)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError(f"region must be (x0, x1, y0, y1); got {region!r}") from exc
    if not all(np.isfinite(v) for v in (x0, x1, y0, y1)) or x1 <= x0 or y1 <= y0:
        raise InvalidArgumentError(
            f"region must be finite with x0 < x1 and y0 < y1; got {region!r}"
        )
    if weighting not in ("point", "segment"):
        raise InvalidArgumentError(f"weighting must be 'point' or 'segment'; got {weighting!r}")
    lo = np.array([x0, y0])
    hi = np.array([x1, y1])
    for axis in (0, 1):
        if network.periodic[axis] and hi[axis] - lo[axis] > network.box[axis] * (1 + 1e-12):
            raise InvalidArgumentError(
                f"region extent along {'xy'[axis]} ({hi[axis] - lo[axis]}) exceeds the periodic "
                f"box length {network.box[axis]}"
            )
    area = (x1 - x0) * (y1 - y0)
    vec = network.contact_vectors()
    lengths = np.hypot(vec[:, 0], vec[:, 1])
    if weighting == "point":
        p = network.contact_points()
        inside = np.ones(network.n_contacts, dtype=bool)
        for axis in (0, 1):
            q = p[:, axis]
            if network.periodic[axis]:
                q = lo[axis] + np.mod(q - lo[axis], network.box[axis])
            inside &= (q >= lo[axis]) & (q < hi[axis])
        weight = inside.astype(np.float64)
    else:
        a = network.positions[network.contacts[:, 0]].copy()
        shift_lists = []
        for axis in (0, 1):
            if network.periodic[axis]:
                length = network.box[axis]
                a[:, axis] = lo[axis] + np.mod(a[:, axis] - lo[axis], length)
                shift_lists.append(length * np.array([-1.0, 0.0, 1.0]))
            else:
                shift_lists.append(np.zeros(1))
        weight = np.zeros(network.n_contacts)
        for sx in shift_lists[0]:
            for sy in shift_lists[1]:
                weight += _segment_fraction_in_box(a + np.array([sx, sy]), vec, lo, hi)
    comp = (f * (weight * lengths)[None, :]) @ _dyads(network) / area  # (k, 3)
    out = _to_tensor(comp)
    return out if stacked else out[0]
