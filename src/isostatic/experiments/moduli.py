"""Effective moduli of an isotropic ensemble (paper Sec. V.A) and their power-law decay with the
pack size (Fig. ModulusDecay), in memory.

:func:`pack_moduli` runs :func:`~isostatic.observables.moduli.ensemble_moduli` on every pack;
:func:`fit_moduli` fits ``K, G, G_shear = A N^-B`` over the per-pack records of several sizes
with :func:`~isostatic.statistics.fit_power_law` (bootstrap over packs within each size), once
against the requested N and once against the mean number of beads kept after rattler removal
(:func:`nonrattler_sizes`, the paper's N), and summarises the Poisson ratio per size. Moduli per
unit spring constant k = 1 (2-D: force per length).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.network import ContactNetwork
from isostatic.observables.moduli import ensemble_moduli
from isostatic.statistics import fit_power_law

__all__ = [
    "FIT_QUANTITIES",
    "ModuliFits",
    "PackModuli",
    "collect_moduli",
    "fit_moduli",
    "nonrattler_sizes",
    "pack_moduli",
]

#: Moduli fitted against N, in order.
FIT_QUANTITIES = ("K", "G", "G_shear")


@dataclasses.dataclass(frozen=True)
class PackModuli:
    """Per-pack moduli records of one ensemble (:func:`ensemble_moduli`: ``pack``, ``status``,
    ``reason``, ``K``, ``G``, ``nu``, ``G_shear``, ``n_beads``, ...) and the counts."""

    records: tuple[dict, ...]
    n_ok: int
    n_failed: int


def pack_moduli(networks: Sequence[ContactNetwork], *, margin: float) -> PackModuli:
    """Moduli of every pack (``margin``: fraction of Ly left out at the top and bottom)."""
    records = tuple(ensemble_moduli(networks, margin=margin))
    n_ok = sum(r["status"] == "ok" for r in records)
    return PackModuli(records=records, n_ok=int(n_ok), n_failed=len(records) - int(n_ok))


def collect_moduli(points: Sequence[Mapping[str, Any]]) -> dict[str, np.ndarray]:
    """Arrays over the ``ok`` packs of several per-point moduli records.

    Parameters
    ----------
    points : sequence of mapping
        Each with ``parameters["n_beads"]`` (requested N) and ``packs`` (per-pack records, as
        written by the moduli job).

    Returns
    -------
    dict of ndarray, shape (P,), float64
        ``K``, ``G``, ``nu``, ``G_shear`` (NaN for a missing value), ``n_beads`` (requested)
        and ``n_nonrattlers`` (beads kept after rattler removal).
    """
    sizes, kept, vals = [], [], {k: [] for k in ("K", "G", "nu", "G_shear")}
    for data in points:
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


@dataclasses.dataclass(frozen=True)
class ModuliFits:
    """Power-law fits of the moduli over the sizes.

    Attributes
    ----------
    fits, fits_nonrattler : dict
        Per quantity of :data:`FIT_QUANTITIES`: ``{"status": "ok", "error_unit": "packs",
        **PowerLawFit.as_dict()}`` or ``{"status": "failed", "reason": ...}``; against the
        requested N and against the mean non-rattler count.
    mean_nonrattlers : dict
        Requested N (as a string) -> mean beads kept.
    poisson_ratio : list of dict
        Per requested N: ``n_beads``, ``count``, ``mean``, ``sem`` (standard error over packs;
        None for fewer than 2).
    """

    fits: dict
    fits_nonrattler: dict
    mean_nonrattlers: dict
    poisson_ratio: list


def _fit(sizes: np.ndarray, values: np.ndarray, n_bootstrap: int, seed: int) -> dict:
    try:
        # At least two surviving packs per size: one pack has no spread, and an exponent with
        # an error of 0 would be published otherwise.
        fit = fit_power_law(sizes, values, n_bootstrap=n_bootstrap, seed=seed, min_packs=2)
    except ValueError as exc:  # fewer than two sizes or packs, a non-positive mean: reported
        return {"status": "failed", "reason": str(exc)}
    return {"status": "ok", "error_unit": "packs", **fit.as_dict()}


def _poisson_by_size(n_beads: np.ndarray, nu: np.ndarray) -> list[dict]:
    out = []
    for s in np.unique(n_beads):
        v = nu[(n_beads == s) & np.isfinite(nu)]
        out.append(
            {
                "n_beads": int(s),
                "count": int(v.size),
                "mean": float(v.mean()) if v.size else None,
                "sem": float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None,
            }
        )
    return out


def fit_moduli(data: Mapping[str, np.ndarray], *, n_bootstrap: int, seed: int) -> ModuliFits:
    """Fit K, G and G_shear = A N^-B over the arrays of :func:`collect_moduli`."""
    n_kept = nonrattler_sizes(data["n_beads"], data["n_nonrattlers"])
    fits = {k: _fit(data["n_beads"], data[k], n_bootstrap, seed) for k in FIT_QUANTITIES}
    kept = {k: _fit(n_kept, data[k], n_bootstrap, seed) for k in FIT_QUANTITIES}
    return ModuliFits(
        fits=fits,
        fits_nonrattler=kept,
        mean_nonrattlers={
            str(int(s)): float(n_kept[data["n_beads"] == s][0]) for s in np.unique(data["n_beads"])
        },
        poisson_ratio=_poisson_by_size(data["n_beads"], data["nu"]),
    )
