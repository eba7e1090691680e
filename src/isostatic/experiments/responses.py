"""All responses of one pack (the per-pack computation one Dask task runs), the tally of a sweep
point's realisations against its failure rate, and their table of arrays.

:func:`pack_experiments` runs every experiment ``(identity, prepare)`` of one pack: the boundary
preparation (e.g. :data:`~isostatic.floors.preparations.ISOTROPIC_PREPARE`), the seeded forcing
choice (:func:`~isostatic.forcing.choose_forcings`, generator ``derive_rng(seed, "response",
*identity, pack_index)``) and all responses of the pack
(:func:`~isostatic.observables.realisations.pack_responses`). Nothing raises for a pack that cannot
be prepared or forced: the failure is a realisation with its status and reason.
:func:`tally_responses` counts the realisations of one experiment over packs and
:func:`response_arrays` turns them into the arrays of a response store:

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
``point_projection``    (R,)            float64  |V^T F| / |F| of the bare point force on the
                                                 forcing bead (V: floppy modes, null M^T); NaN
                                                 where no cluster was built (point forces)
``floppy_modes``        (R,)            int64    k = dim null M^T of the realisation's pack (the
                                                 cap of ``cluster_beads`` is ceil((k + 2) / 2));
                                                 -1 when the factorisation failed
``integral``            (R, 2)          float64  sum of the profile times the bin width
``depths``              (D,)            float64  extra depths of ``depth_profiles`` (config
                                                 ``response.depths``; sequential and lattice)
``depth_profiles``      (R, D, nb, 2)   float64  the profile at each of ``depths`` (nb = nbins);
                                                 NaN rows below the lowest free bead
``method``, ``status``  (R,)            str      solver method; "ok"
``failures/*``          (F,)            various  ``pack_index``, ``forcing_bead``, ``status``,
                                                 ``reason``, ``point_projection`` (NaN when
                                                 unknown) and ``floppy_modes`` of the failed
                                                 realisations
======================  ==============  =======  ===================================================
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Sequence

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import (
    PackResponses,
    _reason,
    common_x_range,
    pack_responses,
)
from isostatic.seeding import derive_rng

__all__ = [
    "ExperimentResponses",
    "Prepare",
    "ResponseTally",
    "collect_responses",
    "ensemble_responses",
    "network_summary",
    "pack_experiments",
    "pack_task",
    "response_arrays",
    "response_tasks",
    "tally_responses",
]


#: A boundary preparation ``network -> network`` (None: the pack as built).
Prepare = Callable[[ContactNetwork], ContactNetwork] | None


def _failed_pack(network, settings, x_range, pack_index, status: str) -> PackResponses:
    """One failed realisation standing for a pack that could not be prepared or forced."""
    return pack_responses(
        network, np.zeros(1, np.int64), settings, x_range, pack_index, pack_status=status
    )


def pack_task(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    identity: tuple,
    prepare: Prepare,
) -> PackResponses:
    """Optional boundary preparation, seeded forcing choice and all responses of one pack.

    Parameters
    ----------
    network : ContactNetwork
        The pack as built.
    settings : ResponseSettings
    x_range : (float, float)
        Common bin span of the sweep point (mean bead diameters).
    pack_index : int
        The builder's pack index (part of the forcing generator's identity).
    seed : int
        Config seed.
    identity : tuple
        The experiment's identity in the forcing generator (e.g. ``(point_id, "ceiling")``).
    prepare : callable or None
        Boundary preparation; a preparation that raises an IsostaticError is recorded as one
        ``"boundary_failed: ..."`` realisation.
    """
    if prepare is not None:
        try:
            network = prepare(network)
        except IsostaticError as exc:  # the boundary cannot be built on this pack
            return _failed_pack(
                network, settings, x_range, pack_index, f"boundary_failed: {_reason(exc)}"
            )
    rng = derive_rng(seed, "response", *identity, int(pack_index))
    beads = choose_forcings(forcing_candidates(network, settings), settings.forcings, rng)
    if beads.size == 0:
        return _failed_pack(network, settings, x_range, pack_index, "no_candidate")
    return pack_responses(
        network, beads, settings, x_range, pack_index, depths=settings.depths or None
    )


def network_summary(network: ContactNetwork) -> dict[str, float]:
    """Size and coordination of a prepared network: N, n, Z = 2 n / N, free beads."""
    n_beads = int(network.n_beads)
    n_contacts = int(network.n_contacts)
    return {
        "n_beads": n_beads,
        "n_contacts": n_contacts,
        "coordination": 2.0 * n_contacts / n_beads if n_beads else math.nan,
        "n_free": int((~network.fixed).sum()),
    }


def pack_experiments(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    experiments: Sequence[tuple[tuple, Prepare]],
) -> list[tuple[PackResponses, dict[str, float] | None]]:
    """Every experiment ``(identity, prepare)`` of one pack, in order (the Dask task).

    Returns one ``(PackResponses, summary)`` per experiment; ``summary`` (size and coordination
    of the prepared network, :func:`network_summary`) is None when the preparation failed.
    """
    out = []
    for identity, prepare in experiments:
        try:
            prepared = prepare(network) if prepare is not None else network
        except IsostaticError as exc:  # recorded like pack_task records it
            failed = _failed_pack(
                network, settings, x_range, pack_index, f"boundary_failed: {_reason(exc)}"
            )
            out.append((failed, None))
            continue
        result = pack_task(prepared, settings, x_range, pack_index, seed, identity, None)
        out.append((result, network_summary(prepared)))
    return out


@dataclasses.dataclass(frozen=True)
class ResponseTally:
    """The realisations of one experiment of a sweep point, counted over packs.

    Attributes
    ----------
    n_attempted, n_failed : int
        Realisations attempted and failed.
    failure_rate : float
        ``n_failed / n_attempted`` (0 when none was attempted).
    failure_kinds : tuple of str
        Sorted distinct statuses of the failed realisations.
    reasons : tuple of str
        Sorted distinct reasons of the failed realisations.
    skipped : str
        Why the experiment does not apply to the point (every pack too small), else "".
    mean_coordination : float or None
        Z = 2 n / N of the prepared networks (all beads and contacts), mean over packs; None
        when no pack could be prepared.
    mean_contacts : float or None
        Contacts of the prepared networks, mean over packs.
    """

    n_attempted: int
    n_failed: int
    failure_rate: float
    failure_kinds: tuple[str, ...]
    reasons: tuple[str, ...]
    skipped: str
    mean_coordination: float | None
    mean_contacts: float | None

    def exceeds(self, max_failure_rate: float) -> bool:
        """True when the experiment applies and fails more often than ``max_failure_rate``."""
        return not self.skipped and self.failure_rate > max_failure_rate


def tally_responses(
    results: Sequence[PackResponses],
    summaries: Sequence[dict[str, float]],
    settings: ResponseSettings,
    *,
    allow_skip: bool = False,
) -> ResponseTally:
    """Count one experiment's realisations (``results``: one per pack).

    With ``allow_skip``, an experiment whose every realisation is ``"no_candidate"`` is
    ``skipped`` (no bead of any pack lies deep enough above the floor) rather than failed.
    """
    n_att = sum(len(r.status) for r in results)
    n_bad = sum(int((~r.ok).sum()) for r in results)
    failed = [(r, i) for r in results for i in range(len(r.status)) if r.status[i] != "ok"]
    skipped = ""
    if (
        allow_skip
        and n_bad == n_att
        and all(s == "no_candidate" for r in results for s in r.status)
    ):
        skipped = (
            f"no bead lies depth + {settings.floor_margin} = "
            f"{settings.depth + settings.floor_margin} above the floor in any pack (too small)"
        )
    z = np.array([m["coordination"] for m in summaries], dtype=np.float64)
    return ResponseTally(
        n_attempted=n_att,
        n_failed=n_bad,
        failure_rate=n_bad / n_att if n_att else 0.0,
        failure_kinds=tuple(sorted({r.status[i] for r, i in failed})),
        reasons=tuple(sorted({r.reason[i] for r, i in failed})),
        skipped=skipped,
        mean_coordination=float(z.mean()) if z.size else None,
        mean_contacts=float(np.mean([m["n_contacts"] for m in summaries])) if summaries else None,
    )


@dataclasses.dataclass(frozen=True, eq=False)
class ExperimentResponses:
    """One experiment of a sweep point: the responses of every pack and their tally.

    Attributes
    ----------
    results : tuple of PackResponses
        One per pack, in pack order (:func:`response_arrays` makes the store arrays).
    tally : ResponseTally
    """

    results: tuple[PackResponses, ...]
    tally: ResponseTally


def response_tasks(
    networks: Sequence[ContactNetwork],
    pack_index: Sequence[int],
    settings: ResponseSettings,
    seed: int,
    experiments: Sequence[tuple[tuple, Prepare]],
) -> list[tuple]:
    """The arguments of :func:`pack_experiments`, one tuple per pack.

    The bins are common to the point: :func:`~isostatic.observables.realisations.common_x_range`
    of the packs as built (boundaries cut rows of M, never the box).

    Raises
    ------
    ValueError
        No network.
    """
    x_range = common_x_range(networks, settings.bin_width)
    specs = tuple((identity, prepare) for identity, prepare in experiments)
    return [
        (net, settings, x_range, int(p), int(seed), specs)
        for net, p in zip(networks, pack_index, strict=True)
    ]


def collect_responses(
    per_pack: Sequence[Sequence[tuple[PackResponses, dict[str, float] | None]]],
    settings: ResponseSettings,
    *,
    allow_skip: bool = False,
) -> list[ExperimentResponses]:
    """Regroup the per-pack outputs of :func:`pack_experiments` by experiment and tally each."""
    n_experiments = len(per_pack[0]) if per_pack else 0
    out = []
    for k in range(n_experiments):
        results = tuple(pack[k][0] for pack in per_pack)
        summaries = [pack[k][1] for pack in per_pack if pack[k][1] is not None]
        tally = tally_responses(results, summaries, settings, allow_skip=allow_skip)
        out.append(ExperimentResponses(results, tally))
    return out


def ensemble_responses(
    networks: Sequence[ContactNetwork],
    settings: ResponseSettings,
    seed: int,
    experiments: Sequence[tuple[tuple, Prepare]],
    *,
    pack_index: Sequence[int] | None = None,
    allow_skip: bool = False,
) -> list[ExperimentResponses]:
    """Every experiment ``(identity, prepare)`` on every pack of a sweep point, serially.

    The in-memory form of the response jobs (which map :func:`pack_experiments` over
    :func:`response_tasks` on Dask workers and then call :func:`collect_responses`); the results
    are the same bit for bit.

    Parameters
    ----------
    networks : sequence of ContactNetwork
        The packs as built.
    settings : ResponseSettings
    seed : int
        Config seed.
    experiments : sequence of (tuple, callable or None)
        Forcing identity and boundary preparation of each experiment.
    pack_index : sequence of int, optional
        The builder's pack indices (default 0, 1, ...).
    allow_skip : bool
        See :func:`tally_responses`.
    """
    idx = range(len(networks)) if pack_index is None else pack_index
    per_pack = [
        pack_experiments(*a) for a in response_tasks(networks, idx, settings, seed, experiments)
    ]
    return collect_responses(per_pack, settings, allow_skip=allow_skip)


def _point_projection(result: PackResponses, i: int) -> float:
    """Floppy projection of realisation ``i``'s bare point force (NaN when not recorded)."""
    if result.point_projection is None:  # a pack that failed before any load was built
        return math.nan
    return float(result.point_projection[i])


