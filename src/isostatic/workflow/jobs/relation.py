"""The relation job: read the sweep points' ensembles, response stores and phi estimates, run
the phi-vs-<theta> study (:func:`isostatic.experiments.relation_study.relation_rows`), write
its JSON, table and figures.

Outputs: ``json`` (every row with all estimators, and one fit per estimator: a, b with errors
from a bootstrap over packs, scaled by sqrt(chi2/dof)), ``table`` (one CSV row per ensemble),
``figure`` (each row's headline phi against <theta>, with its fit) and ``estimators_figure``
(phi of every estimator per row). With eta settings, also the null-stress law at every row
(:mod:`isostatic.experiments.eta_relation`): ``eta_json``, ``eta_table`` and ``eta_figure``.
The records are :mod:`isostatic.experiments.relation_tables`.
"""

from __future__ import annotations

import functools
import os
from collections.abc import Mapping, Sequence

from isostatic.experiments import relation_tables as tables
from isostatic.experiments.angle_table import point_type
from isostatic.experiments.eta_relation import EtaSettings, EtaStudy, eta_study
from isostatic.experiments.phi_estimators import ESTIMATORS
from isostatic.experiments.relation_study import (
    RelationSettings,
    RelationStudy,
    relation_rows,
    relation_study,
)
from isostatic.forcing import ResponseSettings
from isostatic.plotting.relation import plot_eta_study, plot_phi_estimators, plot_relation_study
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.figures import save_figure
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.jsonfile import write_csv_atomic, write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.phi_file import read_phi_estimates
from isostatic.workflow.stores import read_ensemble, read_packs, read_responses
from isostatic.workflow.tasks import map_tasks

__all__ = ["relation_job"]


def _write_eta(study: EtaStudy, outputs: Mapping[str, str], provenance: dict) -> None:
    """The null-stress law at every row: JSON, table, figure."""
    document = tables.eta_document(study)
    write_json_atomic(outputs["eta_json"], {**document, **provenance})
    columns = tables.ETA_TABLE_COLUMNS
    write_csv_atomic(outputs["eta_table"], tables.table_rows(document["rows"], columns), columns)
    ax = plot_eta_study(document["rows"], study.fits)
    save_figure(ax.figure, outputs["eta_figure"])


def _write_outputs(
    study: RelationStudy, outputs: Mapping[str, str], provenance: dict, paper: Mapping
) -> None:
    document = tables.relation_document(study, paper)
    records = document["rows"]
    write_json_atomic(outputs["json"], {**document, **provenance})
    columns = tables.TABLE_COLUMNS
    write_csv_atomic(outputs["table"], tables.table_rows(records, columns), columns)
    save_figure(plot_relation_study(study, records).figure, outputs["figure"])
    save_figure(plot_phi_estimators(study.rows, ESTIMATORS).figure, outputs["estimators_figure"])


def _stored_points(
    stores: Sequence[tuple[SweepPoint, str, str, str]], response: ResponseSettings | None
) -> dict[str, dict]:
    """The specs of sweep points read from their stores and phi-estimates files (``lattices``,
    ``stored``)."""
    out = {}
    for point, ensemble, responses, phi in stores:
        networks, pack_ids = read_packs(ensemble, point_expectation(point))
        arrays, attrs = read_responses(responses)
        est = read_phi_estimates(phi, point, responses, attrs["config_seed"])
        out[point.id] = {"kind": point_type(point), "networks": networks,
                         "pack_ids": [int(p) for p in pack_ids], "arrays": arrays,
                         "attrs": attrs, "response": response, "phi": est}  # fmt: skip
    return out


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
    lattice_stores: Sequence[tuple[SweepPoint, str, str, str]] = (),
    lattice_response: ResponseSettings | None = None,
    sequential_responses: Sequence[tuple[SweepPoint, str, str, str]] = (),
) -> RelationStudy:
    """Read the ensembles, run the study (one task per row over ``threads`` workers or the
    ``scheduler``), write ``outputs`` (json, table, figure, estimators_figure; with ``eta`` also
    eta_json, eta_table, eta_figure). ``paper``: row label to the paper's ``(<theta>, error)``.
    ``lattice_stores``: ``(point, ensemble store, response store, phi-estimates file)`` of each
    lattice sweep point whose row is added
    (:func:`~isostatic.experiments.relation_study.sweep_point_row`), its response store made
    with ``lattice_response``; ``sequential_responses`` the same for the sequential points whose
    phi comes from their response store (made with ``response``)."""
    with job_logger(log_path) as log:
        lattices = _stored_points(lattice_stores, lattice_response)
        stored = _stored_points(sequential_responses, response)  # their packs are read once
        sequential = {label: stored[label]["networks"] if label in stored else read_ensemble(path)
                      for label, path in sequential_stores.items()}  # fmt: skip
        log.info("relation: %d sequential and %d lattice sweep points read; %d rhombic and %d "
                 "swapped rows to build", len(sequential), len(lattices),
                 len(settings.bond_angles), len(settings.swap_targets))  # fmt: skip
        mapper = functools.partial(
            map_tasks, threads=threads, scheduler=scheduler, logger=log, label="relation row"
        )
        rows = relation_rows(
            sequential, settings, response, seed=seed, map_fn=mapper, eta=eta, lattices=lattices,
            stored=stored,
        )
        study = relation_study(rows)
        stored_inputs = {p.id: {"ensemble": str(e), "responses": str(r), "phi": str(f)}
                         for p, e, r, f in (*lattice_stores, *sequential_responses)}  # fmt: skip
        provenance = {"seed": seed, "code_version": code,
                      "inputs": {**sequential_stores, **stored_inputs},
                      "depth": response.depth, "depths": list(response.depths),
                      "bin_width": response.bin_width}  # fmt: skip
        _write_outputs(study, outputs, provenance, paper or {})
        if eta is not None:
            measured = [(r.label, r.family, r.phi, r.eta) for r in rows if r.eta is not None]
            _write_eta(eta_study(measured), outputs, provenance)
            log.info("relation: eta measured at %d rows", len(measured))
        log.info("relation: headline estimator %s", study.headline_estimator)
    return study
