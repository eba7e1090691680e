"""The null-space statistics job: straight floors of the isotropic ensemble stores, their null
spaces (:mod:`isostatic.observables.null_space`), JSON and figures (paper Figs.
HyperstaticNullVectors and NumberNullVectors; Appendix B).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from isostatic.network import ContactNetwork
from isostatic.observables.null_space import NullSpaceStatistics, null_space_statistics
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
    packs: dict[int, list[ContactNetwork]] = {}
    skipped: dict[str, int] = {}
    for path in ensemble_paths:
        for net in read_ensemble(path):
            status = net.info.get("status", "isostatic")
            n_nominal = int(net.info.get("n_beads", net.n_beads))
            if status != "isostatic":
                skipped[str(n_nominal)] = skipped.get(str(n_nominal), 0) + 1
                continue
            group = packs.setdefault(n_nominal, [])
            if max_packs is None or len(group) < max_packs:
                group.append(net)
    stats = null_space_statistics(packs, spacing=spacing, heights_per_pack=heights_per_pack)
    out = stats.to_dict()
    out["inputs"] = [str(p) for p in ensemble_paths]
    out["skipped_packs_not_isostatic"] = skipped
    out["seconds"] = time.perf_counter() - t0
    write_json_atomic(json_path, out)
    save_figures(stats, figure_paths)
    if log_path is not None:
        Path(log_path).parent.mkdir(parents=True, exist_ok=True)
        # Appended: the script's logged_job already wrote its "started" line to this file.
        with open(log_path, "a", encoding="utf-8") as fh:
            fh.write(
                f"null-space statistics: {sum(len(v) for v in packs.values())} packs, "
                f"sizes {sorted(packs)}, {len(stats.failures)} failed floors, "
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
