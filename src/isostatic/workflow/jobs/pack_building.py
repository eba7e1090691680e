"""The pack-building chart of the speed-accuracy study (chart 3): the per-pack task of
:mod:`isostatic.experiments.pack_building` mapped over workers, the chart and the JSON."""

from __future__ import annotations

import dataclasses
import logging
import time
from collections.abc import Sequence

from isostatic.experiments import pack_building as experiment
from isostatic.plotting.speed_accuracy import plot_pack_building
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.tasks import map_tasks

__all__ = ["pack_building_job", "pack_building_study"]

DESCRIPTION = (
    "jammed packs (isostatic.packs.jammed, bidisperse) built with one minimiser setting varied "
    "at a time; same pack seeds for every setting; build_time is wall time inside the builder "
    "(s), cpu_time CPU seconds of the build; phi the packing fraction of all beads at "
    "acceptance; success = status 'isostatic' (contact count 2 N')"
)


def pack_building_study(
    seed: int, *, sizes: Sequence[int] = (64, 128), n_packs: int = 8, alpha: float = 1.4,
    settings: Sequence[tuple[str, float | None, float]] | None = None, threads: int = 1,
    logger: logging.Logger | None = None,
) -> list[experiment.PackBuildRecord]:  # fmt: skip
    """:func:`isostatic.experiments.pack_building.pack_building_study` with one task per pack:
    ``threads == 1`` runs serially in this process (cleanest timings), otherwise on a local Dask
    cluster. One log line per pack when ``logger`` is given."""
    args = experiment.pack_building_tasks(seed, sizes, n_packs, alpha, settings)
    experiment.warm_up(seed, alpha)

    def report(k: int, r: experiment.PackBuildRecord, done: int) -> None:
        if logger:
            logger.info("N=%d pack %d force_tol=%g dphi_min=%g: %s %.3fs", r.n_beads,
                        r.pack, r.force_tol, r.dphi_min, r.status, r.build_time)  # fmt: skip

    return map_tasks(experiment.build_one, args, threads=int(threads), on_result=report)


def pack_building_job(
    seed: int, png_path, json_path, *, sizes: Sequence[int] = (64, 128), n_packs: int = 8,
    alpha: float = 1.4, force_tols: Sequence[float] = (1e-8, 1e-10, 1e-12, 1e-13, 1e-14),
    dphi_mins: Sequence[float] = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12), threads: int = 1,
    logger=None,
) -> list[experiment.SettingSummary]:  # fmt: skip
    """Chart 3: build, summarise, plot and write the JSON (records and summaries)."""
    t0 = time.perf_counter()
    records = pack_building_study(seed, sizes=sizes, n_packs=n_packs, alpha=alpha,
                                  settings=experiment.build_settings(force_tols, dphi_mins),
                                  threads=threads, logger=logger)  # fmt: skip
    summaries = experiment.summarise_pack_building(records)
    save_figure(plot_pack_building(summaries)[0, 0].figure, png_path, dpi=110)
    record = {
        "description": DESCRIPTION, "config_seed": int(seed), "alpha": alpha,
        "sizes": list(sizes), "n_packs": n_packs,
        "defaults": experiment.pack_building_defaults(sizes, alpha),
        "total_seconds": time.perf_counter() - t0,
        "summaries": [dataclasses.asdict(s) for s in summaries],
        "records": [dataclasses.asdict(r) for r in records],
    }  # fmt: skip
    write_json_atomic(json_path, record, safe=True)
    return summaries
