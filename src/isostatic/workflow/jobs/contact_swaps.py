"""Jobs of the contact-swap rules (paper Sec. VI; issue 15): I/O adapters.

The experiments, their seeds and every number in the outputs are documented in
:mod:`isostatic.experiments.contact_swaps`; the figures are drawn by
:mod:`isostatic.plotting.contact_swaps`. Here: reading the ensembles, writing one response store
per experiment under ``results/contact_swaps/responses/``,
``results/contact_swaps/{sequential,isotropic}_swaps.json`` (per pack and stage the swap
records; per experiment <theta> and Z), ``summary.json`` (one row per experiment) and the
figures.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from isostatic.experiments.contact_swaps import (
    SwapRun,
    SwapSettings,
    isotropic_swaps,
    sequential_swaps,
    summarise_swaps,
)
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.respond import ResponseFailureError
from isostatic.workflow.jsonfile import read_json, write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble, read_packs, read_responses, write_responses
from isostatic.workflow.tasks import task_mapper

__all__ = ["run_isotropic_swaps", "run_sequential_swaps", "summary_job"]


def _write(run: SwapRun, out_paths, point, seed, max_failure_rate, settings, logger) -> None:
    """One response store per experiment; refuse a failure rate above ``max_failure_rate``."""
    max_rate = float(max_failure_rate)
    for name in run.experiments:
        n_att, n_bad, reasons = run.failures(name)
        rate = n_bad / n_att if n_att else 1.0
        logger.info("%s: %d realisations, %d failed", name, n_att - n_bad, n_bad)
        if rate > max_rate:
            raise ResponseFailureError(
                f"contact_swaps [{name}]: {n_bad} of {n_att} realisations failed (rate "
                f"{rate:.3f} > ensemble.max_failure_rate {max_rate}); reasons: {reasons[:3]}"
            )
        attrs = {
            "family": point.family, "experiment": name, "point_id": f"contact_swaps/{name}",
            "source_point": point.id, "parameters": dict(point.parameters),
            "config_seed": int(seed), "depth": settings.depth,
            "requested_bin_width": settings.bin_width, "strip_height": settings.strip_height,
            "forcings_per_pack": settings.forcings, "forcing_rule": settings.describe(),
            "max_failure_rate": max_rate, "skipped": "",
            "mean_coordination": run.mean_coordination(name),
        }  # fmt: skip
        write_responses(out_paths[name], run.realisations(name), attrs)


def _payload(run: SwapRun, point, swap, **extra) -> dict[str, Any]:
    return {"point": point.id, **extra, "settings": dataclasses.asdict(swap),
            "experiments": run.angles(), "packs": run.pack_records()}  # fmt: skip


def run_sequential_swaps(
    point: SweepPoint, swap: SwapSettings, settings: ResponseSettings, ensemble_path,
    out_paths: Mapping[str, Any], json_path, *, seed: int, max_failure_rate: float,
    threads: int = 1, log_path=None, scheduler: str | None = None,
) -> Path:  # fmt: skip
    """Body of the rule ``contact_swaps_sequential``: the five sequential experiments.

    Every value that shapes the result arrives as an argument (the rule's ``params``).
    ``out_paths`` maps each name of
    :data:`~isostatic.experiments.contact_swaps.SEQUENTIAL_EXPERIMENTS` to its store path.
    """
    if point.family != "sequential":
        raise ValueError(f"contact_swaps_sequential: {point.id!r} is not a sequential point")
    with job_logger(log_path) as logger:
        networks, idx = read_packs(ensemble_path, packs=swap.packs)
        logger.info("contact swaps on %d packs of %s; %s", len(networks), point.id, swap)
        mapper = task_mapper(threads, scheduler, logger, "contact_swaps sequential pack")
        run = sequential_swaps(networks, idx, settings, swap, seed=int(seed), point_id=point.id,
                               mapper=mapper)  # fmt: skip
        _write(run, out_paths, point, seed, max_failure_rate, settings, logger)
        return write_json_atomic(json_path, _payload(run, point, swap), safe=True)


def run_isotropic_swaps(
    point: SweepPoint, target_point: SweepPoint, swap: SwapSettings, settings: ResponseSettings,
    ensemble_path, sequential_ensemble_path, out_paths: Mapping[str, Any], json_path, *,
    seed: int, max_failure_rate: float, threads: int = 1, log_path=None,
    scheduler: str | None = None,
) -> Path:  # fmt: skip
    """Body of the rule ``contact_swaps_isotropic``: the two isotropic experiments, toward the
    pooled P(theta) of the sequential ensemble at ``sequential_ensemble_path`` (``target_point``).
    Arguments as :func:`run_sequential_swaps`."""
    if point.family != "isotropic" or target_point.family != "sequential":
        raise ValueError(
            f"contact_swaps_isotropic needs an isotropic and a sequential point; got {point.id!r} "
            f"and {target_point.id!r}"
        )
    with job_logger(log_path) as logger:
        target_networks = read_ensemble(sequential_ensemble_path)
        networks, idx = read_packs(ensemble_path, packs=swap.packs)
        logger.info(
            "contact swaps on %d packs of %s toward %s", len(networks), point.id, target_point.id
        )
        mapper = task_mapper(threads, scheduler, logger, "contact_swaps isotropic pack")
        run = isotropic_swaps(networks, idx, target_networks, settings, swap, seed=int(seed),
                              point_id=point.id, mapper=mapper)  # fmt: skip
        _write(run, out_paths, point, seed, max_failure_rate, settings, logger)
        payload = _payload(run, point, swap, target_point=target_point.id,
                           target=run.target.tolist())  # fmt: skip
        return write_json_atomic(json_path, payload, safe=True)


def summary_job(
    response_paths: Mapping[str, Any], swap_json_paths: Sequence[Any], summary_path,
    figure_paths: Mapping[str, Any], *, seed: int, n_splits: int, log_path=None,
) -> list[dict[str, Any]]:  # fmt: skip
    """Body of ``contact_swaps_summary``: summary.json and the swap figures.

    ``figure_paths`` keys: ``light_cones``, ``noise``, ``fix_contact_angles``, ``progress``.
    ``seed`` (the config seed: bootstraps and noise-function splits) and ``n_splits``
    (``response.isotropic_n_splits``) are the rule's params.
    """
    from isostatic.plotting import contact_swaps as figures
    from isostatic.workflow.figures import save_figure

    swaps = {Path(p).stem: read_json(p) for p in swap_json_paths}
    with job_logger(log_path) as logger:
        stores = {name: read_responses(path) for name, path in response_paths.items()}
        summary = summarise_swaps(stores, swaps, seed=int(seed), n_splits=int(n_splits))
        for row in summary.rows:
            logger.info("%s", row)
        write_json_atomic(summary_path, summary.to_json(), safe=True)
        save_figure(figures.figure_swap_light_cones(summary), figure_paths["light_cones"])
        save_figure(figures.plot_swap_noise(summary).figure, figure_paths["noise"])
        save_figure(figures.figure_fix_contact_angles(swaps), figure_paths["fix_contact_angles"])
        save_figure(figures.figure_swap_progress(swaps), figure_paths["progress"])
    return summary.rows
