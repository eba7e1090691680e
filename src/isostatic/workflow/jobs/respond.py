"""Response jobs: every pack of a sweep point forced and solved (one task = one pack), the
realisations checked against the failure rate and written to a response store.

The per-pack physics is :func:`isostatic.observables.realisations.pack_responses` and the
forcing rules :mod:`isostatic.forcing`; this module maps it over packs
(:func:`isostatic.workflow.tasks.map_tasks`) and owns the store layout.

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

import contextlib
import logging
import math
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import (
    PackResponses,
    _reason,
    common_x_range,
    pack_responses,
)
from isostatic.seeding import derive_rng
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_arrays, read_ensemble, read_scalars, write_arrays
from isostatic.workflow.tasks import map_tasks

__all__ = [
    "ISOTROPIC_EXPERIMENTS",
    "RESPONSE_SCHEMA",
    "ResponseFailureError",
    "noise_inputs",
    "read_responses",
    "response_store_path",
    "run_isotropic_job",
    "run_response_job",
    "write_responses",
]


RESPONSE_SCHEMA = "isostatic.responses"


class ResponseFailureError(IsostaticError):
    """Too many realisations of a sweep point failed; nothing was written."""


def _pack_task(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    identity: tuple,
    prepare: Callable[[ContactNetwork], ContactNetwork] | None,
) -> PackResponses:
    """One Dask task: optional boundary preparation, forcing choice, all responses of a pack."""
    if prepare is not None:
        try:
            network = prepare(network)
        except IsostaticError as exc:  # the boundary cannot be built on this pack
            return pack_responses(
                network, np.zeros(1, np.int64), settings, x_range, pack_index,
                pack_status=f"boundary_failed: {_reason(exc)}",
            )  # fmt: skip
    rng = derive_rng(seed, "response", *identity, int(pack_index))
    beads = choose_forcings(forcing_candidates(network, settings), settings.forcings, rng)
    if beads.size == 0:
        return pack_responses(
            network, np.zeros(1, np.int64), settings, x_range, pack_index,
            pack_status="no_candidate",
        )  # fmt: skip
    return pack_responses(
        network, beads, settings, x_range, pack_index, depths=settings.depths or None
    )


def _network_summary(network: ContactNetwork) -> dict[str, float]:
    """Size and coordination of a prepared network: N, n, Z = 2 n / N, free beads."""
    n_beads = int(network.n_beads)
    n_contacts = int(network.n_contacts)
    return {
        "n_beads": n_beads,
        "n_contacts": n_contacts,
        "coordination": 2.0 * n_contacts / n_beads if n_beads else math.nan,
        "n_free": int((~network.fixed).sum()),
    }


def _multi_pack_task(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    experiments: Sequence[tuple[tuple, Callable[[ContactNetwork], ContactNetwork] | None]],
) -> list[tuple[PackResponses, dict[str, float] | None]]:
    """One Dask task: every experiment ``(identity, prepare)`` of one pack, in order.

    Returns one ``(PackResponses, summary)`` per experiment; ``summary`` (size and coordination
    of the prepared network, :func:`_network_summary`) is None when the preparation failed.
    """
    out = []
    for identity, prepare in experiments:
        try:
            prepared = prepare(network) if prepare is not None else network
        except IsostaticError as exc:  # recorded like _pack_task records it
            failed = pack_responses(
                network, np.zeros(1, np.int64), settings, x_range, pack_index,
                pack_status=f"boundary_failed: {_reason(exc)}",
            )  # fmt: skip
            out.append((failed, None))
            continue
        result = _pack_task(prepared, settings, x_range, pack_index, seed, identity, None)
        out.append((result, _network_summary(prepared)))
    return out


# ------------------------------------------------------------------------------ stores
def _point_projection(result: PackResponses, i: int) -> float:
    """Floppy projection of realisation ``i``'s bare point force (NaN when not recorded)."""
    if result.point_projection is None:  # a pack that failed before any load was built
        return math.nan
    return float(result.point_projection[i])


