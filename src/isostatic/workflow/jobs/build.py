"""Build the ensemble of one sweep point: one task per pack, serially or on a Dask cluster.

The pack, its seed and the failure bookkeeping are :mod:`isostatic.experiments.ensemble`
(:func:`~isostatic.experiments.ensemble.build_pack`, the Dask task); this module maps it over
packs (:func:`isostatic.workflow.tasks.map_tasks`, submitted with ``pure=False``: Dask would
otherwise compute identical-looking calls once), logs progress and writes the store. Only
successful packs are stored; the store attributes carry ``n_requested``, ``n_failed``,
``failure_rate`` and the list of ``failures``. A failure rate above ``max_failure_rate`` raises
:class:`EnsembleFailureError` and writes no store.
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from pathlib import Path

import numpy as np

from isostatic.experiments.ensemble import (
    BUILDER_NAMES,
    BUILDERS,
    MISSING_STATUS,
    OK_STATUSES,
    Builder,
    EnsembleBuild,
    EnsembleFailureError,
    PackOutcome,
    build_pack,
    builder_for,
    check_build_request,
    default_width,
    failed_outcome,
)
from isostatic.experiments.ensemble import pack_seed_sequence as _pack_seed_sequence
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import is_complete, read_attrs, write_ensemble
from isostatic.workflow.tasks import map_tasks

__all__ = [
    "BUILDERS",
    "BUILDER_NAMES",
    "MISSING_STATUS",
    "OK_STATUSES",
    "Builder",
    "EnsembleBuild",
    "EnsembleFailureError",
    "PackOutcome",
    "build_ensemble",
    "build_pack",
    "builder_for",
    "default_width",
    "pack_seed_sequence",
    "run_build_job",
]


def pack_seed_sequence(seed: int, point: SweepPoint, pack_index: int) -> np.random.SeedSequence:
    """The SeedSequence of pack ``pack_index`` of ``point`` (its entropy is stored per pack)."""
    return _pack_seed_sequence(seed, point.family, point.parameters, pack_index)


def _log_outcome(logger: logging.Logger, o: PackOutcome, done: int, total: int) -> None:
    if o.ok:
        logger.info("pack %d done (%d/%d) in %.2f s", o.pack_index, done, total, o.seconds)
    else:
        logger.warning(
            "pack %d FAILED (%d/%d): status=%s reason=%s", o.pack_index, done, total, o.status,
            o.reason,
        )  # fmt: skip


def build_ensemble(
    point: SweepPoint,
    n_packs: int,
    seed: int,
    *,
    threads: int = 1,
    scheduler: str | None = None,
    log: str | os.PathLike | logging.Logger | None = None,
    progress: bool = True,
    max_failure_rate: float | None = None,
    builder: Builder | None = None,
) -> EnsembleBuild:
    """Build the ``n_packs`` packs of a sweep point.

    Parameters
    ----------
    point : SweepPoint
    n_packs : int
        Packs to build (>= 1).
    seed : int
        Config seed (>= 0).
    threads : int
        Worker processes of the local Dask cluster; 1 builds serially in this process. Ignored
        when ``scheduler`` is given.
    scheduler : str, optional
        Address of an existing Dask scheduler to send the tasks to.
    log : path, Logger or None
        Where progress lines go (a file is appended to).
    progress : bool
        Log one line per completed pack (otherwise only failures and the summary).
    max_failure_rate : float, optional
        Raise :class:`EnsembleFailureError` when more than this fraction of packs fail.
    builder : callable, optional
        ``builder(parameters, seed_sequence) -> ContactNetwork``; default
        ``builder_for(point.family)``. Must be picklable for Dask.

    Returns
    -------
    EnsembleBuild
        Outcomes in pack order; ``.networks`` are the successful networks in pack order.
    """
    if not isinstance(point, SweepPoint):
        raise TypeError(f"point must be a SweepPoint; got {type(point).__name__}")
    check_build_request(n_packs, seed, threads, max_failure_rate)
    build = builder if builder is not None else builder_for(point.family)
    params = dict(point.parameters)
    # More workers than packs would only cost start-up time.
    n_packs, seed, threads = int(n_packs), int(seed), min(int(threads), int(n_packs))

    start = time.perf_counter()
    with job_logger(log) as logger:
        where = scheduler or ("serial" if threads == 1 else f"LocalCluster({threads} processes)")
        logger.info("building %s: %d packs, seed %d, on %s", point.id, n_packs, seed, where)

        def report(k: int, o: PackOutcome, done: int) -> None:
            if progress or not o.ok:
                _log_outcome(logger, o, done, n_packs)

        def killed(k: int, exc: BaseException) -> PackOutcome:
            # A dead worker (KilledWorker) loses that pack only; it is recorded, never dropped.
            return failed_outcome(seed, point.family, params, k, exc)

        built = map_tasks(
            build_pack,
            [(build, point.family, params, seed, k) for k in range(n_packs)],
            threads=threads,
            scheduler=scheduler,
            on_result=report,
            killed=killed,
        )
        result = EnsembleBuild(point, seed, tuple(built), time.perf_counter() - start)
        logger.info(
            "%s: %d/%d packs ok, failure rate %.3f, %.2f s",
            point.id,
            len(result.networks),
            n_packs,
            result.failure_rate,
            result.seconds,
        )
        message = result.failure_message(max_failure_rate)
        if message is not None:
            logger.error(message)
            raise EnsembleFailureError(message)
    return result


# ------------------------------------------------------------------------- Snakemake job
def run_build_job(
    point: SweepPoint,
    out_path: str | os.PathLike,
    *,
    n_packs: int,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
    builder: Builder | None = None,
) -> Path:
    """Build one sweep point's ensemble store (the body of Snakemake's ``build_ensemble``).

    Skips the work when a complete store for the same point, seed and pack count exists. An
    incomplete directory at ``out_path`` (not written by :func:`write_ensemble`) is removed.
    Every value that shapes the store arrives as an argument (the rule's ``params``).

    Parameters
    ----------
    point : SweepPoint
    out_path : path-like
        Final store path.
    n_packs : int
        Packs to build (config ``ensemble.packs.<family>``).
    seed : int
        Config seed.
    max_failure_rate : float
        Config ``ensemble.max_failure_rate``: above it the job fails and writes nothing.
    threads : int
        Dask worker processes (see :func:`build_ensemble`).
    log_path : path-like or None
        Progress log file.
    scheduler : str, optional
        Address of an existing Dask scheduler (config ``dask.scheduler``).
    builder : callable, optional
        Override of the family's builder (tests).

    Returns
    -------
    Path
        ``out_path``.
    """
    out_path = Path(out_path)
    expected = {
        "family": point.family,
        "parameters": dict(point.parameters),
        "config_seed": int(seed),
        "n_requested": int(n_packs),
    }
    with job_logger(log_path) as logger:
        if is_complete(out_path):
            attrs = read_attrs(out_path)
            if all(attrs.get(k) == v for k, v in expected.items()):
                logger.info("%s: complete store %s exists; skipping", point.id, out_path)
                return out_path
            logger.info("%s: store %s is for other settings; rebuilding", point.id, out_path)
        elif out_path.exists():
            logger.info("%s: removing incomplete %s", point.id, out_path)
            shutil.rmtree(out_path)
        result = build_ensemble(
            point,
            int(n_packs),
            int(seed),
            threads=threads,
            scheduler=scheduler,
            log=logger,
            max_failure_rate=max_failure_rate,
            builder=builder,
        )
        attrs = {**result.attrs(), "threads": int(threads)}
        attrs["max_failure_rate"] = max_failure_rate
        write_ensemble(
            out_path, result.networks, attrs=attrs, scalars=result.scalars(), overwrite=True
        )
        logger.info("%s: wrote %s", point.id, out_path)
    return out_path
