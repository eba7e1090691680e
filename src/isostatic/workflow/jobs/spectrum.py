"""The density-of-states job (paper Sec. V, Figs. HardTopDoS and CompareDensityOfStates), an I/O
adapter of :func:`isostatic.experiments.density_of_states.density_of_states_study`."""

from __future__ import annotations

import os
import time
from typing import Any

from isostatic.experiments import density_of_states as dos
from isostatic.floors.preparations import HYPERSTATIC_FACTOR
from isostatic.plotting.spectrum import plot_density_of_states
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_packs

__all__ = ["density_of_states_job"]

UNITS = {
    "omega": "sqrt(k/m), unit spring constant and bead mass",
    "density": "modes per mode (2N) per unit omega",
}


def density_of_states_job(
    point: SweepPoint, ensemble_path: str | os.PathLike, json_path: str | os.PathLike,
    png_path: str | os.PathLike, *, n_packs: int = dos.DOS_PACKS, bins: int = dos.DOS_BINS,
    log_bins: int = dos.DOS_LOG_BINS, log_path: str | os.PathLike | None = None,
) -> dict[str, Any]:  # fmt: skip
    """Body of the rule ``density_of_states``: spectra of the first ``n_packs`` packs of an
    isotropic ensemble; writes ``json_path`` (the study's summary plus the point, the store and
    the timing) and the three-panel figure ``png_path``; returns the record."""
    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    start = time.perf_counter()
    with job_logger(log_path) as logger:
        networks, idx = read_packs(ensemble_path, point_expectation(point), require=True)
        study = dos.density_of_states_study(
            networks, idx, n_packs=n_packs, bins=bins, log_bins=log_bins, progress=logger.info
        )
        for s in study.spectra:
            logger.info(
                "pack %d %s: %s, 2N = %d, zero modes %d, Z = %.3f, %.2f s %s",
                s.pack_index, s.variant, s.status, s.n_modes, s.n_zero_modes,
                s.coordination, s.seconds, s.reason,
            )  # fmt: skip
        summary = study.summary
        record = {
            "point": point.id, "ensemble": str(ensemble_path), "n_packs_requested": n_packs,
            "n_packs_in_store": len(networks), "hyperstatic_factor": HYPERSTATIC_FACTOR,
            "units": UNITS, **summary, "seconds": time.perf_counter() - start,
        }  # fmt: skip
        title = (
            f"{point.id}: density of states of $D = M M^T$, first {study.n_packs} packs "
            f"(N = {point.parameters['n_beads']} before rattler removal), mean over packs ± "
            "standard error"
        )
        save_figure(plot_density_of_states(record, title=title)[0].figure, png_path)
        write_json_atomic(json_path, record, safe=True)
        for v, e in summary["variants"].items():
            logger.info(
                "%s: zero modes %s, low-frequency D %.3f, onset exponent %.2f",
                v, e["zero_modes"], e["low_frequency_density"], e["onset_exponent"],
            )  # fmt: skip
    return record