def write_responses(
    path: str | os.PathLike,
    results: Sequence[PackResponses],
    attrs: Mapping[str, Any],
) -> Path:
    """Write the realisations of a sweep point (module docstring schema), atomically."""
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
        "method": np.array([r.method[i] for r, i in ok_rows] or [""], dtype=str)[: len(ok_rows)],
        "status": np.array(["ok"] * len(ok_rows) or [""], dtype=str)[: len(ok_rows)],
        "failures/pack_index": col(bad_rows, lambda r, i: r.pack_index, np.int64),
        "failures/forcing_bead": col(bad_rows, lambda r, i: r.forcing_bead[i], np.int64),
        "failures/point_projection": col(bad_rows, _point_projection, np.float64),
        "failures/floppy_modes": col(bad_rows, lambda r, i: r.floppy_mode_count, np.int64),
        "failures/status": np.array([r.status[i] for r, i in bad_rows] or [""], dtype=str)[
            : len(bad_rows)
        ],
        "failures/reason": np.array([r.reason[i] for r, i in bad_rows] or [""], dtype=str)[
            : len(bad_rows)
        ],
    }
    depths = results[0].depths
    if depths is not None and len(depths):
        # Profiles at several depths (issue 11 multi-depth fit): NaN rows where the line lies
        # below the lowest free bead.
        arrays["depths"] = np.asarray(depths, dtype=np.float64)
        arrays["depth_profiles"] = col(
            ok_rows, lambda r, i: r.depth_profiles[i], np.float64, (len(depths), nbins, 2)
        )
    n_att = len(ok_rows) + len(bad_rows)
    meta = {
        **dict(attrs),
        "bin_width": float(results[0].bin_width),
        "n_packs": len(results),
        "n_attempted": n_att,
        "n_realisations": len(ok_rows),
        "n_failed": len(bad_rows),
        "failure_rate": len(bad_rows) / n_att if n_att else 0.0,
        "units": {"length": "mean bead diameter", "G": "per unit applied force"},
    }
    return write_arrays(path, arrays, meta, overwrite=True, schema=RESPONSE_SCHEMA)


@contextlib.contextmanager
def _quiet_snakemake_marker() -> Iterator[None]:
    """Snakemake leaves ``.snakemake_timestamp`` in directory outputs; zarr warns about it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
        yield


def read_responses(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of a response store; string arrays as numpy ``str_``."""
    with _quiet_snakemake_marker():
        arrays, attrs = read_arrays(path)
    if attrs.get("schema") != RESPONSE_SCHEMA:
        raise ValueError(f"{str(path)!r} has schema {attrs.get('schema')!r}, not a response store")
    return arrays, attrs


# ------------------------------------------------------------------------------ jobs
def _run_experiment(
    point: SweepPoint,
    run: Mapping[str, Any],
    networks: list[ContactNetwork],
    pack_index: np.ndarray,
    settings: ResponseSettings,
    out_path: str | os.PathLike,
    experiment: str,
    identity: tuple,
    prepare: Callable | None,
    threads: int,
    logger: logging.Logger,
    *,
    allow_skip: bool = False,
) -> Path:
    """One experiment of a sweep point (:func:`_run_experiments` with one entry)."""
    return _run_experiments(
        point, run, networks, pack_index, settings,
        [(experiment, identity, prepare, out_path)], threads, logger, allow_skip=allow_skip,
    )[0]  # fmt: skip