def _strings(values: list[str]) -> np.ndarray:
    """A numpy str array of ``values`` (also when empty)."""
    return np.array(values or [""], dtype=str)[: len(values)]


def response_arrays(results: Sequence[PackResponses]) -> dict[str, np.ndarray]:
    """The arrays of a response store (module docstring table) from the packs of a point.

    Raises
    ------
    ValueError
        No PackResponses given.
    """
    if not results:
        raise ValueError("results must hold at least one PackResponses")
    edges = results[0].bin_edges
    ok_rows = [(r, i) for r in results for i in range(len(r.status)) if r.status[i] == "ok"]
    bad_rows = [(r, i) for r in results for i in range(len(r.status)) if r.status[i] != "ok"]
    nbins = edges.size - 1

    def col(rows, getter, dtype, shape=()):
        if not rows:
            return np.zeros((0, *shape), dtype=dtype)
        return np.array([getter(r, i) for r, i in rows], dtype=dtype)

    arrays = {
        "profiles": col(ok_rows, lambda r, i: r.profiles[i], np.float64, (nbins, 2)),
        "bin_centres": 0.5 * (edges[:-1] + edges[1:]),
        "bin_edges": edges,
        "pack_index": col(ok_rows, lambda r, i: r.pack_index, np.int64),
        "forcing_bead": col(ok_rows, lambda r, i: r.forcing_bead[i], np.int64),
        "forcing_position": col(ok_rows, lambda r, i: r.forcing_position[i], np.float64, (2,)),
        "residual": col(ok_rows, lambda r, i: r.residual[i], np.float64),
        "max_abs_force": col(ok_rows, lambda r, i: r.max_abs_force[i], np.float64),
        "backward_error": col(ok_rows, lambda r, i: r.backward_error[i], np.float64),
        "condition_estimate": col(ok_rows, lambda r, i: r.condition_estimate[i], np.float64),
        "cluster_beads": col(ok_rows, lambda r, i: r.cluster_beads[i], np.int64),
        "point_projection": col(ok_rows, _point_projection, np.float64),
        "floppy_modes": col(ok_rows, lambda r, i: r.floppy_mode_count, np.int64),
        "integral": col(ok_rows, lambda r, i: r.integral[i], np.float64, (2,)),
        "method": _strings([r.method[i] for r, i in ok_rows]),
        "status": _strings(["ok"] * len(ok_rows)),
        "failures/pack_index": col(bad_rows, lambda r, i: r.pack_index, np.int64),
        "failures/forcing_bead": col(bad_rows, lambda r, i: r.forcing_bead[i], np.int64),
        "failures/point_projection": col(bad_rows, _point_projection, np.float64),
        "failures/floppy_modes": col(bad_rows, lambda r, i: r.floppy_mode_count, np.int64),
        "failures/status": _strings([r.status[i] for r, i in bad_rows]),
        "failures/reason": _strings([r.reason[i] for r, i in bad_rows]),
    }
    depths = results[0].depths
    if depths is not None and len(depths):
        # Profiles at several depths (issue 11 multi-depth fit): NaN rows where the line lies
        # below the lowest free bead.
        arrays["depths"] = np.asarray(depths, dtype=np.float64)
        arrays["depth_profiles"] = col(
            ok_rows, lambda r, i: r.depth_profiles[i], np.float64, (len(depths), nbins, 2)
        )
    return arrays
