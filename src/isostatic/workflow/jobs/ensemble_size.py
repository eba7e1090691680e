"""Speed against accuracy of the ensembles (speed/accuracy study, chart 2): the I/O adapter of
:func:`isostatic.experiments.ensemble_size.ensemble_size_study`."""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Mapping, Sequence

import numpy as np

from isostatic.experiments.angle_table import CENTRAL_WINDOW
from isostatic.experiments.ensemble_size import EnsembleSizeStudy, ensemble_size_study, point_costs
from isostatic.plotting.speed_accuracy import plot_ensemble_size
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import read_csv_rows, write_json_atomic
from isostatic.workflow.stores import read_responses, read_scalars

__all__ = ["ensemble_size_job", "read_benchmark"]

DESCRIPTION = (
    "light-cone angle phi (degrees) of nested random subsets of packs; pack_bootstrap_std is "
    "the statistical error, fitted as a R^-1/2 (R realisations); total error = hypot(a R^-1/2, "
    "resolution); phi_error of each point: bootstrap over packs with the resolution; noise slope "
    "by isostatic.observables.noise.noise_slope; costs in core-seconds (see cost_source)"
)


def read_benchmark(path: str | os.PathLike) -> dict[str, float] | None:
    """Last row of a Snakemake benchmark TSV (``s`` wall seconds, ``cpu_time`` core-seconds,
    ...) as floats, or None when the file does not exist or has no row."""
    rows = read_csv_rows(path, delimiter="\t")
    if not rows:
        return None
    out = {}
    for k, v in rows[-1].items():
        try:
            out[k] = float(v)
        except (TypeError, ValueError):
            continue
    return out


def ensemble_size_job(
    points: Sequence[Mapping[str, str]], seed: int, png_path, json_path, *, n_draws: int = 6,
    n_bootstrap: int = 100, targets: Sequence[float] = (0.5, 1.0, 2.0, 5.0), logger=None,
) -> list[EnsembleSizeStudy]:  # fmt: skip
    """Chart 2 from stores: ``points`` items hold ``id``, ``kind`` (table type), ``response``,
    ``ensemble``, ``build_benchmark``, ``respond_benchmark`` paths; writes the PNG and JSON."""
    studies = []
    for pt in points:
        t0 = time.perf_counter()
        arrays, attrs = read_responses(pt["response"])
        pack_cost, real_cost, source = point_costs(
            read_scalars(pt["ensemble"]),
            int(attrs.get("n_attempted", np.asarray(arrays["profiles"]).shape[0])),
            read_benchmark(pt["build_benchmark"]), read_benchmark(pt["respond_benchmark"]),
        )  # fmt: skip
        if np.asarray(arrays["profiles"]).shape[0] < 2:
            if logger:
                logger.warning("%s: fewer than 2 realisations, skipped", pt["id"])
            continue
        study = ensemble_size_study(
            arrays["profiles"], arrays["bin_centres"], float(attrs["depth"]),
            arrays["pack_index"], seed=int(seed), label=pt["id"],
            family=str(attrs.get("family", "")),
            central_window=CENTRAL_WINDOW.get(pt.get("kind", ""), 0.0),
            n_draws=n_draws, n_bootstrap=n_bootstrap, pack_cost=pack_cost,
            realisation_cost=real_cost, cost_source=source, targets=targets,
        )  # fmt: skip
        studies.append(study)
        if logger:
            logger.info(
                "%s: phi %.2f +- %.2f (%s), a = %.2f deg, exponent %.2f, %.1fs",
                pt["id"], study.phi, study.phi_error, study.status, study.fit_a,
                study.fit_exponent, time.perf_counter() - t0,
            )  # fmt: skip
    save_figure(plot_ensemble_size(studies)[0, 0].figure, png_path, dpi=110)
    record = {"description": DESCRIPTION, "error_unit": "packs", "config_seed": int(seed),
              "n_draws": n_draws, "n_bootstrap": n_bootstrap,
              "points": [dataclasses.asdict(s) for s in studies]}  # fmt: skip
    write_json_atomic(json_path, record, safe=True)
    return studies
