"""The contact-swap jobs (isostatic.workflow.jobs.contact_swaps) as I/O adapters: ensemble stores
in, one response store per experiment, the swap and summary JSON and the figures out; a failure rate
above the limit is refused. The science is tested in
tests/experiments/test_contact_swap_experiments.py."""

import json
import math

import numpy as np
import pytest

from isostatic.experiments.contact_swaps import (
    ISOTROPIC_EXPERIMENTS,
    SEQUENTIAL_EXPERIMENTS,
    SwapSettings,
    sequential_swaps,
)
from isostatic.forcing import ResponseSettings
from isostatic.packs import sequential
from isostatic.packs.jammed import jammed
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.contact_swaps import (
    run_isotropic_swaps,
    run_sequential_swaps,
    summary_job,
)
from isostatic.workflow.jobs.respond import ResponseFailureError
from isostatic.workflow.stores import read_responses, write_ensemble

SWAP = SwapSettings(packs=2, forcings_per_pack=4, bins=45, neighbour_factor=1.6,
                    hyperstatic_factor=1.15, hyperstatic_neighbour_factor=1.3, stop_rate=0.02,
                    window=100, max_attempts=200, target=None)  # fmt: skip
SEQ = SweepPoint("sequential", {"dispersity": "bidisperse", "alpha": 1.4, "n_beads": 96},
                 "sequential/bidisperse_alpha1.4_N96")  # fmt: skip
ISO = SweepPoint("isotropic", {"alpha": 1.4, "n_beads": 64}, "isotropic/alpha1.4_N64")
SEQ_SETTINGS = ResponseSettings(depth=3.0, forcings=4, rule="surface")
ISO_SETTINGS = ResponseSettings(depth=3.0, forcings=4, rule="interior", floor_margin=1.0,
                                cluster=True)  # fmt: skip


@pytest.fixture(scope="module")
def ensembles(tmp_path_factory):
    root = tmp_path_factory.mktemp("swaps")
    seq = [sequential(96, math.sqrt(96), 1.4, seed=np.random.default_rng(20 + i))
           for i in range(3)]  # fmt: skip
    attrs = {"parameters": {}, "config_seed": 5}
    write_ensemble(root / "seq.zarr", seq, attrs={**attrs, "family": "sequential"})
    write_ensemble(root / "iso.zarr", [jammed(64, 1.4, seed=164)],
                   attrs={**attrs, "family": "isotropic"})  # fmt: skip
    return root, seq


@pytest.fixture(scope="module")
def outputs(ensembles):
    root, _ = ensembles
    out = root / "out"
    stores = {n: out / f"{n}.zarr" for n in SEQUENTIAL_EXPERIMENTS + ISOTROPIC_EXPERIMENTS}
    seq_json, iso_json = out / "sequential_swaps.json", out / "isotropic_swaps.json"
    run_sequential_swaps(SEQ, SWAP, SEQ_SETTINGS, root / "seq.zarr", stores, seq_json, seed=5,
                         max_failure_rate=1.0, log_path=out / "seq.log")  # fmt: skip
    run_isotropic_swaps(ISO, SEQ, SWAP, ISO_SETTINGS, root / "iso.zarr", root / "seq.zarr",
                        stores, iso_json, seed=5, max_failure_rate=1.0,
                        log_path=out / "iso.log")  # fmt: skip
    figures = {k: out / f"{k}.png" for k in ("light_cones", "noise", "fix_contact_angles",
                                             "progress")}  # fmt: skip
    rows = summary_job(stores, [seq_json, iso_json], out / "summary.json", figures, seed=5,
                       n_splits=5, log_path=out / "summary.log")  # fmt: skip
    return out, stores, rows, figures


