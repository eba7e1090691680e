"""The null-space statistics job: read the isotropic ensemble stores, run
:func:`isostatic.experiments.null_space.null_space_study` (straight floors, their null spaces),
write the JSON and figures (paper Figs. HyperstaticNullVectors and NumberNullVectors; Appendix B).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from isostatic.experiments.null_space import null_space_study
from isostatic.observables.null_space import NullSpaceStatistics
from isostatic.plotting.null_space import (
    plot_null_dimension_histograms,
    plot_null_dimension_scaling,
    plot_null_vector_decay,
)
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic

__all__ = ["run_nullspace_job", "save_figures"]


def run_nullspace_job(
    ensemble_paths: Sequence[str | os.PathLike],
    json_path: str | os.PathLike,
    figure_paths: Sequence[str | os.PathLike],
    *,
    spacing: float = 2.0,
    heights_per_pack: int | None = None,
    max_packs: int | None = None,
    log_path: str | os.PathLike | None = None,
) -> NullSpaceStatistics:
    """Read isotropic ensemble stores, compute the statistics, write JSON and figures.

    Packs whose ``info["status"]`` is not ``"isostatic"`` are skipped and counted in the JSON;
    ``max_packs`` keeps only the first isostatic packs of each size (store order), which bounds
    the cost at paper ensemble sizes.
    The JSON is written atomically (temporary file, then rename).
    """
    import time

    from isostatic.workflow.stores import read_ensemble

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
    save_figures(stats, figure_paths)
    if log_path is not None:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        # Appended: the script's logged_job already wrote its "started" line to this file.
        with open(log_path, "a", encoding="utf-8") as fh:
            fh.write(
                f"null-space statistics: {sum(study.n_packs.values())} packs, "
                f"sizes {sorted(study.n_packs)}, {len(stats.failures)} failed floors, "
                f"{out['seconds']:.1f} s\n"
            )
    return stats


def save_figures(stats: NullSpaceStatistics, paths: Sequence[str | os.PathLike]) -> list[Path]:
    """Write the three figures: decay profile, mean dimension vs sqrt(N), histograms.

    Parameters
    ----------
    paths : three paths
        Image files for :func:`~isostatic.plotting.null_space.plot_null_vector_decay`,
        :func:`~isostatic.plotting.null_space.plot_null_dimension_scaling` and
        :func:`~isostatic.plotting.null_space.plot_null_dimension_histograms`.
    """
    paths = [Path(p) for p in paths]
    if len(paths) != 3:
        raise ValueError(f"paths must hold 3 figure paths; got {len(paths)}: {paths}")
    axes = (
        plot_null_vector_decay(stats.profiles, stats.profile),
        plot_null_dimension_scaling(stats.dimensions),
        plot_null_dimension_histograms(stats.dimensions),
    )
    return [save_figure(ax.figure, path) for ax, path in zip(axes, paths, strict=True)]
