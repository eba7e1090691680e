"""Build the ensemble of one sweep point: :func:`isostatic.experiments.ensemble.build_pack` (the
pack, its seed, its failure) mapped over packs, serially or on a Dask cluster; only successful
packs are stored, the attributes count the failures (``docs/store_schema.md``).
"""

from __future__ import annotations

import logging
import os
import shutil
import time
from pathlib import Path

from isostatic.experiments import ensemble as ens
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import is_complete, read_attrs, write_ensemble
from isostatic.workflow.tasks import map_tasks

__all__ = ["build_ensemble", "run_build_job"]


def build_ensemble(
    point: SweepPoint, n_packs: int, seed: int, *, threads: int = 1,
    scheduler: str | None = None, log: str | os.PathLike | logging.Logger | None = None,
    progress: bool = True, max_failure_rate: float | None = None,
    builder: ens.Builder | None = None,
) -> ens.EnsembleBuild:  # fmt: skip
    """Build the ``n_packs`` packs of a sweep point with the config ``seed``.

    ``threads`` local worker processes (1: serially here) or the Dask ``scheduler``; progress
    lines to ``log`` (path, Logger or None), one per pack with ``progress``, else failures and
    the summary only; more than ``max_failure_rate`` failed packs raise
    :class:`~isostatic.experiments.ensemble.EnsembleFailureError`.
    ``builder(parameters, seed_sequence) -> ContactNetwork`` (picklable) overrides
    ``builder_for(point.family)``.

    Returns
    -------
    EnsembleBuild
        Outcomes in pack order; ``.networks`` the successful networks.
    """
    if not isinstance(point, SweepPoint):
        raise TypeError(f"point must be a SweepPoint; got {type(point).__name__}")
    ens.check_build_request(n_packs, seed, threads, max_failure_rate)
    build = builder if builder is not None else ens.builder_for(point.family)
    params = dict(point.parameters)
    # More workers than packs would only cost start-up time.
    n_packs, seed, threads = int(n_packs), int(seed), min(int(threads), int(n_packs))
    start = time.perf_counter()
    with job_logger(log) as logger:
        where = scheduler or ("serial" if threads == 1 else f"LocalCluster({threads} processes)")
        logger.info("building %s: %d packs, seed %d, on %s", point.id, n_packs, seed, where)

        def report(k: int, o: ens.PackOutcome, done: int) -> None:
            if o.ok and progress:
                logger.info("pack %d done (%d/%d) in %.2f s", o.pack_index, done, n_packs,
                            o.seconds)  # fmt: skip
            elif not o.ok:
                logger.warning("pack %d FAILED (%d/%d): status=%s reason=%s", o.pack_index,
                               done, n_packs, o.status, o.reason)  # fmt: skip

        def killed(k: int, exc: BaseException) -> ens.PackOutcome:
            # A dead worker (KilledWorker) loses that pack only; it is recorded, never dropped.
            return ens.failed_outcome(seed, point.family, params, k, exc)

        tasks = [(build, point.family, params, seed, k) for k in range(n_packs)]
        built = map_tasks(ens.build_pack, tasks, threads=threads, scheduler=scheduler,
                          on_result=report, killed=killed)  # fmt: skip
        result = ens.EnsembleBuild(point, seed, tuple(built), time.perf_counter() - start)
        logger.info("%s: %d/%d packs ok, failure rate %.3f, %.2f s", point.id,
                    len(result.networks), n_packs, result.failure_rate, result.seconds)  # fmt: skip
        message = result.failure_message(max_failure_rate)
        if message is not None:
            logger.error(message)
            raise ens.EnsembleFailureError(message)
    return result


def run_build_job(
    point: SweepPoint, out_path: str | os.PathLike, *, n_packs: int, seed: int,
    max_failure_rate: float, threads: int = 1, log_path: str | os.PathLike | None = None,
    scheduler: str | None = None, builder: ens.Builder | None = None,
) -> Path:  # fmt: skip
    """Body of the rule ``build_ensemble``: one sweep point's ensemble store at ``out_path``.

    Skips the work when a complete store for the same point, seed and pack count exists; an
    incomplete directory at ``out_path`` is removed. Arguments as :func:`build_ensemble`
    (``n_packs``: config ``ensemble.packs.<family>``; ``builder``: an override for tests).
    """
    out_path = Path(out_path)
    expected = {"family": point.family, "parameters": dict(point.parameters),
                "config_seed": int(seed), "n_requested": int(n_packs)}  # fmt: skip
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
        result = build_ensemble(point, int(n_packs), int(seed), threads=threads, log=logger,
                                scheduler=scheduler, max_failure_rate=max_failure_rate,
                                builder=builder)  # fmt: skip
        attrs = {**result.attrs(), "threads": int(threads), "max_failure_rate": max_failure_rate}
        write_ensemble(
            out_path, result.networks, attrs=attrs, scalars=result.scalars(), overwrite=True
        )
        logger.info("%s: wrote %s", point.id, out_path)
    return out_path
