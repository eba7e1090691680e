"""Job of the rule ``annealed_floors`` (issue 6; paper Sec. IV.C, App. B): an I/O adapter of
:func:`isostatic.experiments.annealing.annealing_study` (the protocol, its records and their
meaning are documented there)."""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping, Sequence

from isostatic.experiments import annealing as experiment
from isostatic.forcing import ResponseSettings
from isostatic.plotting.annealing import plot_annealed_responses, plot_annealing
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble

__all__ = ["run_annealing_job"]


def run_annealing_job(
    ensemble_paths: Sequence[str | os.PathLike], json_path: str | os.PathLike,
    figure_path: str | os.PathLike, *, seed: int, steps: int, heights: Sequence[float],
    n_reference: int, max_packs: int, log_path: str | os.PathLike | None = None,
    start_spacing: float | None = None, max_starts: int | None = None,
    anneal_options: Mapping | None = None, responses: ResponseSettings | None = None,
    response_splits: int = 25, response_figure_path: str | os.PathLike | None = None,
    repeats: int = 1,
) -> experiment.AnnealingStudy:  # fmt: skip
    """Read isotropic stores, run :func:`~isostatic.experiments.annealing.annealing_study`
    (arguments as there), write JSON (atomically) and figures.

    Packs whose ``info["status"]`` is not ``"isostatic"`` are skipped and counted. The response
    figure (mean profiles of the largest size and c(N_R), annealed vs straight floors) is
    written to ``response_figure_path`` when given (empty panels without responses).
    """
    t0 = time.perf_counter()
    with job_logger(log_path) as logger:
        packs, skipped = experiment.isostatic_packs_by_size(
            [net for path in ensemble_paths for net in read_ensemble(path)]
        )
        study = experiment.annealing_study(
            packs, seed=seed, steps=steps, heights=heights, n_reference=n_reference,
            max_packs=max_packs, start_spacing=start_spacing, max_starts=max_starts,
            anneal_options=anneal_options, responses=responses, response_splits=response_splits,
            repeats=repeats, progress=logger.info,
        )  # fmt: skip
        out = study.to_dict()
        out["inputs"] = [str(p) for p in ensemble_paths]
        out["skipped_packs_not_isostatic"] = skipped
        out["seconds"] = time.perf_counter() - t0
        write_json_atomic(json_path, out)
        save_figure(plot_annealing(study)[0, 0].figure, figure_path)
        if response_figure_path is not None:
            save_figure(plot_annealed_responses(study.responses)[0, 0].figure,
                        response_figure_path)  # fmt: skip
        logger.info("annealed floors: sizes %s, %d runs, %.1f s", study.sizes, len(study.runs),
                    out["seconds"])  # fmt: skip
        for n, summary in out["summary"].items():
            logger.info("N=%s: %s", n, json.dumps(summary))
        for kind, items in (("run", study.runs), ("choice", study.choices)):
            for r in items:
                if r.failure:
                    logger.info("failed %s N=%s pack=%s: %s", kind, r.n_beads, r.pack, r.failure)
    return study
