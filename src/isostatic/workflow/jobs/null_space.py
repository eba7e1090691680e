"""The null-space statistics job (paper Figs. HyperstaticNullVectors and NumberNullVectors; App.
B), an I/O adapter of :func:`isostatic.experiments.null_space.null_space_study`."""

from __future__ import annotations

import os
import time
from collections.abc import Sequence

from isostatic.experiments.null_space import null_space_study
from isostatic.observables.null_space import NullSpaceStatistics
from isostatic.plotting import null_space as plots
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble

__all__ = ["run_nullspace_job"]


def run_nullspace_job(
    ensemble_paths: Sequence[str | os.PathLike], json_path: str | os.PathLike,
    figure_paths: Sequence[str | os.PathLike], *, spacing: float = 2.0,
    heights_per_pack: int | None = None, max_packs: int | None = None,
    log_path: str | os.PathLike | None = None,
) -> NullSpaceStatistics:  # fmt: skip
    """Read isotropic ensemble stores, compute the statistics, write JSON and three figures
    (decay profile, mean dimension vs sqrt(N), histograms).

    Packs whose ``info["status"]`` is not ``"isostatic"`` are skipped and counted in the JSON;
    ``max_packs`` keeps only the first isostatic packs of each size (store order), which bounds
    the cost at paper ensemble sizes.
    """
    if len(figure_paths) != 3:
        # Checked before the statistics, which take minutes at paper sizes.
        raise ValueError(f"figure_paths must hold 3 paths; got {len(figure_paths)}")
    t0 = time.perf_counter()
    networks = (net for path in ensemble_paths for net in read_ensemble(path))
    study = null_space_study(
        networks, spacing=spacing, heights_per_pack=heights_per_pack, max_packs=max_packs
    )
    stats = study.statistics
    out = stats.to_dict()
    out["inputs"] = [str(p) for p in ensemble_paths]
    out["skipped_packs_not_isostatic"] = study.skipped
    out["seconds"] = time.perf_counter() - t0
    write_json_atomic(json_path, out)
    axes = (
        plots.plot_null_vector_decay(stats.profiles, stats.profile),
        plots.plot_null_dimension_scaling(stats.dimensions),
        plots.plot_null_dimension_histograms(stats.dimensions),
    )
    for ax, path in zip(axes, figure_paths, strict=True):
        save_figure(ax.figure, path)
    if log_path is not None:
        # Appended: the script's logged_job already wrote its "started" line to this file.
        with job_logger(log_path) as logger:
            logger.info("null-space statistics: %d packs, sizes %s, %d failed floors, %.1f s",
                        sum(study.n_packs.values()), sorted(study.n_packs), len(stats.failures),
                        out["seconds"])  # fmt: skip
    return stats
