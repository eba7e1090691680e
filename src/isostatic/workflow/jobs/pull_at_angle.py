"""Job body of the rule ``pull_at_angle`` (Fig. PullAtAngle): read the sequential ensemble, call
:func:`isostatic.experiments.pull_at_angle.pull_at_angle` (the science and its description),
write the JSON and the figure. One task per pack (:func:`~isostatic.workflow.tasks.map_tasks`).
"""

from __future__ import annotations

import functools
import os
import time
import warnings
from collections.abc import Callable, Mapping
from typing import Any

from isostatic.experiments.null_stress import NullStressSettings
from isostatic.experiments.pull_at_angle import pull_at_angle
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble
from isostatic.workflow.tasks import map_tasks

__all__ = ["read_networks", "run_pull_at_angle_job", "task_mapper"]


def read_networks(path: str | os.PathLike) -> list[ContactNetwork]:
    """The packs of an ensemble store (Snakemake's timestamp marker warning silenced)."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
        return read_ensemble(path)


def task_mapper(threads: int, scheduler: str | None, logger, label: str) -> Callable:
    """The ``map_fn`` an experiment gets: :func:`map_tasks` with the job's workers and log."""
    return functools.partial(
        map_tasks, threads=threads, scheduler=scheduler, logger=logger, label=label
    )


def run_pull_at_angle_job(
    point: SweepPoint,
    ensemble_store: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike],
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Body of the rule ``pull_at_angle`` (Fig. PullAtAngle; the science:
    :mod:`isostatic.experiments.pull_at_angle`). ``outputs``: ``json`` and ``figure``."""
    from isostatic import __version__
    from isostatic.plotting.null_stress import plot_pull_at_angle

    with job_logger(log_path) as logger:
        t0 = time.process_time()
        r = pull_at_angle(
            read_networks(ensemble_store),
            settings=settings,
            response=response,
            seed=seed,
            point_id=point.id,
            map_fn=task_mapper(threads, scheduler, logger, "pull_at_angle pack"),
        )
        record = {
            **r.record,
            "package_version": __version__,
            "seconds_cpu_main": round(time.process_time() - t0, 3),
        }
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        n = record["n_realisations_per_angle"]
        ax = plot_pull_at_angle(
            r.x,
            r.mean,
            r.sem,
            settings.angles,
            r.peaks,
            r.peak_errors,
            depth=response.depth,
            n_realisations=n,
        )
        save_figure(ax.figure, outputs["figure"])
        logger.info("wrote %s and %s", outputs["json"], outputs["figure"])
        return record
