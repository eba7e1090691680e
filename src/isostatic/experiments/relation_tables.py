"""The relation study's tables and documents: the rows and the JSON records the workflow writes
(``results/tables/relation_*.csv``, ``results/fits/relation_*.json``; data dictionary in
docs/tables.md). Pure: records from the study's frozen results.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from isostatic.experiments.contact_angle_readings import (
    ANGLE_READINGS,
    FRACTION_READINGS,
    readings_against_paper,
)
from isostatic.experiments.eta_relation import ETA_METHODS, EtaStudy, law_summary
from isostatic.experiments.phi_estimators import (
    ESTIMATORS,
    HEADLINE_RULE,
    estimator_error,
    headline_phi,
)
from isostatic.experiments.relation_study import RelationRow, RelationStudy

__all__ = [
    "ETA_TABLE_COLUMNS",
    "TABLE_COLUMNS",
    "eta_document",
    "off_fit_points",
    "relation_document",
    "relation_record",
    "table_rows",
]

#: Columns of ``relation_phi_theta.csv``.
TABLE_COLUMNS = (
    "label", "family", "theta_deg", "theta_error_deg", "theta_reading", "in_theta_fit",
    "phi_deg", "phi_error_deg", "phi_estimator", "resolved", "tail_exponent", "error_unit",
    *(f"phi_{name}_deg" for name in ESTIMATORS),
    *(f"phi_{name}_resolved" for name in ESTIMATORS),
    "paper_theta_deg", "paper_theta_error_deg",
    *(f"theta_{name}{e}_deg" for name in ANGLE_READINGS for e in ("", "_error")),
    *(f"carry_{size}_{name}{e}" for name in FRACTION_READINGS for size in ("small", "large")
      for e in ("", "_error")),
)  # fmt: skip

#: Columns of ``relation_eta_phi.csv``.
ETA_TABLE_COLUMNS = (
    "label", "family", "phi_estimator", "phi_deg", "phi_error_deg", "resolved", "tan_phi",
    "tan_phi_error",
    *(f"{q}_{m}{e}" for m in ETA_METHODS for q in ("eta", "sqrt_eta") for e in ("", "_error")),
    *(f"{q}_{m}" for m in ETA_METHODS for q in ("measured", "not_measured")),
    *(f"z_{m}" for m in ETA_METHODS), *(f"holds_{m}" for m in ETA_METHODS),
    "n_packs", "n_realisations", "n_locations", "error_unit",
)  # fmt: skip


def _readings_columns(row: RelationRow, paper: tuple[float, float]) -> dict[str, Any]:
    """The paper's <theta> and every reading of <theta> and of the force-carrying fractions."""
    out = {"paper_theta_deg": paper[0], "paper_theta_error_deg": paper[1]}
    r = row.readings
    if r is None:
        return out
    for name, e in r.angles.items():
        out[f"theta_{name}_deg"], out[f"theta_{name}_error_deg"] = e.estimate, e.error
    for size, fractions in (("small", r.small_fraction), ("large", r.large_fraction)):
        for name, e in fractions.items():
            out[f"carry_{size}_{name}"], out[f"carry_{size}_{name}_error"] = e.estimate, e.error
    return out


def relation_record(row: RelationRow, paper: Mapping[str, tuple[float, float]]) -> dict:
    """One row of the relation JSON, every estimator nested (:func:`table_rows` flattens it).

    Parameters
    ----------
    row : RelationRow
    paper : mapping of row label to (theta, theta_err)
        The paper's ``<theta>`` (degrees) where it has one.
    """
    name, phi, error, resolved, why = headline_phi(row.phi)
    estimators = {}
    for k, e in row.phi.estimates.items():
        err, ok = estimator_error(row.phi, k)
        estimators[k] = {"phi_deg": e.estimate, "bootstrap_error_deg": e.error,
                         "resolution_deg": row.phi.resolution[k], "error_deg": err,
                         "resolved": ok, "status": row.phi.status[k]}  # fmt: skip
    return {
        "label": row.label, "family": row.family, "theta_deg": row.theta.estimate,
        "theta_error_deg": row.theta.error, "theta_reading": row.theta_reading,
        "in_theta_fit": row.in_theta_fit, "theta_note": row.theta_note, "phi_deg": phi,
        "phi_error_deg": error, "phi_estimator": name,
        "phi_estimator_reason": why, "resolved": resolved, "tail_exponent": row.phi.tail.alpha,
        "error_unit": row.theta.unit, "n_packs": row.phi.n_packs,
        "n_realisations": row.phi.n_realisations,
        "n_resamples": row.phi.estimates[name].n_resamples, "estimators": estimators,
        **_readings_columns(row, paper.get(row.label, (math.nan, math.nan))),
    }  # fmt: skip


