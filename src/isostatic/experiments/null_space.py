"""The null-space statistics of straight floors cut through isotropic packs (paper Figs.
HyperstaticNullVectors and NumberNullVectors; Appendix B), from the packs of several ensembles.

:func:`null_space_study` groups the packs by their nominal size (the builder's N, before rattlers
are removed), keeps the isostatic ones (at most ``max_packs`` per size, in the order given) and
runs :func:`isostatic.observables.null_space.null_space_statistics` on them.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable

from isostatic.network import ContactNetwork
from isostatic.observables.null_space import NullSpaceStatistics, null_space_statistics

__all__ = ["NullSpaceStudy", "group_isostatic_packs", "null_space_study"]


@dataclasses.dataclass(frozen=True, eq=False)
class NullSpaceStudy:
    """Null-space statistics and the packs they were computed from.

    Attributes
    ----------
    statistics : NullSpaceStatistics
    n_packs : dict of int to int
        Packs used per nominal size.
    skipped : dict of str to int
        Packs left out per nominal size (as a string, the JSON key) because their
        ``info["status"]`` is not ``"isostatic"``.
    """

    statistics: NullSpaceStatistics
    n_packs: dict[int, int]
    skipped: dict[str, int]


def group_isostatic_packs(
    networks: Iterable[ContactNetwork], max_packs: int | None = None
) -> tuple[dict[int, list[ContactNetwork]], dict[str, int]]:
    """Isostatic packs by nominal size, and the count of the others per size.

    A pack without a status counts as isostatic; the nominal size is ``info["n_beads"]`` (the
    network's bead count when absent). ``max_packs`` keeps the first isostatic packs of each
    size, which bounds the cost at paper ensemble sizes.
    """
    packs: dict[int, list[ContactNetwork]] = {}
    skipped: dict[str, int] = {}
    for net in networks:
        status = net.info.get("status", "isostatic")
        n_nominal = int(net.info.get("n_beads", net.n_beads))
        if status != "isostatic":
            skipped[str(n_nominal)] = skipped.get(str(n_nominal), 0) + 1
            continue
        group = packs.setdefault(n_nominal, [])
        if max_packs is None or len(group) < max_packs:
            group.append(net)
    return packs, skipped


def null_space_study(
    networks: Iterable[ContactNetwork],
    *,
    spacing: float = 2.0,
    heights_per_pack: int | None = None,
    max_packs: int | None = None,
) -> NullSpaceStudy:
    """Straight floors every ``spacing`` mean diameters through each isostatic pack, their null
    spaces and statistics (:func:`~isostatic.observables.null_space.null_space_statistics`).

    Parameters
    ----------
    networks : iterable of ContactNetwork
        Doubly periodic isotropic packs of any sizes.
    spacing : float
        Height between floors (mean bead diameters).
    heights_per_pack : int, optional
        At most this many floors per pack.
    max_packs : int, optional
        At most this many packs per nominal size (the first ones).
    """
    packs, skipped = group_isostatic_packs(networks, max_packs)
    stats = null_space_statistics(packs, spacing=spacing, heights_per_pack=heights_per_pack)
    return NullSpaceStudy(stats, {n: len(v) for n, v in packs.items()}, skipped)
