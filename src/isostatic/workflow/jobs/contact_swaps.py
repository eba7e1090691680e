"""Jobs of the contact-swap rules (paper Sec. VI; issue 15), I/O adapters of
:mod:`isostatic.experiments.contact_swaps` (the experiments, their seeds and every number in the
outputs): one response store per experiment, the swap records
(``results/contact_swaps/{sequential,isotropic}_swaps.json``), ``summary.json`` and the figures.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from isostatic.experiments import contact_swaps as experiment
from isostatic.experiments.contact_swaps import SwapSettings
from isostatic.forcing import ResponseSettings
from isostatic.plotting import contact_swaps as figures
from isostatic.workflow import stores
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jobs.respond import ResponseFailureError
from isostatic.workflow.jsonfile import read_json, write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.tasks import task_mapper

__all__ = ["run_isotropic_swaps", "run_sequential_swaps", "summary_job"]


def _swap_job(kind: str, point: SweepPoint, swap: SwapSettings, settings: ResponseSettings,
              ensemble_path, out_paths, json_path, run: Mapping[str, Any], target=None,
              ) -> Path:  # fmt: skip
    """Run the ``kind`` experiments (``target``: (point, ensemble path) of the isotropic ones),
    write one response store per experiment (refused above ``max_failure_rate``) and the JSON."""
    seed, max_rate = int(run["seed"]), float(run["max_failure_rate"])
    with job_logger(run["log_path"]) as logger:
        target_networks = stores.read_ensemble(target[1]) if target else None
        networks, idx = stores.read_packs(ensemble_path, packs=swap.packs)
        where = f"toward {target[0].id}" if target else swap
        logger.info("contact swaps on %d packs of %s; %s", len(networks), point.id, where)
        mapper = task_mapper(run["threads"], run["scheduler"], logger, f"contact_swaps {kind} pack")
        common = {"seed": seed, "point_id": point.id, "mapper": mapper}
        swaps = (experiment.sequential_swaps(networks, idx, settings, swap, **common) if not target
                 else experiment.isotropic_swaps(networks, idx, target_networks, settings, swap,
                                                 **common))  # fmt: skip
        for name in swaps.experiments:
            n_att, n_bad, reasons = swaps.failures(name)
            rate = n_bad / n_att if n_att else 1.0
            logger.info("%s: %d realisations, %d failed", name, n_att - n_bad, n_bad)
            if rate > max_rate:
                raise ResponseFailureError(
                    f"contact_swaps [{name}]: {n_bad} of {n_att} realisations failed (rate "
                    f"{rate:.3f} > ensemble.max_failure_rate {max_rate}); reasons: {reasons[:3]}"
                )
            z, store_id = swaps.mean_coordination(name), f"contact_swaps/{name}"
            attrs = stores.response_attrs(point, name, settings, seed, max_rate, point_id=store_id,
                                          mean_coordination=z)  # fmt: skip
            stores.write_responses(out_paths[name], swaps.realisations(name), attrs)
        extra = {"target_point": target[0].id, "target": swaps.target.tolist()} if target else {}
        payload = {"point": point.id, **extra, "settings": dataclasses.asdict(swap),
                   "experiments": swaps.angles(), "packs": swaps.pack_records()}  # fmt: skip
        return write_json_atomic(json_path, payload, safe=True)


def run_sequential_swaps(
    point: SweepPoint, swap: SwapSettings, settings: ResponseSettings, ensemble_path,
    out_paths: Mapping[str, Any], json_path, *, seed: int, max_failure_rate: float,
    threads: int = 1, log_path=None, scheduler: str | None = None,
) -> Path:  # fmt: skip
    """Body of the rule ``contact_swaps_sequential``: the five sequential experiments;
    ``out_paths`` maps each name of
    :data:`~isostatic.experiments.contact_swaps.SEQUENTIAL_EXPERIMENTS` to its store path."""
    if point.family != "sequential":
        raise ValueError(f"contact_swaps_sequential: {point.id!r} is not a sequential point")
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "threads": threads,
           "log_path": log_path, "scheduler": scheduler}  # fmt: skip
    return _swap_job("sequential", point, swap, settings, ensemble_path, out_paths, json_path, run)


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
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "threads": threads,
           "log_path": log_path, "scheduler": scheduler}  # fmt: skip
    return _swap_job("isotropic", point, swap, settings, ensemble_path, out_paths, json_path, run,
                     target=(target_point, sequential_ensemble_path))  # fmt: skip


def summary_job(
    response_paths: Mapping[str, Any], swap_json_paths: Sequence[Any], summary_path,
    figure_paths: Mapping[str, Any], *, seed: int, n_splits: int, log_path=None,
) -> list[dict[str, Any]]:  # fmt: skip
    """Body of ``contact_swaps_summary``: summary.json and the swap figures.

    ``figure_paths`` keys: ``light_cones``, ``noise``, ``fix_contact_angles``, ``progress``.
    ``seed`` (the config seed: bootstraps and noise-function splits) and ``n_splits``
    (``response.isotropic_n_splits``) are the rule's params.
    """
    swaps = {Path(p).stem: read_json(p) for p in swap_json_paths}
    with job_logger(log_path) as logger:
        responses = {name: stores.read_responses(path) for name, path in response_paths.items()}
        summary = experiment.summarise_swaps(responses, swaps, seed=int(seed),
                                             n_splits=int(n_splits))  # fmt: skip
        for row in summary.rows:
            logger.info("%s", row)
        write_json_atomic(summary_path, summary.to_json(), safe=True)
        save_figure(figures.figure_swap_light_cones(summary), figure_paths["light_cones"])
        save_figure(figures.plot_swap_noise(summary).figure, figure_paths["noise"])
        save_figure(figures.figure_fix_contact_angles(swaps), figure_paths["fix_contact_angles"])
        save_figure(figures.figure_swap_progress(swaps), figure_paths["progress"])
    return summary.rows
