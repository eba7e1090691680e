"""The relation job (isostatic.workflow.jobs.relation) as an I/O adapter: it reads sequential
ensemble stores, runs the relation study with eta at every lattice and sequential row, and writes
the phi-vs-<theta> and the sqrt(eta)-vs-tan(phi) JSON, tables and figures. The science is tested
in memory in tests/experiments/test_relation_study.py and test_eta_relation.py."""

import csv
import json
from pathlib import Path

import pytest

from isostatic.experiments.eta_relation import EtaSettings
from isostatic.experiments.relation_study import RelationSettings
from isostatic.experiments.relation_tables import ETA_TABLE_COLUMNS, TABLE_COLUMNS
from isostatic.forcing import ResponseSettings
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng
from isostatic.workflow.jobs.relation import relation_job
from isostatic.workflow.stores import write_ensemble

SETTINGS = RelationSettings(
    bond_angles=(30.0, 45.0, 60.0), lattice_beta=0.2, lattice_n_beads=400, lattice_packs=3,
    swap_targets=(), swap_base="seq", swap_packs=2, swap_neighbours=2.0,
    theta_reading="large_downward", n_resamples=20,
)  # fmt: skip


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    path = tmp_path_factory.mktemp("relation") / "seq.zarr"
    packs = [
        sequential(128, 12.0, 1.4, seed=derive_rng(9, "rel", p), floor="drawn",
                   placement="anywhere")
        for p in range(3)
    ]  # fmt: skip
    write_ensemble(path, packs, attrs={"family": "sequential", "parameters": {}, "config_seed": 4})
    return path


def test_job_writes_the_eta_relation_json_table_and_figure(store, tmp_path):
    names = ("json", "table", "figure", "estimators_figure", "eta_json", "eta_table",
             "eta_figure")  # fmt: skip
    suffix = {"json": ".json", "table": ".csv", "eta_json": ".json", "eta_table": ".csv"}
    outputs = {k: str(tmp_path / f"{k}{suffix.get(k, '.png')}") for k in names}
    response = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))
    relation_job({"seq": str(store)}, SETTINGS, response, outputs, seed=4, code="test",
                 log_path=tmp_path / "r.log", eta=EtaSettings())  # fmt: skip
    with open(outputs["table"], encoding="utf-8") as fh:
        assert next(csv.reader(fh)) == list(TABLE_COLUMNS)
    with open(outputs["eta_table"], encoding="utf-8") as fh:
        rows = list(csv.DictReader(fh))
    assert list(rows[0]) == list(ETA_TABLE_COLUMNS)
    assert [r["family"] for r in rows] == ["rhombic"] * 3 + ["sequential"]
    assert {r["error_unit"] for r in rows} == {"packs"}
    record = json.loads(Path(outputs["eta_json"]).read_text(encoding="utf-8"))
    assert record["error_unit"] == "packs" and record["code_version"] == "test"
    assert set(record["holds"]) == {"point", "uniform"}
    fit = record["fits"]["uniform"]
    assert fit is not None and fit["error_unit"] == "packs"
    # The lattices obey the law: the uniform-load fit is near the identity.
    assert fit["b"] == pytest.approx(1.0, abs=0.15)
    for k in ("figure", "estimators_figure", "eta_figure"):
        assert (tmp_path / f"{k}.png").stat().st_size > 10_000
    assert "eta measured at 4 rows" in (tmp_path / "r.log").read_text()


def test_job_adds_the_lattice_sweep_points_from_their_stores(store, tmp_path):
    """A lattice sweep point's row reads its ensemble and response store: its phi is the
    angle table's of that store, its eta is in the eta table, and a kagome lattice stays out of
    the phi-vs-<theta> fits (its CSV row says so)."""
    from isostatic.experiments.angle_table import angle_table_row
    from isostatic.experiments.responses import ensemble_responses
    from isostatic.packs.lattices import lattice
    from isostatic.workflow.config import SweepPoint
    from isostatic.workflow.jobs.analyse import light_cone_job
    from isostatic.workflow.stores import (
        read_packs,
        read_responses,
        response_attrs,
        write_responses,
    )

    response = ResponseSettings(forcings=6, depths=(3, 4, 5, 6, 7))
    params = {"kind": "kagome_vertical", "beta": 0.2, "n_beads": 500}
    point = SweepPoint(id="lattice/kagome_vertical_beta0.2_N500", family="lattice",
                       parameters=params)  # fmt: skip
    nets = [lattice("kagome_vertical", 500, 0.2, derive_rng(3, "kv", p)) for p in range(3)]
    attrs = {"family": "lattice", "parameters": params, "config_seed": 4, "point_id": point.id}
    ens = write_ensemble(tmp_path / "kv.zarr", nets, attrs=attrs)
    got = ensemble_responses(nets, response, 4, [((point.id,), None)])[0]
    resp = write_responses(tmp_path / "kv_r.zarr", got.results,
                           response_attrs(point, "point", response, 4, 0.5))  # fmt: skip
    names = ("json", "table", "figure", "estimators_figure", "eta_json", "eta_table",
             "eta_figure")  # fmt: skip
    suffix = {"json": ".json", "table": ".csv", "eta_json": ".json", "eta_table": ".csv"}
    outputs = {k: str(tmp_path / f"{k}{suffix.get(k, '.png')}") for k in names}
    phi = tmp_path / "kv_phi.json"
    light_cone_job(point, ens, resp, phi, tmp_path / "lc.png", tmp_path / "lc.json")
    relation_job({"seq": str(store)}, SETTINGS, response, outputs, seed=4, code="test",
                 log_path=tmp_path / "r.log", eta=EtaSettings(), lattice_response=response,
                 lattice_stores=[(point, str(ens), str(resp), str(phi))])  # fmt: skip
    with open(outputs["table"], encoding="utf-8") as fh:
        rows = {r["label"]: r for r in csv.DictReader(fh)}
    kv = rows[point.id]
    assert kv["family"] == "lattice" and kv["in_theta_fit"] == "False"
    assert kv["theta_reading"] == "lattice_window"
    packs, ids = read_packs(ens)
    arrays, attrs = read_responses(resp)
    table = angle_table_row(point, packs, arrays, attrs, seed=attrs["config_seed"], pack_ids=ids)
    assert float(kv["phi_deg"]) == table["phi_headline_deg"]
    assert float(kv["phi_error_deg"]) == table["phi_headline_err_deg"]
    record = json.loads(Path(outputs["json"]).read_text(encoding="utf-8"))
    assert all(point.id not in [r["label"] for r in (f or {"rows": []})["rows"]]
               for f in record["fits"].values())  # fmt: skip
    assert record["inputs"][point.id] == {"ensemble": str(ens), "responses": str(resp),
                                          "phi": str(phi)}  # fmt: skip
    with open(outputs["eta_table"], encoding="utf-8") as fh:
        eta = {r["label"]: r for r in csv.DictReader(fh)}
    assert eta[point.id]["family"] == "lattice" and float(eta[point.id]["eta_uniform"]) > 0
    assert "eta measured at 5 rows" in (tmp_path / "r.log").read_text()
