"""Job body of the rule ``pull_at_angle`` (Fig. PullAtAngle), an I/O adapter of
:func:`isostatic.experiments.pull_at_angle.pull_at_angle`; one task per pack."""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from typing import Any

from isostatic.experiments.null_stress import NullStressSettings
from isostatic.experiments.pull_at_angle import pull_at_angle
from isostatic.forcing import ResponseSettings
from isostatic.plotting.null_stress import plot_pull_at_angle
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_packs
from isostatic.workflow.tasks import task_mapper

__all__ = ["run_pull_at_angle_job"]


def run_pull_at_angle_job(
    point: SweepPoint, ensemble_store: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike], *, settings: NullStressSettings,
    response: ResponseSettings, seed: int, threads: int = 1,
    log_path: str | os.PathLike | None = None, scheduler: str | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Body of the rule ``pull_at_angle`` (Fig. PullAtAngle). ``outputs``: ``json`` and
    ``figure``. Returns the JSON record."""
    from isostatic import __version__

    with job_logger(log_path) as logger:
        t0 = time.process_time()
        r = pull_at_angle(
            read_packs(ensemble_store)[0], settings=settings, response=response, seed=seed,
            point_id=point.id, map_fn=task_mapper(threads, scheduler, logger, "pull_at_angle pack"),
        )  # fmt: skip
        record = {**r.record, "package_version": __version__,
                  "seconds_cpu_main": round(time.process_time() - t0, 3)}  # fmt: skip
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        ax = plot_pull_at_angle(r.x, r.mean, r.sem, settings.angles, r.peaks, r.peak_errors,
                                depth=response.depth,
                                n_realisations=record["n_realisations_per_angle"])  # fmt: skip
        save_figure(ax.figure, outputs["figure"])
        logger.info("wrote %s and %s", outputs["json"], outputs["figure"])
        return record
