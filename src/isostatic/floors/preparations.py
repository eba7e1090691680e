"""Boundary preparations of isotropic packs for the response experiments (paper Secs. IV-V):
``floor`` (floor cut, free top), ``ceiling`` (floor cut and hard ceiling) and
``hyperstatic_ceiling`` (floor cut, contacts between all nearest-neighbour pairs at factor
:data:`HYPERSTATIC_FACTOR`, Z ~ 5.7, and hard ceiling), by name in :data:`ISOTROPIC_PREPARE`.
"""

from __future__ import annotations

from collections.abc import Callable

from isostatic.network import ContactNetwork

__all__ = ["HYPERSTATIC_FACTOR", "ISOTROPIC_PREPARE"]


#: Distance factor of :func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts` for the
#: hyperstatic comparison packs: factor 1.4 gives Z ~ 5.7, the paper's Z ~ 5.6-5.7.
HYPERSTATIC_FACTOR = 1.4


def _floor_only(network: ContactNetwork) -> ContactNetwork:
    from isostatic.floors.cuts import floor_cut

    return floor_cut(network, height=0.0)


def _floor_and_ceiling(network: ContactNetwork) -> ContactNetwork:
    from isostatic.floors.cuts import floor_cut, hard_ceiling

    return hard_ceiling(floor_cut(network, height=0.0))


def _hyperstatic_floor_and_ceiling(network: ContactNetwork) -> ContactNetwork:
    from isostatic.floors.cuts import floor_cut, hard_ceiling
    from isostatic.packs.hyperstatic import nearest_neighbour_contacts

    cut = floor_cut(network, height=0.0)
    return hard_ceiling(nearest_neighbour_contacts(cut, factor=HYPERSTATIC_FACTOR))


#: The boundary preparation of each isotropic experiment (public for the spectra and tests).
ISOTROPIC_PREPARE: dict[str, Callable[[ContactNetwork], ContactNetwork]] = {
    "floor": _floor_only,
    "ceiling": _floor_and_ceiling,
    "hyperstatic_ceiling": _hyperstatic_floor_and_ceiling,
}