def _run_experiments(
    point: SweepPoint,
    run: Mapping[str, Any],
    networks: list[ContactNetwork],
    pack_index: np.ndarray,
    settings: ResponseSettings,
    experiments: Sequence[tuple[str, tuple, Callable | None, str | os.PathLike]],
    threads: int,
    logger: logging.Logger,
    *,
    allow_skip: bool = False,
) -> list[Path]:
    """Several experiments ``(name, identity, prepare, out_path)`` of a sweep point.

    One Dask task per pack runs every experiment of that pack (:func:`_multi_pack_task`); each
    experiment is then checked against ``ensemble.max_failure_rate`` and written to its store.
    No store is written unless every experiment passes the check. ``run`` holds ``seed``,
    ``max_failure_rate`` and ``scheduler`` (None: local workers).
    """
    seed = int(run["seed"])
    max_rate = float(run["max_failure_rate"])
    scheduler = run.get("scheduler")
    if not networks:
        raise ResponseFailureError(f"{point.id}: the ensemble store holds no pack")
    names = [e[0] for e in experiments]
    # Boundaries cut rows of M, never the box: the bins follow from the packs as built.
    x_range = common_x_range(networks, settings.bin_width)
    logger.info(
        "%s %s: %d packs x %d forcings, depth %g, bins %g over %s, on %s",
        point.id, names, len(networks), settings.forcings, settings.depth,
        settings.bin_width, x_range,
        scheduler or (f"{threads} worker(s)"),
    )  # fmt: skip
    specs = tuple((identity, prepare) for _, identity, prepare, _ in experiments)
    args = [
        (net, settings, x_range, int(p), seed, specs)
        for net, p in zip(networks, pack_index, strict=True)
    ]
    per_pack = map_tasks(
        _multi_pack_task, args, threads=threads, scheduler=scheduler,
        logger=logger, label=f"{point.id} {names} pack",
    )  # fmt: skip
    pending = []
    for k, (experiment, _, _, out_path) in enumerate(experiments):
        results = [pack[k][0] for pack in per_pack]
        summaries = [pack[k][1] for pack in per_pack if pack[k][1] is not None]
        n_att = sum(len(r.status) for r in results)
        n_bad = sum(int((~r.ok).sum()) for r in results)
        rate = n_bad / n_att if n_att else 0.0
        kinds = sorted({s for r in results for s in r.status if s != "ok"})
        logger.info(
            "%s [%s]: %d realisations ok, %d failed (rate %.3f) %s",
            point.id, experiment, n_att - n_bad, n_bad, rate, kinds,
        )  # fmt: skip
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
            logger.warning("%s [%s]: skipped: %s", point.id, experiment, skipped)
        elif rate > max_rate:
            reasons = sorted({r.reason[i] for r in results for i in range(len(r.status))
                              if r.status[i] != "ok"})  # fmt: skip
            message = (
                f"{point.id} [{experiment}]: {n_bad} of {n_att} realisations failed (rate "
                f"{rate:.3f} > ensemble.max_failure_rate {max_rate}); reasons: {reasons[:5]}"
            )
            logger.error(message)
            raise ResponseFailureError(message)
        z = np.array([m["coordination"] for m in summaries], dtype=np.float64)
        attrs = {
            "family": point.family,
            "experiment": experiment,
            "point_id": point.id,
            "parameters": dict(point.parameters),
            "config_seed": seed,
            "depth": settings.depth,
            "requested_bin_width": settings.bin_width,
            "strip_height": settings.strip_height,
            "forcings_per_pack": settings.forcings,
            "forcing_rule": settings.describe(),
            "max_failure_rate": max_rate,
            "skipped": skipped,
            # Z = 2 n / N of the prepared networks (all beads and contacts), mean over packs.
            # (None when no pack could be prepared).
            "mean_coordination": float(z.mean()) if z.size else None,
            "mean_contacts": float(np.mean([m["n_contacts"] for m in summaries]))
            if summaries
            else None,
        }
        pending.append((out_path, results, attrs))
    paths = []
    for out_path, results, attrs in pending:
        path = write_responses(out_path, results, attrs)
        logger.info("%s [%s]: wrote %s", point.id, attrs["experiment"], path)
        paths.append(path)
    return paths


def _load(ensemble_path) -> tuple[list[ContactNetwork], np.ndarray]:
    with _quiet_snakemake_marker():
        networks = read_ensemble(ensemble_path)
        scalars = read_scalars(ensemble_path)
    idx = scalars.get("pack_index", np.arange(len(networks)))
    return networks, np.asarray(idx, dtype=np.int64)


def run_response_job(
    point: SweepPoint,
    ensemble_path: str | os.PathLike,
    out_path: str | os.PathLike,
    *,
    settings: ResponseSettings,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> Path:
    """Body of the Snakemake rule ``respond`` (sequential and lattice points).

    Point forces near the top of every pack of ``ensemble_path``; one response store at
    ``out_path``. Every value that shapes the result arrives as an argument (the rule's
    ``params``), so Snakemake re-runs the job exactly when one of them changes. Raises
    :class:`ResponseFailureError` above ``max_failure_rate``.
    """
    if point.family not in ("sequential", "lattice"):
        raise ValueError(f"point must be a sequential or lattice point; got {point.id!r}")
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "scheduler": scheduler}
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path)
        return _run_experiment(
            point, run, networks, idx, settings, out_path, "point", (point.id,), None,
            threads, logger,
        )  # fmt: skip


