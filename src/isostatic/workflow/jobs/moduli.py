"""Moduli jobs: effective moduli of every pack of an isotropic store written as JSON, and the
power-law fit over the sizes with its figure (paper Sec. V.A, Fig. ModulusDecay). I/O adapters
of :mod:`isostatic.experiments.moduli`.
"""

from __future__ import annotations

import os
import time
from collections.abc import Sequence

from isostatic.experiments.moduli import FIT_QUANTITIES, collect_moduli, fit_moduli, pack_moduli
from isostatic.observables.moduli import PAPER_EXPONENTS
from isostatic.plotting.moduli import MODULUS_STYLES, plot_moduli
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import read_json, write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_attrs, read_ensemble

__all__ = ["run_moduli_fit_job", "run_moduli_job"]


def run_moduli_job(
    store_path: str | os.PathLike, output_path: str | os.PathLike, *, point_id: str,
    parameters: dict, margin: float = 0.1, log_path: str | os.PathLike | None = None,
) -> dict:  # fmt: skip
    """Moduli of every pack of an isotropic ensemble store as one JSON file: the point,
    ``margin`` and ``region_height`` (fractions of Ly), ``packs`` (the records of
    :func:`~isostatic.experiments.moduli.pack_moduli`), the counts, the store's build failures
    and the package version."""
    from isostatic import __version__

    with job_logger(log_path) as logger:  # appended: the script logged "started" here
        start = time.perf_counter()
        expect = {"point_id": point_id, "parameters": dict(parameters)}
        networks = read_ensemble(store_path, expect=expect)
        attrs = read_attrs(store_path)
        logger.info("%s: %d packs from %s", point_id, len(networks), store_path)
        result = pack_moduli(networks, margin=margin)
        for rec in result.records:
            logger.info(
                "pack %d: status=%s K=%s G=%s nu=%s G_shear=%s %s", rec["pack"], rec["status"],
                rec["K"], rec["G"], rec["nu"], rec["G_shear"], rec.get("reason", ""),
            )  # fmt: skip
        out = {
            "point_id": point_id, "parameters": dict(parameters), "margin": float(margin),
            "region_height": 0.5 - 2.0 * float(margin),
            "units": "moduli per unit spring constant k = 1 (2-D: force per length)",
            "procedure": "isostatic.observables.moduli.effective_moduli "
            "(paper Sec. V.A, Eqn. IndividualModuli)",
            "packs": list(result.records), "n_ok": result.n_ok, "n_failed": result.n_failed,
            "build_failures": attrs.get("failures", []), "package_version": __version__,
            "seconds": round(time.perf_counter() - start, 3),
        }  # fmt: skip
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s (%d ok, %d failed)", output_path, result.n_ok, result.n_failed)
        return out


def run_moduli_fit_job(
    point_files: Sequence[str | os.PathLike], output_path: str | os.PathLike,
    figure_path: str | os.PathLike, *, n_bootstrap: int = 1000, seed: int = 0,
    log_path: str | os.PathLike | None = None,
) -> dict:  # fmt: skip
    """Fit K, G (and G_shear) = A N^-B over the per-point moduli files
    (:func:`~isostatic.experiments.moduli.fit_moduli`; errors: bootstrap over packs); JSON with
    the paper's values and the mean Poisson ratio per size, and a PNG figure."""
    with job_logger(log_path) as logger:  # appended: the script logged "started" here
        data = collect_moduli([read_json(path) for path in point_files])
        result = fit_moduli(data, n_bootstrap=n_bootstrap, seed=seed)
        for key in FIT_QUANTITIES:
            logger.info("%s: %s; against N without rattlers: %s", key, result.fits[key],
                        result.fits_nonrattler[key])  # fmt: skip
        out = {
            "model": "value = A * N**-B, least squares on log(mean) vs log(N)",
            "fits": result.fits,
            "n_definition": "fits: N = requested beads; fits_nonrattler: N = mean beads kept "
            "after rattler removal per requested N (the paper's N)",
            "fits_nonrattler": result.fits_nonrattler, "mean_nonrattlers": result.mean_nonrattlers,
            "poisson_ratio": result.poisson_ratio, "error_unit": "packs", "paper": PAPER_EXPONENTS,
            "inputs": [str(p) for p in point_files], "n_bootstrap": int(n_bootstrap),
            "seed": int(seed),
        }  # fmt: skip
        ax = plot_moduli(data["n_beads"], {k: data[k] for k in MODULUS_STYLES}, result.fits,
                         paper=PAPER_EXPONENTS)  # fmt: skip
        save_figure(ax.figure, figure_path)
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s and %s", output_path, figure_path)
        return out
