"""The density-of-states job (paper Sec. V, Figs. HardTopDoS and CompareDensityOfStates): read
the first packs of an isotropic ensemble store, run
:func:`isostatic.experiments.density_of_states.density_of_states_study`, write the JSON record and
the three-panel figure (:func:`isostatic.plotting.spectrum.plot_density_of_states`).
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence
from typing import Any

from isostatic.errors import IsostaticError
from isostatic.experiments.density_of_states import (
    DOS_BINS,
    DOS_LOG_BINS,
    DOS_LOG_RANGE,
    DOS_PACKS,
    DOS_VARIANTS,
    ONSET_FIT_RANGE,
    PackSpectrum,
    density_of_states_study,
    pack_spectra,
    spectra_summary,
)
from isostatic.floors.preparations import HYPERSTATIC_FACTOR
from isostatic.observables.spectrum import MAX_DENSE_ROWS
from isostatic.plotting.spectrum import plot_density_of_states
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger

__all__ = [
    "DOS_BINS",
    "DOS_LOG_BINS",
    "DOS_LOG_RANGE",
    "DOS_PACKS",
    "DOS_VARIANTS",
    "ONSET_FIT_RANGE",
    "PackSpectrum",
    "density_of_states_job",
    "dos_point",
    "pack_spectra",
    "spectra_summary",
]


def dos_point(points: Sequence[SweepPoint], max_rows: int = MAX_DENSE_ROWS) -> SweepPoint | None:
    """The isotropic sweep point with the most beads whose 2N fits the dense limit.

    ``2 * n_beads <= max_rows`` (the builder's N before rattlers are removed bounds the free
    beads of every prepared network). None when no isotropic point qualifies.
    """
    fitting = [
        p
        for p in points
        if p.family == "isotropic" and 2 * int(p.parameters["n_beads"]) <= int(max_rows)
    ]
    if not fitting:
        return None
    return max(fitting, key=lambda p: (int(p.parameters["n_beads"]), p.id))


def density_of_states_job(
    point: SweepPoint,
    ensemble_path: str | os.PathLike,
    json_path: str | os.PathLike,
    png_path: str | os.PathLike,
    *,
    n_packs: int = DOS_PACKS,
    bins: int = DOS_BINS,
    log_bins: int = DOS_LOG_BINS,
    log_path: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Body of the Snakemake rule ``density_of_states`` (Figs. HardTopDoS and
    CompareDensityOfStates): spectra of the first ``n_packs`` packs of an isotropic ensemble.

    Writes ``json_path`` (the :func:`spectra_summary` record plus the point, the store and the
    timing) and the three-panel figure ``png_path``; returns the record.
    """
    from isostatic.workflow.jobs.respond import _load

    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    start = time.perf_counter()
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path, point_expectation(point))
        if not networks:
            raise IsostaticError(f"{ensemble_path}: the ensemble store holds no pack")
        study = density_of_states_study(
            networks, idx, n_packs=n_packs, bins=bins, log_bins=log_bins
        )
        for s in study.spectra:
            logger.info(
                "pack %d %s: %s, 2N = %d, zero modes %d, Z = %.3f, %.2f s %s",
                s.pack_index, s.variant, s.status, s.n_modes, s.n_zero_modes,
                s.coordination, s.seconds, s.reason,
            )  # fmt: skip
        summary = study.summary
        record = {
            "point": point.id,
            "ensemble": str(ensemble_path),
            "n_packs_requested": n_packs,
            "n_packs_in_store": len(networks),
            "hyperstatic_factor": HYPERSTATIC_FACTOR,
            "units": {
                "omega": "sqrt(k/m), unit spring constant and bead mass",
                "density": "modes per mode (2N) per unit omega",
            },
            **summary,
            "seconds": time.perf_counter() - start,
        }
        n = point.parameters["n_beads"]
        title = (
            f"{point.id}: density of states of $D = M M^T$, first {study.n_packs} packs "
            f"(N = {n} before rattler removal), mean over packs ± standard error"
        )
        axes = plot_density_of_states(record, title=title)
        save_figure(axes[0].figure, png_path)
        write_json_atomic(json_path, record, safe=True)
        for v, e in summary["variants"].items():
            logger.info(
                "%s: zero modes %s, low-frequency D %.3f, onset exponent %.2f",
                v, e["zero_modes"], e["low_frequency_density"], e["onset_exponent"],
            )  # fmt: skip
    return record
