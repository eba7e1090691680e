"""Response vectors G and their depth profiles.

Light cones: :mod:`isostatic.observables.light_cone`;
the noise function: :mod:`isostatic.observables.noise`.

The response of a pack to an applied force F (paper Sec. II, Eqn. DefineG) is, for each contact,

    G_ij = f_ij / |F| * R_ij * n_ij (n_ij . F_hat),

located at the contact point; R_ij is the centre-to-centre length in mean bead diameters and
f_ij > 0 is compressive. G is quadratic in n_ij, so it does not depend on the orientation of a
contact. Summing G with the coarse-graining weights gives ``F_hat . sigma / |F|`` (Eqn.
ProportionalStress), so with the paper's sign convention (compression positive) a compressive
downward response has **negative** G_y: for the paper's 3-bead example G_A = (-1/4, -sqrt3/4).

Line-integral identity used throughout (and tested): along a horizontal line between the forcing
point and the floor, ``integral dx G_y = -F_hat . T / |F|`` where T is the force the material
above the line exerts on the material below it. For a unit force that is carried entirely to a
floor, ``T = F`` and the integral is **-1** whatever the direction of F.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork

__all__ = ["DepthProfile", "average_profiles", "depth_profile", "response_vectors"]


# ---------------------------------------------------------------------------- response vectors
def _as_stacked_forces(network: ContactNetwork, forces: np.ndarray) -> tuple[np.ndarray, bool]:
    f = np.asarray(forces, dtype=np.float64)
    n = network.n_contacts
    if f.ndim == 1 and f.shape == (n,):
        return f[None], False
    if f.ndim == 2 and f.shape[1] == n:
        return f, True
    raise InvalidArgumentError(
        f"forces must have shape (n,) = ({n},) or (k, {n}); got shape {f.shape}"
    )


def response_vectors(
    network: ContactNetwork, forces: np.ndarray, net_force: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Response vectors G of every contact and where they are located.

    Parameters
    ----------
    network : ContactNetwork
    forces : ndarray, shape (n,) or (k, n)
        Contact forces (f > 0 compressive), in units of the applied force, for one load or k.
    net_force : ndarray, shape (2,) or (k, 2)
        The net applied force F of each load (sum over beads), which sets |F| and F_hat.

    Returns
    -------
    G : ndarray, shape (n, 2) or (k, n, 2)
        ``f / |F| * R * n (n . F_hat)`` in mean bead diameters (R = contact length divided by
        ``network.mean_diameter``).
    locations : ndarray, shape (n, 2)
        Contact points (``network.contact_points()``, network length units, not wrapped).

    Raises
    ------
    ValueError
        If shapes do not match, values are not finite, or a net force is zero.
    """
    f, stacked = _as_stacked_forces(network, forces)
    F = np.asarray(net_force, dtype=np.float64)
    if stacked:
        if F.shape != (f.shape[0], 2):
            raise InvalidArgumentError(
                f"net_force must have shape (k, 2) = ({f.shape[0]}, 2) for stacked forces; "
                f"got shape {F.shape}"
            )
    else:
        if F.shape != (2,):
            raise InvalidArgumentError(f"net_force must have shape (2,); got shape {F.shape}")
        F = F[None]
    if not (np.all(np.isfinite(f)) and np.all(np.isfinite(F))):
        raise InvalidArgumentError("forces and net_force must be finite")
    magnitude = np.linalg.norm(F, axis=1)
    if np.any(magnitude == 0.0):
        raise InvalidArgumentError(
            f"net_force must be non-zero (|F| = 0 for load {int(np.argmin(magnitude))}): "
            "G is defined per unit applied force"
        )
    f_hat = F / magnitude[:, None]
    normals = network.contact_normals()
    lengths = network.contact_lengths() / network.mean_diameter
    projection = normals @ f_hat.T  # (n, k): n . F_hat
    scale = f * lengths[None, :] * projection.T / magnitude[:, None]  # (k, n)
    G = scale[:, :, None] * normals[None, :, :]
    locations = network.contact_points()
    return (G if stacked else G[0]), locations


