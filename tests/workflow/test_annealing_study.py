"""The annealed_floors job (isostatic.workflow.jobs.annealing) as an I/O adapter: it reads ensemble
stores, skips packs that are not isostatic, and writes the experiment's record, the figures and the
log. The science is tested in memory in tests/experiments/test_annealing_experiment.py."""

import json

import pytest

from isostatic.experiments.annealing import (
    AnnealingStudy,
    AnnealRun,
    PackChoice,
    annealing_study,
    start_heights,
)
from isostatic.forcing import ResponseSettings
from isostatic.packs.jammed import jammed
from isostatic.workflow.jobs.annealing import run_annealing_job
from isostatic.workflow.stores import write_ensemble

HEIGHTS = (0.0, 0.5)


@pytest.fixture(scope="module")
def packs():
    out = []
    for s in range(2):
        net = jammed(64, 1.4, seed=740 + s)
        assert net.info["status"] == "isostatic"
        out.append(net)
    return out


def test_job_names_are_the_experiments():
    import isostatic.experiments.annealing as exp

    assert (AnnealingStudy, AnnealRun, PackChoice) == (
        exp.AnnealingStudy, exp.AnnealRun, exp.PackChoice,
    )  # fmt: skip
    assert start_heights is exp.start_heights


def test_job_reads_stores_writes_record_figures_and_log(packs, tmp_path):
    import dataclasses

    store = tmp_path / "iso.zarr"
    broken = dataclasses.replace(packs[1], info={**packs[1].info, "status": "hyperstatic"})
    write_ensemble(store, [packs[0], broken, packs[1]],
                   attrs={"family": "isotropic", "parameters": {}, "config_seed": 7})  # fmt: skip
    settings = ResponseSettings(depth=2.0, forcings=4, rule="interior", floor_margin=0.5,
                                cluster=True)  # fmt: skip
    out, fig, resp, log = (tmp_path / n for n in ("a.json", "a.png", "r.png", "a.log"))
    study = run_annealing_job(
        [store], out, fig, seed=7, steps=40, heights=HEIGHTS, n_reference=1, max_packs=5,
        log_path=log, responses=settings, response_splits=5, response_figure_path=resp,
    )  # fmt: skip
    record = json.loads(out.read_text())
    assert record["skipped_packs_not_isostatic"] == {"64": 1}
    assert record["inputs"] == [str(store)]
    assert record["seconds"] > 0
    assert len(record["runs"]) == 2 * len(HEIGHTS) == len(study.runs)
    # the job adds I/O facts only: the rest is the experiment's own record, run in memory
    again = annealing_study({64: [packs[0], packs[1]]}, seed=7, steps=40, heights=HEIGHTS,
                            n_reference=1, responses=settings, response_splits=5)  # fmt: skip
    assert [r["energies"] for r in record["runs"]] == [r.energies.tolist() for r in again.runs]
    assert record["choices"] == json.loads(json.dumps([c.to_dict() for c in again.choices]))
    assert fig.stat().st_size > 10_000 and resp.stat().st_size > 10_000
    text = log.read_text()
    assert "annealed floors: sizes [64], 4 runs" in text and "N=64:" in text
