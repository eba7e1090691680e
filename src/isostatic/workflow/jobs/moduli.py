"""Moduli jobs: effective moduli of every pack of an isotropic store
(:func:`isostatic.observables.moduli.effective_moduli`, paper Sec. V.A) written as JSON, and
the power-law fit over the sizes (:func:`isostatic.statistics.fit_power_law`, Fig.
ModulusDecay) with its figure.
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence

import numpy as np

from isostatic.observables.moduli import PAPER_EXPONENTS, ensemble_moduli
from isostatic.plotting.moduli import MODULUS_STYLES, plot_moduli
from isostatic.statistics import fit_power_law
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger

__all__ = ["nonrattler_sizes", "run_moduli_fit_job", "run_moduli_job"]


def run_moduli_job(
    store_path: str | os.PathLike,
    output_path: str | os.PathLike,
    *,
    point_id: str,
    parameters: dict,
    margin: float = 0.1,
    log_path: str | os.PathLike | None = None,
) -> dict:
    """Moduli of every pack of an isotropic ensemble store, written as one JSON file.

    The JSON holds ``point_id``, ``parameters`` (of the sweep point: ``n_beads`` requested,
    ``alpha``), ``margin`` and ``region_height`` (fractions of Ly), ``packs`` (per-pack records of
    :func:`ensemble_moduli`: K, G, nu, G_shear per unit spring constant, status, reason, ...),
    ``n_ok``, ``n_failed``, ``build_failures`` (packs the builder could not make, from the
    store's attributes) and the package version. Written atomically.
    """
    from isostatic import __version__
    from isostatic.workflow.stores import read_attrs, read_ensemble

    with job_logger(log_path) as logger:  # appended: the script logged "started" here
        start = time.perf_counter()
        networks = read_ensemble(store_path)
        attrs = read_attrs(store_path)
        logger.info("%s: %d packs from %s", point_id, len(networks), store_path)
        records = ensemble_moduli(networks, margin=margin)
        for rec in records:
            logger.info(
                "pack %d: status=%s K=%s G=%s nu=%s G_shear=%s %s",
                rec["pack"],
                rec["status"],
                rec["K"],
                rec["G"],
                rec["nu"],
                rec["G_shear"],
                rec.get("reason", ""),
            )
        n_ok = sum(r["status"] == "ok" for r in records)
        out = {
            "point_id": point_id,
            "parameters": dict(parameters),
            "margin": float(margin),
            "region_height": 0.5 - 2.0 * float(margin),
            "units": "moduli per unit spring constant k = 1 (2-D: force per length)",
            "procedure": (
                "isostatic.observables.moduli.effective_moduli "
                "(paper Sec. V.A, Eqn. IndividualModuli)"
            ),
            "packs": records,
            "n_ok": int(n_ok),
            "n_failed": len(records) - int(n_ok),
            "build_failures": attrs.get("failures", []),
            "package_version": __version__,
            "seconds": round(time.perf_counter() - start, 3),
        }
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s (%d ok, %d failed)", output_path, n_ok, len(records) - n_ok)
        return out


def _collect(point_files: Sequence[str | os.PathLike]) -> dict[str, np.ndarray]:
    sizes, kept, vals = [], [], {k: [] for k in ("K", "G", "nu", "G_shear")}
    for path in point_files:
        with open(path) as fh:
            data = json.load(fh)
        n_req = int(data["parameters"]["n_beads"])
        for rec in data["packs"]:
            if rec["status"] != "ok":
                continue
            sizes.append(n_req)
            kept.append(float(rec["n_beads"]))  # beads of the pack after rattler removal
            for k in vals:
                vals[k].append(np.nan if rec[k] is None else float(rec[k]))
    out = {k: np.array(v, dtype=np.float64) for k, v in vals.items()}
    out["n_beads"] = np.array(sizes, dtype=np.float64)
    out["n_nonrattlers"] = np.array(kept, dtype=np.float64)
    return out


def nonrattler_sizes(n_requested: np.ndarray, n_kept: np.ndarray) -> np.ndarray:
    """Each pack's size as the mean bead count after rattler removal of its requested N.

    The paper does not count rattlers in N. Packs of one requested N keep different numbers
    of beads; the fit groups packs by size, so every pack of a requested N gets that group's
    mean non-rattler count (shape (P,), float64).
    """
    n_requested = np.asarray(n_requested, dtype=np.float64)
    n_kept = np.asarray(n_kept, dtype=np.float64)
    out = np.empty_like(n_kept)
    for n in np.unique(n_requested):
        sel = n_requested == n
        out[sel] = n_kept[sel].mean()
    return out


def run_moduli_fit_job(
    point_files: Sequence[str | os.PathLike],
    output_path: str | os.PathLike,
    figure_path: str | os.PathLike,
    *,
    n_bootstrap: int = 1000,
    seed: int = 0,
    log_path: str | os.PathLike | None = None,
) -> dict:
    """Fit K, G (and G_shear) = A N^-B over the per-point moduli files; JSON and a PNG figure.

    ``fits`` use the sweep point's requested bead count as N; ``fits_nonrattler`` the mean
    number of beads kept after rattler removal per requested N (:func:`nonrattler_sizes`; the
    paper does not count rattlers). Both are reported. Only packs with ``status == "ok"``
    enter. A quantity whose fit is impossible (fewer than two sizes, a non-positive mean) gets
    ``status="failed"`` and the reason instead of A and B. The JSON also holds the paper's values
    (:data:`PAPER_EXPONENTS`)
    and the mean Poisson ratio per size.
    """
    with job_logger(log_path) as logger:  # appended: the script logged "started" here
        data = _collect(point_files)
        fits: dict[str, dict] = {}
        fits_kept: dict[str, dict] = {}
        n_kept = nonrattler_sizes(data["n_beads"], data["n_nonrattlers"])
        for key in ("K", "G", "G_shear"):
            for target, sizes in ((fits, data["n_beads"]), (fits_kept, n_kept)):
                try:
                    fit = fit_power_law(sizes, data[key], n_bootstrap=n_bootstrap, seed=seed)
                    target[key] = {"status": "ok", **fit.as_dict()}
                except ValueError as exc:
                    target[key] = {"status": "failed", "reason": str(exc)}
            logger.info("%s: %s; against N without rattlers: %s", key, fits[key], fits_kept[key])
        sizes = np.unique(data["n_beads"])
        nu = []
        for s in sizes:
            v = data["nu"][(data["n_beads"] == s) & np.isfinite(data["nu"])]
            nu.append(
                {
                    "n_beads": int(s),
                    "count": int(v.size),
                    "mean": float(v.mean()) if v.size else None,
                    "sem": float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None,
                }
            )
        out = {
            "model": "value = A * N**-B, least squares on log(mean) vs log(N)",
            "fits": fits,
            "n_definition": "fits: N = requested beads; fits_nonrattler: N = mean beads kept "
            "after rattler removal per requested N (the paper's N)",
            "fits_nonrattler": fits_kept,
            "mean_nonrattlers": {
                str(int(s)): float(n_kept[data["n_beads"] == s][0])
                for s in np.unique(data["n_beads"])
            },
            "poisson_ratio": nu,
            "paper": PAPER_EXPONENTS,
            "inputs": [str(p) for p in point_files],
            "n_bootstrap": int(n_bootstrap),
            "seed": int(seed),
        }

        ax = plot_moduli(
            data["n_beads"], {k: data[k] for k in MODULUS_STYLES}, fits, paper=PAPER_EXPONENTS
        )
        save_figure(ax.figure, figure_path)
        write_json_atomic(output_path, out, indent=1, allow_nan=False)
        logger.info("wrote %s and %s", output_path, figure_path)
        return out
