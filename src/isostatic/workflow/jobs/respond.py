"""Response jobs: every pack of a sweep point forced and solved (one task = one pack), the
realisations checked against the failure rate and written to a response store.

The per-pack task is :func:`isostatic.experiments.responses.pack_experiments` (forcing rules
:mod:`isostatic.forcing`, physics :func:`isostatic.observables.realisations.pack_responses`); this
module maps it over packs (:func:`isostatic.workflow.tasks.map_tasks`), checks each experiment's
:func:`~isostatic.experiments.responses.tally_responses` against the failure rate and writes the
store. The arrays are :func:`isostatic.experiments.responses.response_arrays` (its module
docstring has the table).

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
import os
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.experiments.responses import (
    ResponseTally,
    collect_responses,
    pack_experiments,
    response_arrays,
    response_tasks,
)
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import PackResponses
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_arrays, read_ensemble, read_scalars, write_arrays
from isostatic.workflow.tasks import map_tasks

__all__ = [
    "ISOTROPIC_EXPERIMENTS",
    "RESPONSE_SCHEMA",
    "ResponseFailureError",
    "read_responses",
    "run_isotropic_job",
    "run_response_job",
    "write_responses",
]


RESPONSE_SCHEMA = "isostatic.responses"


class ResponseFailureError(IsostaticError):
    """Too many realisations of a sweep point failed; nothing was written."""


# ------------------------------------------------------------------------------ stores
def write_responses(
    path: str | os.PathLike,
    results: Sequence[PackResponses],
    attrs: Mapping[str, Any],
) -> Path:
    """Write the realisations of a sweep point (module docstring schema), atomically."""
    arrays = response_arrays(results)  # raises ValueError for no results
    n_ok = int(arrays["profiles"].shape[0])
    n_bad = int(arrays["failures/status"].shape[0])
    n_att = n_ok + n_bad
    meta = {
        **dict(attrs),
        "bin_width": float(results[0].bin_width),
        "n_packs": len(results),
        "n_attempted": n_att,
        "n_realisations": n_ok,
        "n_failed": n_bad,
        "failure_rate": n_bad / n_att if n_att else 0.0,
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

    One Dask task per pack runs every experiment of that pack
    (:func:`~isostatic.experiments.responses.pack_experiments`); each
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
    specs = [(identity, prepare) for _, identity, prepare, _ in experiments]
    args = response_tasks(networks, pack_index, settings, seed, specs)
    logger.info(
        "%s %s: %d packs x %d forcings, depth %g, bins %g over %s, on %s",
        point.id, names, len(networks), settings.forcings, settings.depth,
        settings.bin_width, args[0][2],
        scheduler or (f"{threads} worker(s)"),
    )  # fmt: skip
    per_pack = map_tasks(
        pack_experiments, args, threads=threads, scheduler=scheduler,
        logger=logger, label=f"{point.id} {names} pack",
    )  # fmt: skip
    collected = collect_responses(per_pack, settings, allow_skip=allow_skip)
    pending = []
    for (experiment, _, _, out_path), got in zip(experiments, collected, strict=True):
        _check(point, experiment, got.tally, max_rate, logger)
        attrs = _attrs(point, experiment, settings, seed, max_rate, got.tally)
        pending.append((out_path, got.results, attrs))
    paths = []
    for out_path, results, attrs in pending:
        path = write_responses(out_path, results, attrs)
        logger.info("%s [%s]: wrote %s", point.id, attrs["experiment"], path)
        paths.append(path)
    return paths


def _attrs(
    point: SweepPoint,
    experiment: str,
    settings: ResponseSettings,
    seed: int,
    max_rate: float,
    tally: ResponseTally,
) -> dict[str, Any]:
    """Root attributes of one experiment's store (module docstring), before the counts."""
    return {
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
        "skipped": tally.skipped,
        # Z = 2 n / N of the prepared networks (all beads and contacts), mean over packs
        # (None when no pack could be prepared).
        "mean_coordination": tally.mean_coordination,
        "mean_contacts": tally.mean_contacts,
    }


def _check(
    point: SweepPoint, experiment: str, tally: ResponseTally, max_rate: float, logger
) -> None:
    """Log the tally of one experiment; raise ResponseFailureError above ``max_rate``."""
    logger.info(
        "%s [%s]: %d realisations ok, %d failed (rate %.3f) %s",
        point.id, experiment, tally.n_attempted - tally.n_failed, tally.n_failed,
        tally.failure_rate, list(tally.failure_kinds),
    )  # fmt: skip
    if tally.skipped:
        logger.warning("%s [%s]: skipped: %s", point.id, experiment, tally.skipped)
    elif tally.exceeds(max_rate):
        message = (
            f"{point.id} [{experiment}]: {tally.n_failed} of {tally.n_attempted} realisations "
            f"failed (rate {tally.failure_rate:.3f} > ensemble.max_failure_rate {max_rate}); "
            f"reasons: {list(tally.reasons)[:5]}"
        )
        logger.error(message)
        raise ResponseFailureError(message)


def _load(ensemble_path, expect=None) -> tuple[list[ContactNetwork], np.ndarray]:
    """The networks and pack indices of an ensemble store; ``expect`` (identity fields, e.g.
    :func:`~isostatic.workflow.identity.point_expectation`) refuses a store of another point."""
    with _quiet_snakemake_marker():
        networks = read_ensemble(ensemble_path, expect=expect)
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
        networks, idx = _load(ensemble_path, point_expectation(point, seed))
        experiments = [("point", (point.id,), None, out_path)]
        (path,) = _run_experiments(
            point, run, networks, idx, settings, experiments, threads, logger
        )
    return path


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
        networks, idx = _load(ensemble_path, point_expectation(point, seed))
        paths = _run_experiments(
            point, run, networks, idx, settings, experiments, threads, logger,
            allow_skip=True,
        )  # fmt: skip
    return tuple(paths)