def table_rows(records: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> list[dict]:
    """CSV rows of JSON records: each nested estimator's phi as ``phi_<name>_deg`` and its flag
    as ``phi_<name>_resolved``, then only ``columns`` (an absent one empty)."""
    rows = []
    for rec in records:
        flat = {}
        for k, v in rec.get("estimators", {}).items():
            flat[f"phi_{k}_deg"], flat[f"phi_{k}_resolved"] = v["phi_deg"], v["resolved"]
        rows.append({k: {**rec, **flat}.get(k, "") for k in columns})
    return rows


def off_fit_points(
    records: Sequence[Mapping[str, Any]], fitted: Sequence[str], estimator: str
) -> tuple[list[tuple[float, float, float]], list[tuple[float, float, float]]]:
    """The rows a phi-vs-``<theta>`` figure draws beside the fit of ``estimator``: ``(theta,
    phi, phi_error)`` by that estimator of the rows not in the fit (labels ``fitted``) with a
    finite phi, split into those left out as unresolved by it and those whose ``<theta>`` is
    read by another rule (``in_theta_fit`` False: the kagome lattices). For the headline fit
    (an ``estimator`` that is not one of the rows' estimators) each row's headline phi."""
    flagged, others = [], []
    for r in records:
        e = r["estimators"].get(estimator, r)  # the headline fit: the row's own phi
        phi, err = e["phi_deg"], e.get("error_deg", r["phi_error_deg"])
        if r["label"] in fitted or not math.isfinite(phi):
            continue
        (flagged if r["in_theta_fit"] else others).append((r["theta_deg"], phi, err))
    return flagged, others


def relation_document(study: RelationStudy, paper: Mapping[str, tuple[float, float]]) -> dict:
    """The relation JSON without provenance: the rule, the fits, the rows and the readings of
    ``<theta>`` against the paper's column."""
    readings = {r.label: r.readings for r in study.rows if r.readings is not None}
    return {
        "headline_rule": HEADLINE_RULE, "headline_estimator": study.headline_estimator,
        "fits": {k: (None if f is None else f.to_dict()) for k, f in study.fits.items()},
        "fit_failures": study.failures, "rows": [relation_record(r, paper) for r in study.rows],
        "theta_readings_against_paper": readings_against_paper(readings, paper),
        "theta_readings_error_unit": "packs",
        "fit_rows": "per estimator, the rows whose phi by that estimator is resolved (its own "
                    "error, bootstrap and bin resolution, <= 3 deg) and whose <theta> is read "
                    "by the common rule (in_theta_fit); fit 'headline': each row's headline "
                    "phi, over the rows whose headline is resolved",
    }  # fmt: skip


def eta_document(study: EtaStudy) -> dict:
    """The null-stress-law JSON without provenance: methods, fits, where the law holds, rows."""
    return {
        "law": "sqrt(eta) = tan(phi), eta = sigma_xx / sigma_yy", "methods": {
            "point": "ratio block (mean sigma_xx / sigma_yy over the kept locations) of the "
                     "pack-pooled mean stress of the row's point loads on the symmetry lines "
                     "x = 0 and x = W/2 below the source",
            "uniform": "sigma_xx / sigma_yy of the pack-mean bulk stress under a uniform "
                       "vertical top load"},
        "phi": "the row's headline phi (" + HEADLINE_RULE + ")",
        "z": "(sqrt(eta) - tan(phi)) / sqrt(err_sqrt_eta^2 + err_tan_phi^2); the law holds "
             "where |z| < 2",
        "error_unit": "packs",
        "fits": {k: (None if f is None else f.to_dict()) for k, f in study.fits.items()},
        "fit_failures": dict(study.failures),
        "fit_rows": "per method, the rows whose headline phi is resolved and whose eta by that "
                    "method is measured (eta_measured: positive in >= 95 % of the pack "
                    "resamples, error below the value); a sweep point's phi is the angle "
                    "table's headline, its eta from the same realisations",
        "holds": law_summary(study),
        "rows": list(study.records),
    }  # fmt: skip
