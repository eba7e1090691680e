"""The relation job: read the sweep's sequential ensembles, run the phi-vs-<theta> study
(:func:`isostatic.experiments.relation_study.relation_rows`), write its JSON, table and figures.

Outputs: ``json`` (every row with all estimators, and one fit per estimator: a, b with errors
from a bootstrap over packs, scaled by sqrt(chi2/dof)), ``table`` (one CSV row per ensemble),
``figure`` (phi against <theta> with the headline estimator's fit) and ``estimators_figure``
(phi of every estimator per row). With eta settings, also the null-stress law at every row
(:mod:`isostatic.experiments.eta_relation`): ``eta_json`` (per row eta from the point loads and
from the uniform top load, sqrt(eta), tan(phi) of the headline phi, z; the fits sqrt(eta) = a +
b tan(phi); where the law holds), ``eta_table`` and ``eta_figure``.
"""

from __future__ import annotations

import csv
import functools
import os
from collections.abc import Mapping
from pathlib import Path

from isostatic.experiments.contact_angle_readings import (
    ANGLE_READINGS,
    FRACTION_READINGS,
    readings_against_paper,
)
from isostatic.experiments.eta_relation import (
    ETA_METHODS,
    EtaSettings,
    EtaStudy,
    eta_study,
    law_summary,
)
from isostatic.experiments.phi_estimators import ESTIMATORS, HEADLINE_RULE, headline_phi
from isostatic.experiments.relation_study import (
    RelationSettings,
    RelationStudy,
    relation_rows,
    relation_study,
)
from isostatic.forcing import ResponseSettings
from isostatic.plotting.relation import (
    plot_no_relation,
    plot_phi_estimators,
    plot_relation,
    plot_sqrt_eta_vs_tan_phi,
)
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble
from isostatic.workflow.tasks import map_tasks

__all__ = ["ETA_TABLE_COLUMNS", "TABLE_COLUMNS", "relation_job"]

#: Columns of the relation table (data dictionary in docs/tables.md).
TABLE_COLUMNS = (
    "label", "family", "theta_deg", "theta_error_deg", "theta_reading", "phi_deg",
    "phi_error_deg", "phi_estimator", "resolved", "tail_exponent", "error_unit",
    *(f"phi_{name}_deg" for name in ESTIMATORS),
    "paper_theta_deg", "paper_theta_error_deg",
    *(f"theta_{name}{e}_deg" for name in ANGLE_READINGS for e in ("", "_error")),
    *(f"carry_{size}_{name}{e}" for name in FRACTION_READINGS for size in ("small", "large")
      for e in ("", "_error")),
)  # fmt: skip


def _readings_columns(row, paper: tuple[float, float]) -> dict:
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


#: Columns of the sqrt(eta)-against-tan(phi) table (data dictionary in docs/tables.md).
ETA_TABLE_COLUMNS = (
    "label", "family", "phi_estimator", "phi_deg", "phi_error_deg", "resolved", "tan_phi",
    "tan_phi_error",
    *(f"{q}_{m}{e}" for m in ETA_METHODS for q in ("eta", "sqrt_eta") for e in ("", "_error")),
    *(f"z_{m}" for m in ETA_METHODS), *(f"holds_{m}" for m in ETA_METHODS),
    "n_packs", "n_realisations", "n_locations", "error_unit",
)  # fmt: skip


def _write_csv(path: str, columns: tuple, records: list[dict]) -> None:
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    tmp = f"{path}.partial"
    with open(tmp, "w", newline="", encoding="utf-8") as fh:
        writer = csv.DictWriter(fh, fieldnames=columns, extrasaction="ignore")
        writer.writeheader()
        writer.writerows(records)
    os.replace(tmp, path)


def _write_eta(study: EtaStudy, outputs: Mapping[str, str], provenance: dict) -> None:
    """The null-stress law at every row: JSON, table, figure."""
    records = list(study.records)
    fits = {k: (None if f is None else f.to_dict()) for k, f in study.fits.items()}
    write_json_atomic(outputs["eta_json"], {
        "law": "sqrt(eta) = tan(phi), eta = sigma_xx / sigma_yy", "methods": {
            "point": "ratio block (mean sigma_xx / sigma_yy over the kept locations) of the "
                     "pack-pooled mean stress of the row's point loads on the symmetry lines "
                     "x = 0 and x = W/2 below the source",
            "uniform": "sigma_xx / sigma_yy of the pack-mean bulk stress under a uniform "
                       "vertical top load"},
        "phi": "the row's headline phi (" + HEADLINE_RULE + ")",
        "z": "(sqrt(eta) - tan(phi)) / sqrt(err_sqrt_eta^2 + err_tan_phi^2); the law holds "
             "where |z| < 2",
        "error_unit": "packs", "fits": fits, "fit_failures": dict(study.failures),
        "fit_rows": "rows whose headline phi is resolved", "holds": law_summary(study),
        "rows": records, **provenance,
    })  # fmt: skip
    _write_csv(outputs["eta_table"], ETA_TABLE_COLUMNS, records)
    names = sorted({r["phi_estimator"] for r in records if r["resolved"]})
    ax = plot_sqrt_eta_vs_tan_phi(
        records, study.fits, phi_estimator="headline " + (", ".join(names) or "phi")
    )
    save_figure(ax.figure, outputs["eta_figure"])


