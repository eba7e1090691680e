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
from isostatic.forcing import ResponseSettings
from isostatic.packs.sequential import sequential
from isostatic.seeding import derive_rng
from isostatic.experiments.relation_tables import ETA_TABLE_COLUMNS, TABLE_COLUMNS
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
