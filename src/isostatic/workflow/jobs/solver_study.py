"""The speed-accuracy study of the force solvers (chart 1) and of the null-space count, an I/O
adapter of :mod:`isostatic.experiments.solver_study`."""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence

from isostatic.experiments.solver_study import compare_rank_methods, compare_solvers, study_networks
from isostatic.plotting.speed_accuracy import plot_rank_comparison, plot_solver_comparison
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import json_safe, write_json_atomic

__all__ = ["records_to_json", "speed_accuracy_job"]


def records_to_json(records, references=None) -> dict:
    """Plain-JSON form of study records (NaN and infinities as null)."""
    rows = [json_safe(dataclasses.asdict(r)) for r in records]
    return {"records": rows, "references": references or {}}


def speed_accuracy_job(
    seed: int, sizes: Sequence[int], n_loads: int, outputs: Mapping[str, str], logger
) -> None:
    """Body of the rule ``speed_accuracy``: :func:`compare_solvers` and
    :func:`compare_rank_methods` on the study's networks; ``outputs`` keys ``solvers_json``,
    ``solvers_png``, ``rank_json``, ``rank_png``."""
    nets = study_networks(seed, sizes=tuple(sizes))
    logger.info("built %d networks: %s", len(nets), ", ".join(nets))
    records, refs = compare_solvers(nets, n_loads=n_loads)
    for r in records:
        logger.info("%s %s tol=%s: %s", r.label, r.method, r.tolerance, r.status)
    write_json_atomic(outputs["solvers_json"], records_to_json(records, refs))
    save_figure(plot_solver_comparison(records)[0].figure, outputs["solvers_png"])
    ranks = compare_rank_methods(nets)
    for r in ranks:
        logger.info("rank %s: sparse %.3fs (%s) dense %.3fs agree=%s", r.label, r.sparse_seconds,
                    r.sparse_status, r.dense_seconds, r.agree)  # fmt: skip
    write_json_atomic(outputs["rank_json"], records_to_json(ranks))
    save_figure(plot_rank_comparison(ranks).figure, outputs["rank_png"])
