"""Job body of the rule ``null_stress``: read the stores and JSON, call
:func:`isostatic.experiments.null_stress.null_stress` (the science and its description), write
the JSON, the stress-map store (layout: ``docs/store_schema.md``) and the figures. One task per
pack. Inputs: the moduli JSON of the isotropic point (its ``packs`` rows give nu) and the
light-cone fit JSON of the sequential point (its ``fit`` gives phi).
"""

from __future__ import annotations

import os
import time
from collections.abc import Mapping
from typing import Any

from isostatic.experiments.null_stress import NullStressSettings, map_summary, null_stress
from isostatic.forcing import ResponseSettings
from isostatic.plotting.null_stress import figure_stress_maps, plot_null_stress
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import read_json, write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import NULL_STRESS_SCHEMA, read_packs, write_arrays
from isostatic.workflow.tasks import task_mapper

__all__ = ["run_null_stress_job"]

UNITS = {
    "length": "mean bead diameter",
    "stress": "force per length per unit applied force, compression positive",
}


def run_null_stress_job(
    sequential_point: SweepPoint, isotropic_point: SweepPoint,
    sequential_store: str | os.PathLike, isotropic_store: str | os.PathLike,
    moduli_json: str | os.PathLike, light_cone_json: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike], *, settings: NullStressSettings,
    response: ResponseSettings, seed: int, threads: int = 1,
    log_path: str | os.PathLike | None = None, scheduler: str | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Body of the rule ``null_stress``: stress maps, stress ratios, uniform load.

    ``outputs`` has keys ``json``, ``store``, ``figure`` (Fig. NullStress with the uniform-load
    panel) and ``maps_figure`` (Fig. HardTopContours). Returns the JSON record.
    """
    from isostatic import __version__

    with job_logger(log_path) as logger:
        t0 = time.process_time()
        result = null_stress(
            read_packs(sequential_store)[0], read_packs(isotropic_store)[0],
            read_json(moduli_json)["packs"], read_json(light_cone_json).get("fit"),
            settings=settings, response=response, seed=seed,
            sequential_id=sequential_point.id, isotropic_id=isotropic_point.id,
            moduli_source=str(moduli_json), light_cone_source=str(light_cone_json),
            map_fn=task_mapper(threads, scheduler, logger, "null_stress pack"),
        )  # fmt: skip
        for i, reason in result.skipped_isotropic:
            logger.warning("isotropic pack %d: no floor and ceiling: %s", i, reason)
        for name, fl in result.failures.items():
            if fl:
                logger.warning("%s: %d failed realisations, e.g. %s", name, len(fl), fl[:2])
        record = {**result.record, "package_version": __version__}
        n = record["realisations"]
        logger.info("nu = %.4f; phi = %.2f", record["nu"]["value"], record["light_cone"]["phi"])
        arrays = {f"{name}/{k}": getattr(m, k) for name, m in result.maps.items()
                  for k in ("x", "y", "sigma", "count")}  # fmt: skip
        attrs = {
            "sequential_point": sequential_point.id, "isotropic_point": isotropic_point.id,
            "nu": record["nu"]["value"], "w_map": settings.w_map,
            "grid_spacing": settings.grid_spacing, "forcing_band": settings.forcing_band,
            "load_width": settings.load_width,
            "realisations": {k: n[k] for k in ("sequential_ceiling", "isotropic_ceiling")},
            "units": UNITS,
        }  # fmt: skip
        write_arrays(outputs["store"], arrays, attrs, overwrite=True, schema=NULL_STRESS_SCHEMA)
        summary = map_summary(result.maps)
        record["stress_maps"] = {"store": str(outputs["store"]), "summary": summary}
        record["seconds_cpu_main"] = round(time.process_time() - t0, 3)
        record["seconds_cpu_tasks"] = round(result.seconds_cpu_tasks, 3)
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        logger.info("wrote %s", outputs["json"])
        save_figure(figure_stress_maps(result.maps, record), outputs["maps_figure"])
        save_figure(plot_null_stress(record).flat[0].figure, outputs["figure"])
        logger.info("figures %s, %s", outputs["figure"], outputs["maps_figure"])
        return record