def test_swap_jobs_write_the_experiments_records(ensembles, outputs):
    _, seq = ensembles
    out, stores, _, _ = outputs
    data = json.loads((out / "sequential_swaps.json").read_text())
    assert data["point"] == SEQ.id and SwapSettings.from_dict(data["settings"]) == SWAP
    assert [p["pack_index"] for p in data["packs"]] == [0, 1]  # the first `packs` packs
    # the job writes what the experiment computes in memory
    run = sequential_swaps(seq[:2], [0, 1], SEQ_SETTINGS, SWAP, seed=5, point_id=SEQ.id)
    assert data["experiments"] == json.loads(json.dumps(run.angles()))
    for name in SEQUENTIAL_EXPERIMENTS:
        arrays, attrs = read_responses(stores[name])
        assert attrs["experiment"] == name and attrs["source_point"] == SEQ.id
        assert attrs["point_id"] == f"contact_swaps/{name}"
        assert attrs["mean_coordination"] == run.mean_coordination(name)
        ok = np.concatenate([r.profiles[r.ok] for r in run.realisations(name)])
        np.testing.assert_array_equal(arrays["profiles"], ok)
    iso = json.loads((out / "isotropic_swaps.json").read_text())
    assert iso["target_point"] == SEQ.id and len(iso["target"]) == SWAP.bins
    assert read_responses(stores["isotropic_peaked"])[1]["source_point"] == ISO.id


def test_summary_job_writes_rows_with_units_and_figures(outputs):
    out, stores, rows, figures = outputs
    summary = json.loads((out / "summary.json").read_text())
    assert [r["experiment"] for r in summary["rows"]] == list(stores)
    # safe JSON: NaN (e.g. a noise slope with too few N_R) is written as null
    nulls = [{k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in r.items()}
             for r in rows]  # fmt: skip
    assert summary["rows"] == nulls
    for row in summary["rows"]:
        packs = np.unique(read_responses(stores[row["experiment"]])[0]["pack_index"]).size
        if row["n_realisations"] >= 2:  # one isotropic pack: its realisations are the unit
            unit = "packs" if packs >= 2 else "realisations"
            assert row["phi_error_unit"] == row["two_peak_error_unit"] == unit
    assert {s["stage"] for s in summary["swap_stages"]} == {
        "sequential_flat", "sequential_restored", "hyperstatic_peaked", "isotropic_peaked",
    }  # fmt: skip
    for path in figures.values():
        assert path.stat().st_size > 10_000
    assert "sequential_original" in (out / "summary.log").read_text()


def test_failure_rate_above_the_limit_is_refused(ensembles, tmp_path):
    root, _ = ensembles
    stores = {n: tmp_path / f"{n}.zarr" for n in SEQUENTIAL_EXPERIMENTS}
    one = SwapSettings(**{**SWAP.__dict__, "packs": 1})
    with pytest.raises(ResponseFailureError, match="max_failure_rate"):
        run_sequential_swaps(SEQ, one, SEQ_SETTINGS, root / "seq.zarr", stores,
                             tmp_path / "s.json", seed=5, max_failure_rate=-0.5)  # fmt: skip
    assert not (tmp_path / "s.json").exists()


def test_angle_figures_job_writes_figures_and_record(ensembles, outputs, tmp_path):
    from isostatic.workflow.jobs.angle_figures import angle_figures_job

    root, _ = ensembles
    _, stores, _, _ = outputs
    # any response store stands in for a lattice's: the job only reads profiles and attrs
    inputs = {"sequential": root / "seq.zarr", "isotropic": root / "iso.zarr",
              "kagome": [("kagome (stand-in)", "kagome_vertical", root / "seq.zarr",
                          stores["sequential_original"])]}  # fmt: skip
    outs = {k: tmp_path / f"{k}.png" for k in ("peaked", "bidisperse", "kagome")}
    outs["json"] = tmp_path / "angles.json"
    record = angle_figures_job(inputs, outs, seed=5, log_path=tmp_path / "a.log")
    written = json.loads(outs["json"].read_text())
    assert written["sequential"]["store"] == str(root / "seq.zarr")
    assert written["sequential"]["n_packs"] == 3 and written["isotropic"]["n_packs"] == 1
    assert "bidisperse_large" not in written  # no such input: a message panel instead
    k = written["kagome_vertical"]
    assert (
        k["n_realisations"] == read_responses(stores["sequential_original"])[0]["profiles"].shape[0]
    )
    assert k["cone_status"] == record["kagome_vertical"]["cone_status"] is not None
    for key in ("peaked", "bidisperse", "kagome"):
        assert outs[key].stat().st_size > 5_000
    assert "kagome_vertical" in (tmp_path / "a.log").read_text()