# ---------------------------------------------------------------------------- depth profiles
@dataclasses.dataclass(frozen=True, eq=False)
class DepthProfile:
    """The response G binned along a horizontal line below the forcing point.

    Attributes
    ----------
    bin_edges : ndarray, shape (nbins + 1,)
        Bin edges in x relative to the forcing point (network length units).
    bin_centres : ndarray, shape (nbins,)
    profile : ndarray, shape (nbins, 2) or (k, nbins, 2)
        Line density of G: (sum of the weighted G in a bin) / (bin_width * strip_height);
        ``profile.sum(axis=-2) * bin_width`` estimates the line integral of ``F_hat . sigma / |F|``
        across the line (see the module docstring for its value).
    counts : ndarray, shape (nbins,), int
        Number of contacts with a non-zero weight in each bin.
    origin : (float, float)
        Forcing point.
    depth : float
        Distance of the line below the forcing point.
    bin_width : float
        Actual bin width (``span / nbins``).
    strip_height : float
    weighting : str
        ``"point"`` or ``"segment"``.
    requested_bin_width : float
        The ``bin_width`` asked for (differs from ``bin_width`` when the span is not a multiple).
    """

    bin_edges: np.ndarray
    bin_centres: np.ndarray
    profile: np.ndarray
    counts: np.ndarray
    origin: tuple[float, float]
    depth: float
    bin_width: float
    strip_height: float
    weighting: str
    requested_bin_width: float

    @property
    def integral(self) -> np.ndarray:
        """``sum(profile) * bin_width`` over the bins, shape (2,) or (k, 2)."""
        return self.profile.sum(axis=-2) * self.bin_width


def _wrap(d: np.ndarray, length: float) -> np.ndarray:
    return d - length * np.floor(d / length + 0.5)


def _interval_fraction(start: np.ndarray, step: np.ndarray, lo: float, hi: float) -> np.ndarray:
    """Fraction of s in [0, 1] with ``start + s * step`` in [lo, hi)."""
    frac = np.zeros(start.shape, dtype=np.float64)
    flat = step == 0.0
    frac[flat] = ((start[flat] >= lo) & (start[flat] < hi)).astype(np.float64)
    moving = ~flat
    s_lo = (lo - start[moving]) / step[moving]
    s_hi = (hi - start[moving]) / step[moving]
    a = np.clip(np.minimum(s_lo, s_hi), 0.0, 1.0)
    b = np.clip(np.maximum(s_lo, s_hi), 0.0, 1.0)
    frac[moving] = b - a
    return frac


def _check_positive(name: str, value: float) -> float:
    v = float(value)
    if not (np.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"{name} must be finite and positive; got {value!r}")
    return v


def _checked_profile_inputs(network, G, locations, origin, depth, bin_width, strip_height,
                            weighting, x_range):  # fmt: skip
    """Validated inputs of :func:`depth_profile`.

    Returns ``(G, locations, origin (2,), depth, bin_width, strip_height)`` as float64.
    """
    G = np.asarray(G, dtype=np.float64)
    n = network.n_contacts
    if G.shape[-2:] != (n, 2) or G.ndim not in (2, 3):
        raise InvalidArgumentError(
            f"G must have shape (n, 2) = ({n}, 2) or (k, {n}, 2); got {G.shape}"
        )
    locations = np.asarray(locations, dtype=np.float64)
    if locations.shape != (n, 2):
        raise InvalidArgumentError(f"locations must have shape ({n}, 2); got {locations.shape}")
    origin_arr = np.asarray(origin, dtype=np.float64)
    if origin_arr.shape != (2,) or not np.all(np.isfinite(origin_arr)):
        raise InvalidArgumentError(f"origin must be a finite (x, y) pair; got {origin!r}")
    depth = float(depth)
    if not (np.isfinite(depth) and depth >= 0):
        raise InvalidArgumentError(f"depth must be finite and non-negative; got {depth!r}")
    bw_requested = _check_positive("bin_width", bin_width)
    height = _check_positive("strip_height", strip_height)
    if weighting not in ("point", "segment"):
        raise InvalidArgumentError(f"weighting must be 'point' or 'segment'; got {weighting!r}")
    if x_range is not None:
        lo_x, hi_x = (float(x_range[0]), float(x_range[1]))
        if not (np.isfinite(lo_x) and np.isfinite(hi_x) and hi_x > lo_x):
            raise InvalidArgumentError(
                f"x_range must be (xmin, xmax) with xmin < xmax; got {x_range!r}"
            )

    return G, locations, origin_arr, depth, bw_requested, height


