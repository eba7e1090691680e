"""Job body of the rule ``null_stress``: read the stores and JSON, call
:func:`isostatic.experiments.null_stress.null_stress` (the science and its description), write
the JSON, the stress-map store and the figures. One task per pack
(:func:`~isostatic.workflow.tasks.map_tasks`). The rule ``pull_at_angle`` is
:mod:`isostatic.workflow.jobs.pull_at_angle` (its entry point is importable from here too), and
:func:`choose_points` / :func:`output_paths` serve both rules.

Inputs: the moduli JSON of the isotropic point (``results/moduli/isotropic/<point>.json``, its
``packs`` rows give nu) and the light-cone fit JSON of the sequential point
(``results/fits/light_cone/sequential/<point>.json``, its ``fit`` gives phi).

Stress-map store ``results/null_stress/stress_maps.zarr`` (:func:`write_arrays`; one
:class:`~isostatic.experiments.null_stress.StressMap` per system):

======================================  ================  ========================================
array                                   shape             meaning
======================================  ================  ========================================
``<system>/x``, ``<system>/y``          (nx,), (ny,)      grid relative to the forcing point
``<system>/sigma``                      (ny, nx, 2, 2)    mean coarse-grained stress (w = w_map),
                                                          compression positive, per unit force
``<system>/count``                      (ny, nx)          realisations averaged at each point
======================================  ================  ========================================

for systems ``isotropic_ceiling``, ``sequential_ceiling`` and ``elastic_strip`` (count: 1 where
evaluated, 0 within w of a wall). Attributes: ``nu``, ``w_map``, point ids, realisation counts.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Mapping
from typing import Any

from isostatic.experiments.null_stress import PAPER, NullStressSettings, null_stress
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import (
    SweepPoint,
    default_sequential_point,
    point_by_id,
    sweep_points,
    validate_config,
)
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jobs.pull_at_angle import read_networks, run_pull_at_angle_job, task_mapper
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import write_arrays

__all__ = [
    "PAPER",
    "NullStressSettings",
    "choose_points",
    "output_paths",
    "run_null_stress_job",
    "run_pull_at_angle_job",
]

STORE_SCHEMA = "isostatic.null_stress_maps"
UNITS = {
    "length": "mean bead diameter",
    "stress": "force per length per unit applied force, compression positive",
}


def choose_points(config: Mapping[str, Any]) -> tuple[SweepPoint | None, SweepPoint | None]:
    """(sequential point, isotropic point) of the experiments; None where the sweep has none.

    ``null_stress.sequential_point`` / ``isotropic_point`` name them; null: the sequential
    bidisperse alpha 1.4 point (else the first sequential point) and the isotropic point with
    n_beads nearest 500 (the paper's N = 500; ties: the smaller).
    """
    config = validate_config(config)
    c = config["null_stress"]
    points = sweep_points(config)
    seq = [p for p in points if p.family == "sequential"]
    iso = [p for p in points if p.family == "isotropic"]
    if c["sequential_point"] is not None:
        s = point_by_id(config, c["sequential_point"])
    else:
        s = default_sequential_point(seq)
    if c["isotropic_point"] is not None:
        i = point_by_id(config, c["isotropic_point"])
    else:
        key = lambda p: (abs(p.parameters["n_beads"] - 500), p.parameters["n_beads"])  # noqa: E731
        i = min(iso, key=key) if iso else None
    for point, family in ((s, "sequential"), (i, "isotropic")):
        if point is not None and point.family != family:
            raise ValueError(f"null_stress.{family}_point = {point.id!r}: not a {family} point")
    return s, i


def _json(path) -> dict[str, Any]:
    with open(path) as fh:
        return json.load(fh)


def run_null_stress_job(
    sequential_point: SweepPoint,
    isotropic_point: SweepPoint,
    sequential_store: str | os.PathLike,
    isotropic_store: str | os.PathLike,
    moduli_json: str | os.PathLike,
    light_cone_json: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike],
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Body of the rule ``null_stress``: stress maps, stress ratios, uniform load.

    ``outputs`` has keys ``json``, ``store``, ``figure`` (Fig. NullStress with the uniform-load
    panel) and ``maps_figure`` (Fig. HardTopContours). Returns the JSON record.
    """
    from isostatic import __version__
    from isostatic.experiments.null_stress import map_summary
    from isostatic.plotting.null_stress import figure_stress_maps, plot_null_stress

    with job_logger(log_path) as logger:
        t0 = time.process_time()
        result = null_stress(
            read_networks(sequential_store),
            read_networks(isotropic_store),
            _json(moduli_json)["packs"],
            _json(light_cone_json).get("fit"),
            settings=settings,
            response=response,
            seed=seed,
            sequential_id=sequential_point.id,
            isotropic_id=isotropic_point.id,
            moduli_source=str(moduli_json),
            light_cone_source=str(light_cone_json),
            map_fn=task_mapper(threads, scheduler, logger, "null_stress pack"),
        )
        for i, reason in result.skipped_isotropic:
            logger.warning("isotropic pack %d: no floor and ceiling: %s", i, reason)
        for name, fl in result.failures.items():
            if fl:
                logger.warning("%s: %d failed realisations, e.g. %s", name, len(fl), fl[:2])
        record = {**result.record, "package_version": __version__}
        n = record["realisations"]
        logger.info("nu = %.4f; phi = %.2f", record["nu"]["value"], record["light_cone"]["phi"])
        arrays = {
            f"{name}/{k}": getattr(m, k)
            for name, m in result.maps.items()
            for k in ("x", "y", "sigma", "count")
        }
        attrs = {
            "sequential_point": sequential_point.id,
            "isotropic_point": isotropic_point.id,
            "nu": record["nu"]["value"],
            "w_map": settings.w_map,
            "grid_spacing": settings.grid_spacing,
            "forcing_band": settings.forcing_band,
            "load_width": settings.load_width,
            "realisations": {k: n[k] for k in ("sequential_ceiling", "isotropic_ceiling")},
            "units": UNITS,
        }
        write_arrays(outputs["store"], arrays, attrs, overwrite=True, schema=STORE_SCHEMA)
        record["stress_maps"] = {
            "store": str(outputs["store"]),
            "summary": map_summary(result.maps),
        }
        record["seconds_cpu_main"] = round(time.process_time() - t0, 3)
        record["seconds_cpu_tasks"] = round(result.seconds_cpu_tasks, 3)
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        logger.info("wrote %s", outputs["json"])
        save_figure(figure_stress_maps(result.maps, record), outputs["maps_figure"])
        save_figure(plot_null_stress(record).flat[0].figure, outputs["figure"])
        logger.info("figures %s, %s", outputs["figure"], outputs["maps_figure"])
        return record


def output_paths() -> dict[str, dict[str, str]]:
    """Workflow paths of the two rules' outputs."""
    return {
        "null_stress": {
            "json": "results/null_stress/null_stress.json",
            "store": "results/null_stress/stress_maps.zarr",
            "figure": "results/figures/null_stress.png",
            "maps_figure": "results/figures/stress_maps.png",
        },
        "pull_at_angle": {
            "json": "results/pull_at_angle/pull_at_angle.json",
            "figure": "results/figures/pull_at_angle.png",
        },
    }