def _row_record(row, paper: Mapping[str, tuple[float, float]]) -> dict:
    name, phi, error, resolved, why = headline_phi(row.phi)
    nan = (float("nan"), float("nan"))
    return {
        "label": row.label,
        "family": row.family,
        "theta_deg": row.theta.estimate,
        "theta_error_deg": row.theta.error,
        "theta_reading": row.theta_reading,
        "phi_deg": phi,
        "phi_error_deg": error,
        "phi_estimator": name,
        "phi_estimator_reason": why,
        "resolved": resolved,
        "tail_exponent": row.phi.tail.alpha,
        "error_unit": row.theta.unit,
        "n_packs": row.phi.n_packs,
        "n_realisations": row.phi.n_realisations,
        "estimators": {
            k: {"phi_deg": e.estimate, "bootstrap_error_deg": e.error,
                "resolution_deg": row.phi.resolution[k], "status": row.phi.status[k]}
            for k, e in row.phi.estimates.items()
        },
        **_readings_columns(row, paper.get(row.label, nan)),
    }  # fmt: skip


def _write_outputs(
    study: RelationStudy, outputs: Mapping[str, str], provenance: dict, paper: Mapping
) -> None:
    records = [_row_record(r, paper) for r in study.rows]
    fits = {k: (None if f is None else f.to_dict()) for k, f in study.fits.items()}
    readings = {r.label: r.readings for r in study.rows if r.readings is not None}
    write_json_atomic(outputs["json"], {
        "headline_rule": HEADLINE_RULE, "headline_estimator": study.headline_estimator,
        "fits": fits, "fit_failures": study.failures, "rows": records,
        "theta_readings_against_paper": readings_against_paper(readings, paper),
        "theta_readings_error_unit": "packs", **provenance,
    })  # fmt: skip
    flat = [
        {**rec, **{f"phi_{k}_deg": v["phi_deg"] for k, v in rec["estimators"].items()}}
        for rec in records
    ]
    _write_csv(outputs["table"], TABLE_COLUMNS, flat)
    fit = study.fits.get(study.headline_estimator)
    used = [r for r in study.rows if r.resolved]
    flagged = [(r["theta_deg"], r["phi_deg"], r["phi_error_deg"]) for r in records
               if not r["resolved"] and r["phi_deg"] == r["phi_deg"]]  # fmt: skip
    if fit is not None:
        ax = plot_relation(fit, [r.family for r in used], flagged=flagged)
        save_figure(ax.figure, outputs["figure"])
    else:
        reason = study.failures.get(study.headline_estimator, "no resolved row")
        save_figure(plot_no_relation(reason).figure, outputs["figure"])
    save_figure(plot_phi_estimators(study.rows, ESTIMATORS).figure, outputs["estimators_figure"])


def relation_job(
    sequential_stores: Mapping[str, str],
    settings: RelationSettings,
    response: ResponseSettings,
    outputs: Mapping[str, str],
    *,
    seed: int,
    code: str,
    threads: int = 1,
    scheduler: str | None = None,
    log_path: str | os.PathLike | None = None,
    eta: EtaSettings | None = None,
    paper: Mapping[str, tuple[float, float]] | None = None,
) -> RelationStudy:
    """Read the ensembles, run the study (one task per row, mapped over ``threads`` workers or
    the ``scheduler``), write ``outputs`` (json, table, figure, estimators_figure; with ``eta``
    also eta_json, eta_table, eta_figure: the null-stress law at every row). ``paper`` maps row
    labels to the paper's ``(<theta>, error)`` for the readings' comparison."""
    with job_logger(log_path) as log:
        sequential = {label: read_ensemble(path) for label, path in sequential_stores.items()}
        log.info(
            "relation: %d sequential ensembles read; %d lattice and %d swapped rows to build",
            len(sequential),
            len(settings.bond_angles),
            len(settings.swap_targets),
        )
        mapper = functools.partial(
            map_tasks, threads=threads, scheduler=scheduler, logger=log, label="relation row"
        )
        rows = relation_rows(sequential, settings, response, seed=seed, map_fn=mapper, eta=eta)
        study = relation_study(rows)
        provenance = {"seed": seed, "code_version": code,
                      "inputs": dict(sequential_stores)}  # fmt: skip
        _write_outputs(study, outputs, provenance, paper or {})
        if eta is not None:
            measured = [(r.label, r.family, r.phi, r.eta) for r in rows if r.eta is not None]
            _write_eta(eta_study(measured), outputs, provenance)
            log.info("relation: eta measured at %d rows", len(measured))
        log.info("relation: headline estimator %s", study.headline_estimator)
    return study