#: Isotropic experiments: name -> (store directory under results/responses, forcing identity).
#: The hyperstatic packs are forced at the same beads as the isostatic packs with a ceiling
#: (same identity, same positions and fixed beads, hence the same candidates and draw).
ISOTROPIC_EXPERIMENTS = {
    "floor": ("isotropic_floor", "floor"),
    "ceiling": ("isotropic_ceiling", "ceiling"),
    "hyperstatic_ceiling": ("isotropic_hyperstatic_ceiling", "ceiling"),
}


def run_isotropic_job(
    point: SweepPoint,
    ensemble_path: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike],
    *,
    settings: ResponseSettings,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> tuple[Path, ...]:
    """Body of ``respond_isotropic``: ``outputs`` maps experiment names of
    :data:`ISOTROPIC_EXPERIMENTS` (``floor``: floor with a free top; ``ceiling``: floor and hard
    ceiling; ``hyperstatic_ceiling``: the hyperstatic comparison packs with a hard ceiling) to
    store paths.

    Each load is a unit downward net force made reachable with
    :func:`~isostatic.mechanics.cluster_forces.cluster_force` (the cluster size is stored). The
    hyperstatic packs
    are the floor-cut packs with contacts added between all nearest-neighbour pairs
    (:func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts`, ``factor =``
    :data:`HYPERSTATIC_FACTOR`) and then the hard ceiling; they are forced at the same beads as
    the isostatic packs with a ceiling and solved for the min-norm forces (paper Sec. V, Fig.
    HardTopResponse). One Dask task per pack runs every experiment of that pack. A point whose
    packs are too small for the depth is written with no realisation and a ``skipped`` reason.

    Returns
    -------
    tuple of Path
        The stores, in the order of ``outputs``.
    """
    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    unknown = sorted(set(outputs) - set(ISOTROPIC_EXPERIMENTS))
    if unknown:
        raise ValueError(
            f"unknown isotropic experiments {unknown}; known: {list(ISOTROPIC_EXPERIMENTS)}"
        )
    experiments = [
        (name, (point.id, ISOTROPIC_EXPERIMENTS[name][1]), ISOTROPIC_PREPARE[name], out)
        for name, out in outputs.items()
    ]
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "scheduler": scheduler}
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path)
        paths = _run_experiments(
            point, run, networks, idx, settings, experiments, threads, logger,
            allow_skip=True,
        )  # fmt: skip
    return tuple(paths)


# ------------------------------------------------------------------------------ workflow paths
def response_store_path(point: SweepPoint, experiment: str | None = None) -> str:
    """Workflow path of a sweep point's response store.

    ``results/responses/{family}/{point}.zarr``; for the isotropic experiments
    (``experiment="isotropic_floor"``, ``"isotropic_ceiling"`` or
    ``"isotropic_hyperstatic_ceiling"``) ``results/responses/{experiment}/{point}.zarr``.
    """
    if experiment is None:
        return f"results/responses/{point.id}.zarr"
    return f"results/responses/{experiment}/{point.name}.zarr"


def noise_inputs(points: Sequence[SweepPoint]) -> list[tuple[str, str]]:
    """(label, response store) pairs of Fig. NoiseFunction.

    Every isotropic point's floor store, and the sequential bidisperse points with an isotropic
    alpha (the paper compares packs of the same radius ratio); without such a point, the first
    sequential point.
    """
    iso = [p for p in points if p.family == "isotropic"]
    seq = [p for p in points if p.family == "sequential"]
    pairs = [
        (
            f"isotropic N={p.parameters['n_beads']} (floor, free top)",
            response_store_path(p, "isotropic_floor"),
        )
        for p in iso
    ]
    alphas = {p.parameters["alpha"] for p in iso}
    chosen = [
        p
        for p in seq
        if p.parameters["dispersity"] == "bidisperse" and p.parameters["alpha"] in alphas
    ] or seq[:1]
    pairs += [
        (
            f"sequential {p.parameters['dispersity']} alpha={p.parameters['alpha']:g} "
            f"N={p.parameters['n_beads']}",
            response_store_path(p),
        )
        for p in chosen
    ]
    return pairs
