"""Response experiments per pack (one Dask task = one pack) and the ensemble-level analysis.

Per-pack computation
--------------------
:func:`pack_responses` takes one network and the beads to force. It factorises the network once
(:class:`~isostatic.mechanics.solvers.ForceSolver`), builds one unit downward load per forcing (a point force,
or with ``cluster=True`` the same net force spread by :func:`~isostatic.mechanics.cluster_forces.cluster_force` over
the fewest nearby beads that make it balanceable), solves all loads as one stack, turns the forces
into response vectors G (:func:`~isostatic.observables.response.response_vectors`) and bins G along the line
``depth`` below each forcing bead (:func:`~isostatic.observables.response.depth_profile`, x relative to the
forcing bead, wrapped across the periodic x axis, common bins for the whole sweep point). A stack
that fails is re-solved load by load so that only the failing realisations are lost; every failure
is kept with its status and reason, never as a profile.

Forcing beads
-------------
* ``"surface"`` (sequential packs and lattices, the paper's realisations): free beads whose centre
  is within ``surface_band`` of the local top surface (the highest free-bead centre within about one
  diameter in x) and at least ``depth + floor_margin`` above the floor (the highest fixed bead
  centre below the middle of the pack; ``info["floor_height"]`` for a floor cut).
* ``"interior"`` (isotropic packs with a floor, and with a ceiling): free beads at least
  ``depth + floor_margin`` above the floor and in the upper half of the region between the floor and
  the top free bead.

``n`` distinct beads are drawn with ``derive_rng(config seed, "response", point id, pack index)``
(isotropic experiments add the experiment name to the identity), so the choice does not depend on
the number of workers.

Response stores (``schema = "isostatic.responses"``), one per sweep point and experiment
---------------------------------------------------------------------------------------------
R successful realisations, F failed ones, ``nbins`` bins. Lengths in mean bead diameters; G per
unit applied force (dimensionless line density per unit length along x).

======================  ==============  =======  ===================================================
array                   shape           dtype    meaning
======================  ==============  =======  ===================================================
``profiles``            (R, nbins, 2)   float64  G_x, G_y line density at depth (negative G_y: a
                                                 compressive response to a downward force)
``bin_centres``         (nbins,)        float64  x relative to the forcing bead
``bin_edges``           (nbins+1,)      float64
``pack_index``          (R,)            int64    builder's pack index (``scalars/pack_index``)
``forcing_bead``        (R,)            int64    pack-local index of the forced bead
``forcing_position``    (R, 2)          float64  its centre
``residual``            (R,)            float64  relative force-balance residual |Mf - F| / |F|
``max_abs_force``       (R,)            float64  max |f|
``backward_error``      (R,)            float64  |Mf - F| / (|M|_2 |f| + |F|)
``condition_estimate``  (R,)            float64  condition estimate of the pack's M (per pack)
``cluster_beads``       (R,)            int64    beads the load was spread over (1: point force)
``integral``            (R, 2)          float64  sum of the profile times the bin width
``method``, ``status``  (R,)            str      solver method; "ok"
``failures/*``          (F,)            various  ``pack_index``, ``forcing_bead``, ``status``,
                                                 ``reason`` of the failed realisations
======================  ==============  =======  ===================================================

Root attributes: ``family``, ``experiment``, ``point_id``, ``parameters``, ``config_seed``,
``depth``, ``bin_width`` (actual), ``requested_bin_width``, ``strip_height``, ``forcing_rule``,
``n_packs``, ``n_attempted``, ``n_failed``, ``failure_rate``, ``max_failure_rate``, ``units``,
``skipped`` (a reason when no pack of the point can hold the experiment, else ""),
``mean_coordination`` (Z = 2n/N of the prepared networks, all beads and contacts, mean over packs)
and ``mean_contacts``, plus the generic ``schema``, ``created``, ``package_version``.

Isotropic experiments (:func:`run_isotropic_job`, :data:`ISOTROPIC_EXPERIMENTS`): ``floor`` (floor
cut, free top), ``ceiling`` (floor cut + hard ceiling) and ``hyperstatic_ceiling`` (floor cut +
contacts between all nearest-neighbour pairs, factor :data:`HYPERSTATIC_FACTOR`, + hard ceiling;
forced at the same beads as ``ceiling``; min-norm forces).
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
