"""Contact-angle statistics (paper Sec. VI, Figs. PeakedPofTheta and VeryBidisperseAngles).

Two angles describe a contact between beads i and j with unit normal ``n_ij`` (i to j):

* the *folded* angle ``theta`` in [0, pi/2] between the line of centres and the vertical axis
  (:func:`contact_angles`); its mean is the paper's ``<theta>`` of Table AnglesVsPeakPositions;
* the *end-resolved* angle, measured at each end from the upward vertical, in [0, pi]
  (:func:`contact_angles_from_beads`): bead i sees ``theta_i`` and bead j sees
  ``pi - theta_i``, so the pooled distribution is symmetric about pi/2 (Fig. PeakedPofTheta).

Conventions shared by the statistics:

* Contacts touching a fixed bead (a floor or ceiling bead) are excluded unless
  ``include_fixed=True``: the paper measures bead-bead contacts in the packs. When they are
  included, both ends count, so the distribution stays symmetric. Contacts whose end is cut
  (``end_active == False``, the floor cut of a periodic pack) are ordinary bead-bead contacts
  geometrically and are always counted.
* ``networks`` is one :class:`~isostatic.network.ContactNetwork` or an iterable of them; end
  angles are pooled over all packs.
* Densities are per radian and normalised by the total number of pooled end angles, so they
  integrate to the fraction of angles inside the bin edges (1 for edges spanning [0, pi]).
* Means are in degrees. Each pack's mean is computed over its contacts, the packs are averaged
  with equal weight, and the uncertainty is the standard error over packs,
  ``std(pack means, ddof=1) / sqrt(P)``; it is ``nan`` for a single pack (contacts within a
  pack are correlated, so a per-contact error bar would be misleading).
* Size classes: a bead is *large* when its radius exceeds ``threshold`` (mean diameters). By
  default the threshold is, per pack, the midpoint between the smallest and largest radius of
  the free beads: the natural split of a bidisperse pack. Give ``threshold`` for polydisperse
  packs.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import NamedTuple

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork

__all__ = [
    "AngleDistribution",
    "BondOrderProfile",
    "MeanAngle",
    "SizeResolvedAngles",
    "angle_distribution",
    "bond_order_profile",
    "contact_angles",
    "contact_angles_from_beads",
    "force_carrying_fractions",
    "large_beads",
    "mean_contact_angle",
    "mean_downward_angle",
    "size_resolved_angle_distribution",
]


_TIE = 1e-12


class AngleDistribution(NamedTuple):
    """P(theta) on bins: ``density`` (per radian, shape (B,)) and ``edges`` (radians, (B+1,))."""

    density: np.ndarray
    edges: np.ndarray


class SizeResolvedAngles(NamedTuple):
    """P(theta) split by the size class of the bead at each contact end.

    ``small + large == total`` bin by bin. Densities are per radian, shape (B,); ``edges`` in
    radians, shape (B+1,); ``fraction_large`` is the fraction of all pooled contact ends that
    belong to large beads.
    """

    edges: np.ndarray
    total: np.ndarray
    small: np.ndarray
    large: np.ndarray
    fraction_large: float


class MeanAngle(NamedTuple):
    """A mean angle and its standard error over packs, both in degrees."""

    mean: float
    sem: float


# ---------------------------------------------------------------------------- per network
def contact_angles(network: ContactNetwork) -> np.ndarray:
    """Angle of every contact's line of centres with the vertical axis, folded into [0, pi/2].

    Parameters
    ----------
    network : ContactNetwork

    Returns
    -------
    ndarray, shape (n,), float64
        Radians; 0 for a vertical contact, pi/2 for a horizontal one. All contacts, including
        those touching fixed beads (filter with ``network.fixed`` if needed).
    """
    n = network.contact_normals()
    # arctan2 is exact at both ends of the range where arccos(|n_y|) loses digits.
    return np.arctan2(np.abs(n[:, 0]), np.abs(n[:, 1]))


def contact_angles_from_beads(network: ContactNetwork) -> np.ndarray:
    """Angle of each contact at each of its ends, measured from the upward vertical.

    Parameters
    ----------
    network : ContactNetwork

    Returns
    -------
    ndarray, shape (n, 2), float64
        ``angles[c, k]`` (radians, in [0, pi]) is the angle between the upward vertical and
        the direction from bead ``contacts[c, k]`` to its partner: 0 for a partner straight
        above, pi for one straight below. ``angles[:, 0] + angles[:, 1] == pi``.
    """
    n = network.contact_normals()
    ax = np.abs(n[:, 0])
    return np.column_stack([np.arctan2(ax, n[:, 1]), np.arctan2(ax, -n[:, 1])])


def large_beads(network: ContactNetwork, threshold: float | None = None) -> np.ndarray:
    """Which beads are large: radius strictly above ``threshold``.

    Parameters
    ----------
    network : ContactNetwork
    threshold : float, optional
        Radius (mean diameters). Default: midpoint of the smallest and largest radius among the
        free beads (all beads if every bead is fixed), which splits a bidisperse pack in two;
        a monodisperse pack then has no large bead.

    Returns
    -------
    ndarray, shape (N,), bool
    """
    if threshold is None:
        r = network.radii[~network.fixed] if np.any(~network.fixed) else network.radii
        threshold = 0.5 * (float(r.min()) + float(r.max())) if r.size else 0.0
    else:
        threshold = _check_threshold(threshold)
    return network.radii > threshold


# ---------------------------------------------------------------------------- pooled statistics
def angle_distribution(
    networks: ContactNetwork | Iterable[ContactNetwork],
    bins: int | np.ndarray = 90,
    *,
    include_fixed: bool = False,
) -> AngleDistribution:
    """End-resolved contact-angle density P(theta) on [0, pi], pooled over packs.

    Every counted contact contributes ``theta`` and ``pi - theta``
    (:func:`contact_angles_from_beads`), so P is symmetric about pi/2.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    bins : int or array_like, default 90
        Number of equal bins on [0, pi] (90 gives 2-degree bins), or increasing bin edges in
        radians within [0, pi].
    include_fixed : bool, default False
        Count contacts that touch a fixed bead.

    Returns
    -------
    AngleDistribution
        ``density`` per radian, shape (B,); ``edges`` in radians, shape (B+1,).

    Raises
    ------
    ValueError
        For bad ``bins``, an empty ``networks``, or no countable contact in all the packs.
    """
    edges = _edges(bins)
    packs = _as_networks(networks)
    angles = np.concatenate(
        [contact_angles_from_beads(net)[_counted(net, include_fixed)].ravel() for net in packs]
    )
    if angles.size == 0:
        raise InvalidArgumentError(_no_contacts_message(include_fixed))
    counts, _ = np.histogram(angles, bins=edges)
    return AngleDistribution(counts / (angles.size * np.diff(edges)), edges)


def size_resolved_angle_distribution(
    networks: ContactNetwork | Iterable[ContactNetwork],
    bins: int | np.ndarray = 90,
    *,
    threshold: float | None = None,
    include_fixed: bool = False,
) -> SizeResolvedAngles:
    """P(theta) of the contact ends at small and at large beads (paper Fig. VeryBidisperseAngles).

    Each contact end is assigned to the size class of the bead at that end. A class's curve is
    its own PDF times the fraction of all contact ends that belong to it, i.e. its counts over
    the total number of pooled ends, so the two curves sum to the full P(theta); unlike the
    total, they need not be symmetric about pi/2.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    bins : int or array_like, default 90
        As in :func:`angle_distribution`.
    threshold : float, optional
        Radius (mean diameters) above which a bead is large; default per pack as in
        :func:`large_beads`.
    include_fixed : bool, default False
        Count contacts that touch a fixed bead.

    Returns
    -------
    SizeResolvedAngles
    """
    edges = _edges(bins)
    if threshold is not None:
        threshold = _check_threshold(threshold)
    packs = _as_networks(networks)
    angles, is_large = [], []
    for net in packs:
        keep = _counted(net, include_fixed)
        angles.append(contact_angles_from_beads(net)[keep].ravel())
        is_large.append(large_beads(net, threshold)[net.contacts[keep]].ravel())
    angles = np.concatenate(angles)
    is_large = np.concatenate(is_large)
    if angles.size == 0:
        raise InvalidArgumentError(_no_contacts_message(include_fixed))
    norm = angles.size * np.diff(edges)
    large, _ = np.histogram(angles[is_large], bins=edges)
    small, _ = np.histogram(angles[~is_large], bins=edges)
    return SizeResolvedAngles(
        edges=edges,
        total=(large + small) / norm,
        small=small / norm,
        large=large / norm,
        fraction_large=float(np.count_nonzero(is_large) / angles.size),
    )


def mean_contact_angle(
    networks: ContactNetwork | Iterable[ContactNetwork], *, include_fixed: bool = False
) -> MeanAngle:
    """Mean folded contact angle ``<theta>`` on [0, pi/2], in degrees, with its standard error.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    include_fixed : bool, default False
        Count contacts that touch a fixed bead.

    Returns
    -------
    MeanAngle
        ``mean``: average over packs of each pack's mean over its contacts (degrees);
        ``sem``: standard error over packs (degrees), ``nan`` for one pack.

    Raises
    ------
    ValueError
        If a pack has no countable contact.
    """
    means = []
    for p, net in enumerate(_as_networks(networks)):
        theta = contact_angles(net)[_counted(net, include_fixed)]
        if theta.size == 0:
            raise InvalidArgumentError(f"networks[{p}]: {_no_contacts_message(include_fixed)}")
        means.append(float(np.mean(theta)))
    return _over_packs(means)


def mean_downward_angle(
    networks: ContactNetwork | Iterable[ContactNetwork],
    *,
    beads: str = "large",
    threshold: float | None = None,
    include_fixed: bool = False,
) -> MeanAngle:
    """Mean angle with the downward vertical of contacts going from a bead to one below it.

    The paper's ``<theta>`` for "downward propagation from the large beads only" (Table
    AnglesVsPeakPositions): for every counted contact end at a selected bead whose partner
    lies below it, the angle between the downward vertical and the line to the partner, in
    [0, pi/2]. An exactly horizontal contact (|n_y| <= 1e-12, perfect lattices) counts with
    weight 1/2 at each of its ends, so that with ``beads="all"`` every contact has total weight 1
    and the result equals :func:`mean_contact_angle`.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    beads : {"large", "small", "all"}, default "large"
        Which beads the contacts go down from (size classes as in :func:`large_beads`).
    threshold : float, optional
        Radius (mean diameters) above which a bead is large; default per pack as in
        :func:`large_beads`.
    include_fixed : bool, default False
        Count contacts that touch a fixed bead.

    Returns
    -------
    MeanAngle
        Degrees; packs weighted equally, standard error over packs (``nan`` for one pack).

    Raises
    ------
    ValueError
        For a bad ``beads`` or ``threshold``, or a pack with no selected downward contact
        (e.g. ``beads="large"`` on a monodisperse pack with the default threshold).
    """
    if beads not in ("large", "small", "all"):
        raise InvalidArgumentError(f"beads must be 'large', 'small' or 'all'; got {beads!r}")
    if threshold is not None:
        threshold = _check_threshold(threshold)
    means = []
    for p, net in enumerate(_as_networks(networks)):
        keep = _counted(net, include_fixed)
        n = net.contact_normals()[keep]
        # Vertical component of the direction from each end to its partner.
        up = np.column_stack([n[:, 1], -n[:, 1]])
        weight = np.where(up < -_TIE, 1.0, np.where(np.abs(up) <= _TIE, 0.5, 0.0))
        if beads != "all":
            is_large = large_beads(net, threshold)[net.contacts[keep]]
            weight = weight * (is_large if beads == "large" else ~is_large)
        theta = np.arctan2(np.abs(n[:, 0]), np.abs(n[:, 1]))[:, None]
        total = float(weight.sum())
        if total == 0.0:
            raise InvalidArgumentError(
                f"networks[{p}]: no counted contact goes down from a {beads!r} bead "
                f"(threshold={threshold!r}, include_fixed={include_fixed!r})"
            )
        means.append(float((weight * theta).sum() / total))
    return _over_packs(means)


# ---------------------------------------------------------------------------- ordering
class BondOrderProfile(NamedTuple):
    """Crystalline order of bead-bead contacts against height (pooled over packs).

    ``height_edges`` (H+1,) in mean diameters above the lowest free bead; per height bin (H,):
    ``near_fraction``, the fraction of contacts (located at their midpoints) whose folded angle
    lies within ``window`` degrees of 30 or 90 (the bond angles of a triangular crystal with a
    horizontal row direction), and its value for isotropic angles, ``near_uniform``;
    ``psi6``, the mean over beads of ``|<exp(6 i theta_b)>|`` over each bead's contacts (1 for a
    perfect triangular crystal of any orientation), beads binned by their centre;
    ``contacts`` and ``beads``, the counts in each bin.
    """

    height_edges: np.ndarray
    near_fraction: np.ndarray
    near_uniform: float
    psi6: np.ndarray
    contacts: np.ndarray
    beads: np.ndarray
    window: float


def bond_order_profile(
    networks: ContactNetwork | Iterable[ContactNetwork],
    height_edges: np.ndarray | int = 10,
    *,
    window: float = 3.0,
) -> BondOrderProfile:
    """Fraction of contacts near 30/90 degrees and bond-orientational order psi_6 vs height.

    Parameters
    ----------
    networks : ContactNetwork or iterable of ContactNetwork
    height_edges : int or array_like
        Bin edges in mean diameters above each pack's lowest free bead, or a number of equal
        bins spanning the tallest pack.
    window : float
        Half width (degrees) of the windows around 30 and 90 degrees.

    Returns
    -------
    BondOrderProfile
        Contacts touching a fixed bead are left out.
    """
    packs = _as_networks(networks)
    if not (isinstance(window, numbers.Real) and 0 < window < 30):
        raise InvalidArgumentError(f"window must be in (0, 30) degrees; got {window!r}")
    heights, near, b_heights, b_psi = [], [], [], []
    for net in packs:
        free = ~net.fixed
        base = float(net.positions[free, 1].min())
        keep = _counted(net, False)
        c = net.contacts[keep]
        theta = np.degrees(contact_angles(net)[keep])
        mid = net.positions[c[:, 0], 1] + 0.5 * net.contact_vectors()[keep, 1] - base
        heights.append(mid)
        near.append((np.abs(theta - 30.0) <= window) | (theta >= 90.0 - window))
        # Bond angle in the plane for psi_6 (orientation of the line of centres, mod 60 deg).
        n = net.contact_normals()[keep]
        z = np.exp(6j * np.arctan2(n[:, 1], n[:, 0]))
        acc = np.zeros(net.n_beads, dtype=complex)
        cnt = np.zeros(net.n_beads)
        for end in (0, 1):
            np.add.at(acc, c[:, end], z)
            np.add.at(cnt, c[:, end], 1.0)
        has = cnt > 0
        b_heights.append(net.positions[has, 1] - base)
        b_psi.append(np.abs(acc[has] / cnt[has]))
    heights = np.concatenate(heights)
    near = np.concatenate(near)
    b_heights = np.concatenate(b_heights)
    b_psi = np.concatenate(b_psi)
    if isinstance(height_edges, numbers.Integral):
        top = float(max(heights.max(), b_heights.max())) if heights.size else 1.0
        edges = np.linspace(0.0, top + 1e-9, int(height_edges) + 1)
    else:
        edges = np.asarray(height_edges, dtype=np.float64)
    idx = np.digitize(heights, edges) - 1
    bidx = np.digitize(b_heights, edges) - 1
    nb = edges.size - 1
    counts = np.bincount(idx[(idx >= 0) & (idx < nb)], minlength=nb)
    hits = np.bincount(idx[(idx >= 0) & (idx < nb)], weights=near[(idx >= 0) & (idx < nb)],
                       minlength=nb)  # fmt: skip
    ok_b = (bidx >= 0) & (bidx < nb)
    bcounts = np.bincount(bidx[ok_b], minlength=nb)
    psum = np.bincount(bidx[ok_b], weights=b_psi[ok_b], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        frac = hits / counts
        psi = psum / bcounts
    # Folded angles of isotropic contacts are uniform on [0, 90]: windows of 2w + w degrees.
    return BondOrderProfile(edges, frac, 3.0 * window / 90.0, psi, counts, bcounts, float(window))


# ---------------------------------------------------------------------------- force carriers
def force_carrying_fractions(
    network: ContactNetwork,
    forces: np.ndarray,
    *,
    threshold: float = 1e-9,
    size_threshold: float | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """Fractions of the large and of the small free beads that carry a contact force.

    A bead carries force when one of its contacts has ``|f| > threshold`` (per unit applied
    force: scale ``forces`` by the load first). Size classes as in :func:`large_beads`.

    Parameters
    ----------
    network : ContactNetwork
    forces : ndarray, shape (n,) or (k, n)
        Contact forces of one or k loads.
    threshold : float
    size_threshold : float, optional
        Radius above which a bead is large (default: the midpoint, :func:`large_beads`).

    Returns
    -------
    large, small : ndarray, shape () or (k,)
        Fractions (NaN when a class has no free bead).
    """
    f = np.asarray(forces, dtype=np.float64)
    single = f.ndim == 1
    f = np.atleast_2d(f)
    if f.shape[1] != network.n_contacts:
        raise InvalidArgumentError(
            f"forces must have {network.n_contacts} contacts per load; got shape {f.shape}"
        )
    if not (isinstance(threshold, numbers.Real) and threshold >= 0):
        raise InvalidArgumentError(f"threshold must be a number >= 0; got {threshold!r}")
    big = large_beads(network, size_threshold)
    free = ~network.fixed
    loaded = np.zeros((f.shape[0], network.n_beads), dtype=bool)
    carries = np.abs(f) > threshold
    for end in (0, 1):
        for k in range(f.shape[0]):
            loaded[k, network.contacts[carries[k], end]] = True
    out = []
    for cls in (big & free, ~big & free):
        n = int(cls.sum())
        out.append(loaded[:, cls].sum(axis=1) / n if n else np.full(f.shape[0], np.nan))
    if single:
        return out[0][0], out[1][0]
    return out[0], out[1]


# ---------------------------------------------------------------------------- helpers
def _as_networks(networks: ContactNetwork | Iterable[ContactNetwork]) -> list[ContactNetwork]:
    packs = [networks] if isinstance(networks, ContactNetwork) else list(networks)
    if not packs:
        raise InvalidArgumentError(
            "networks must hold at least one ContactNetwork; got an empty sequence"
        )
    for p, net in enumerate(packs):
        if not isinstance(net, ContactNetwork):
            raise InvalidArgumentError(
                f"networks[{p}] must be a ContactNetwork; got {type(net).__name__}"
            )
    return packs


def _counted(network: ContactNetwork, include_fixed: bool) -> np.ndarray:
    """Mask (n,) of the contacts that enter the statistics."""
    if include_fixed:
        return np.ones(network.n_contacts, dtype=bool)
    return ~network.fixed[network.contacts].any(axis=1)


def _edges(bins: int | np.ndarray) -> np.ndarray:
    if isinstance(bins, numbers.Integral) and not isinstance(bins, bool):
        if bins < 1:
            raise InvalidArgumentError(f"bins must be >= 1 or an array of edges; got {bins!r}")
        return np.linspace(0.0, np.pi, int(bins) + 1)
    edges = np.asarray(bins, dtype=np.float64)
    if edges.ndim != 1 or edges.size < 2 or not np.all(np.diff(edges) > 0):
        raise InvalidArgumentError(
            f"bins must be an int or >= 2 strictly increasing edges; got {bins!r}"
        )
    if edges[0] < 0.0 or edges[-1] > np.pi * (1 + 1e-12):
        raise InvalidArgumentError(
            f"bin edges must lie in [0, pi] radians; got {edges[0]}..{edges[-1]}"
        )
    return edges


def _check_threshold(threshold: float) -> float:
    if (
        isinstance(threshold, bool)
        or not isinstance(threshold, numbers.Real)
        or not math.isfinite(threshold)
        or threshold <= 0
    ):
        raise InvalidArgumentError(f"threshold must be a positive radius; got {threshold!r}")
    return float(threshold)


def _no_contacts_message(include_fixed: bool) -> str:
    return f"no contact to count (include_fixed={include_fixed!r})"


def _over_packs(means: list[float]) -> MeanAngle:
    m = np.degrees(np.asarray(means))
    sem = float(np.std(m, ddof=1) / math.sqrt(m.size)) if m.size > 1 else math.nan
    return MeanAngle(float(np.mean(m)), sem)
