"""Job body of the rule ``cluster_pull`` (paper Sec. IV.B, Fig. ClusterPull), an I/O adapter of
:func:`isostatic.experiments.cluster_pull.cluster_pull` (the science and its description)."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Mapping
from typing import Any

from isostatic.experiments import cluster_pull as experiment
from isostatic.forcing import ResponseSettings
from isostatic.plotting.cluster_pull import figure_cluster_pull
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_packs, read_responses

__all__ = ["cluster_pull_job", "read_floor_stores"]


def read_floor_stores(stores: Mapping[str, str | os.PathLike]) -> dict[str, tuple[dict, dict]]:
    """label -> (arrays, attrs with ``path``) of response stores, as
    :func:`isostatic.experiments.cluster_pull.response_statistics` takes them."""
    out = {}
    for label, path in stores.items():
        arrays, attrs = read_responses(path)
        out[label] = (arrays, {**attrs, "path": str(path)})
    return out


def cluster_pull_job(
    point: SweepPoint, ensemble_path: str | os.PathLike,
    floor_stores: Mapping[str, str | os.PathLike], json_path: str | os.PathLike,
    png_path: str | os.PathLike, *, settings: ResponseSettings, null_space: int = 16,
    packs: int = 10, height_step: float = 2.0, require_cluster: bool = True,
    log_path: str | os.PathLike | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Body of the Snakemake rule ``cluster_pull``: the drawn pack of the isotropic ``point``
    (its store ``ensemble_path``), the statistics of the isotropic ``floor_stores`` (label ->
    path), the isotropic response ``settings``; ``null_space``, ``packs``, ``height_step``,
    ``require_cluster`` are the ``cluster_pull`` config (schema descriptions).

    Returns
    -------
    dict
        The record written to ``json_path``.
    """
    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    start = time.perf_counter()
    with job_logger(log_path) as logger:
        networks, idx = read_packs(ensemble_path, point_expectation(point), require=True)

        def progress(row):
            logger.info("scan pack %d height %.1f: k = %s %s (%.1f s)", row["pack_index"],
                        row["height"], row["k"], row["reason"], row["seconds"])  # fmt: skip

        r = experiment.cluster_pull(
            networks, idx, read_floor_stores(floor_stores), settings=settings,
            null_space=null_space, packs=packs, height_step=height_step,
            require_cluster=require_cluster, progress=progress,
        )  # fmt: skip
        drawn, pooled = r.record["drawn"], r.record["statistics"]["pooled"]
        logger.info(
            "drawn: pack %d, height %.1f, k = %d; bead %d needs %d beads (cap %d), radius %.2f",
            drawn["pack_index"], drawn["floor_height"], drawn["k"], drawn["centre_bead"],
            drawn["beads_needed"], drawn["cap"], drawn["radius"],
        )  # fmt: skip
        record = {"point": point.id, "ensemble": str(ensemble_path), **r.record}
        title = (
            f"{point.id}, pack {drawn['pack_index']}, floor cut at y = {drawn['floor_height']:g}, "
            f"free top: k = {drawn['k']}\nunit downward net force spread over "
            f"{r.cluster.n_beads} beads (cap ceil((k + 2) / 2) = {r.cluster.max_beads})"
        )
        fig = figure_cluster_pull(r.cut, r.cluster, r.forces, r.groups, pooled, title=title)
        save_figure(fig, png_path)
        record["seconds"] = time.perf_counter() - start
        write_json_atomic(json_path, record, safe=True)
        logger.info(
            "pooled: %d decided, %.3f accepted alone, gap %s decades, mean beads %.2f vs cap %.2f",
            pooled["n_decided"], pooled["single_bead_fraction"] or math.nan,
            pooled["gap"]["decades"], pooled["mean_beads"] or math.nan,
            pooled["mean_cap"] or math.nan,
        )  # fmt: skip
    return record