def _strip_weights(network, locations, y_line, height, weighting) -> np.ndarray:
    """Weight (n,) of each contact in the strip ``[-h/2, h/2)`` about the line ``y = y_line``."""
    periodic_y = network.periodic[1]
    if weighting == "point":
        dy = locations[:, 1] - y_line
        if periodic_y:
            dy = _wrap(dy, network.box[1])
        weight = ((dy >= -0.5 * height) & (dy < 0.5 * height)).astype(np.float64)
    else:
        start = network.positions[network.contacts[:, 0], 1] - y_line
        step = network.contact_vectors()[:, 1]
        if periodic_y:
            ly = network.box[1]
            start = _wrap(start, ly)
            weight = sum(
                _interval_fraction(start + shift * ly, step, -0.5 * height, 0.5 * height)
                for shift in (-1.0, 0.0, 1.0)
            )
        else:
            weight = _interval_fraction(start, step, -0.5 * height, 0.5 * height)
    return weight


def _bin_span(network, rel, in_strip, bw_requested, x_range) -> tuple[float, float, int]:
    """``(lo_x, hi_x, nbins)`` of the profile bins (relative to the origin)."""
    periodic_x = network.periodic[0]
    if x_range is None:
        if periodic_x:
            lo_x, hi_x = -0.5 * network.box[0], 0.5 * network.box[0]
            nbins = max(1, round((hi_x - lo_x) / bw_requested))
        else:
            half = float(np.max(np.abs(rel[in_strip, 0]))) if np.any(in_strip) else 0.0
            m = int(np.floor(half / bw_requested + 0.5))
            nbins = 2 * m + 1
            lo_x, hi_x = -(m + 0.5) * bw_requested, (m + 0.5) * bw_requested
    else:
        lo_x, hi_x = (float(x_range[0]), float(x_range[1]))
        nbins = max(1, round((hi_x - lo_x) / bw_requested))
    return lo_x, hi_x, nbins


def depth_profile(
    network: ContactNetwork,
    G: np.ndarray,
    locations: np.ndarray,
    origin: Sequence[float],
    depth: float,
    *,
    bin_width: float = 1.0,
    strip_height: float = 1.0,
    x_range: tuple[float, float] | None = None,
    weighting: str = "point",
) -> DepthProfile:
    """Profile of G along the horizontal line ``depth`` below ``origin``.

    Contacts are selected in a strip of height ``strip_height`` centred on
    ``y = origin_y - depth`` and binned by the x of their location relative to ``origin_x``
    (wrapped to the nearest image when the network is periodic in x; y is wrapped likewise when
    it is periodic in y).

    Parameters
    ----------
    network : ContactNetwork
    G : ndarray, shape (n, 2) or (k, n, 2)
        From :func:`response_vectors`.
    locations : ndarray, shape (n, 2)
        Contact points, from :func:`response_vectors`.
    origin : (x, y)
        The forcing point (e.g. the forced bead's centre), network length units.
    depth : float
        Distance below the forcing point (>= 0), network length units.
    bin_width : float
        Requested bin width. The span is cut into ``max(1, round(span / bin_width))`` equal bins;
        the actual width is stored in the result.
    strip_height : float
        Height of the strip of contacts contributing to the profile.
    x_range : (xmin, xmax), optional
        Span of the bins relative to ``origin_x``. Default: the whole periodic width
        ``(-Lx/2, Lx/2)`` when periodic in x, else a symmetric span with a bin centred on 0 that
        holds every contact of the strip.
    weighting : {"point", "segment"}
        ``"point"`` (the paper's): a contact counts fully when its contact point lies in the
        strip. ``"segment"``: a contact counts with the fraction of its centre-to-centre segment
        that lies in the strip (still binned at its contact point's x); then, for a strip that
        spans the full width, ``integral`` equals the line integral of ``F_hat . sigma / |F|``
        exactly (averaged over the strip height), e.g. ``integral[1] = -1`` for a unit force
        transmitted to a floor.

    Returns
    -------
    DepthProfile
        ``profile = (sum of weight * G in a bin) / (bin_width * strip_height)``.
    """
    G, locations, origin_arr, depth, bw_requested, height = _checked_profile_inputs(
        network, G, locations, origin, depth, bin_width, strip_height, weighting, x_range
    )
    periodic_x = network.periodic[0]
    y_line = origin_arr[1] - depth
    rel = locations - origin_arr
    if periodic_x:
        rel[:, 0] = _wrap(rel[:, 0], network.box[0])
    weight = _strip_weights(network, locations, y_line, height, weighting)
    in_strip = weight > 0
    lo_x, hi_x, nbins = _bin_span(network, rel, in_strip, bw_requested, x_range)
    edges = np.linspace(lo_x, hi_x, nbins + 1)
    bw = (hi_x - lo_x) / nbins
    idx = np.floor((rel[:, 0] - lo_x) / bw).astype(np.int64)
    # A point on the top edge of a periodic span is the same as one on its bottom edge.
    if periodic_x and x_range is None:
        idx = np.where(idx == nbins, 0, idx)
    use = in_strip & (idx >= 0) & (idx < nbins)
    counts = np.bincount(idx[use], minlength=nbins)
    stacked = G.ndim == 3
    Gs = G if stacked else G[None]
    weighted = Gs[:, use, :] * weight[use][None, :, None]
    prof = np.zeros((Gs.shape[0], nbins, 2))
    for comp in (0, 1):
        for k in range(Gs.shape[0]):
            prof[k, :, comp] = np.bincount(idx[use], weights=weighted[k, :, comp], minlength=nbins)
    prof /= bw * height
    return DepthProfile(
        bin_edges=edges,
        bin_centres=0.5 * (edges[:-1] + edges[1:]),
        profile=prof if stacked else prof[0],
        counts=counts,
        origin=(float(origin_arr[0]), float(origin_arr[1])),
        depth=depth,
        bin_width=float(bw),
        strip_height=height,
        weighting=weighting,
        requested_bin_width=bw_requested,
    )


def _stack_profiles(profiles: np.ndarray | Sequence[DepthProfile]) -> np.ndarray:
    if isinstance(profiles, np.ndarray):
        arr = np.asarray(profiles, dtype=np.float64)
    else:
        items = list(profiles)
        if items and all(isinstance(p, DepthProfile) for p in items):
            arr = np.stack([p.profile for p in items]).astype(np.float64)
        else:
            arr = np.asarray(items, dtype=np.float64)
    if arr.ndim not in (2, 3):
        raise InvalidArgumentError(
            f"profiles must have shape (R, nbins) or (R, nbins, 2); got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError("profiles must be finite")
    return arr


def average_profiles(
    profiles: np.ndarray | Sequence[DepthProfile],
) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of profiles over realisations.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins) or (R, nbins, 2), or a sequence of DepthProfile
        One profile per realisation, on common bins.

    Returns
    -------
    mean, standard_error : ndarray, shape (nbins,) or (nbins, 2)
        ``standard_error = std(ddof=1) / sqrt(R)``.
    """
    arr = _stack_profiles(profiles)
    r = arr.shape[0]
    if r < 2:
        raise InvalidArgumentError(
            f"profiles must hold at least 2 realisations for an error; got R = {r}"
        )
    return arr.mean(axis=0), arr.std(axis=0, ddof=1) / np.sqrt(r)
