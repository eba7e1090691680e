"""Speed/accuracy charts 2 (ensemble size, job I/O; the study itself is tested in memory in
tests/experiments/test_ensemble_size.py) and 3 (pack building) record honest numbers."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from isostatic.experiments.ensemble_size import point_costs
from isostatic.experiments.pack_building import (
    build_settings,
    settings_for_size,
    summarise_pack_building,
)
from isostatic.packs.jammed import default_tolerances as jammed_default_tolerances
from isostatic.packs.sequential import sequential
from isostatic.workflow.jobs.ensemble_size import ensemble_size_job, read_benchmark
from isostatic.workflow.jobs.pack_building import pack_building_job, pack_building_study
from isostatic.workflow.stores import RESPONSE_SCHEMA, write_arrays, write_ensemble
from synthetic_profiles import DEPTH, synthetic_profiles


def test_costs_from_per_pack_times_else_benchmarks(tmp_path):
    tsv = tmp_path / "b.tsv"
    tsv.write_text("s\th:m:s\tmax_rss\tcpu_time\n3.0\t0:00:03\t10.0\t4.0\n")
    bench = read_benchmark(tsv)
    assert bench["s"] == 3.0 and bench["cpu_time"] == 4.0
    assert read_benchmark(tmp_path / "missing.tsv") is None
    scal = {"pack_index": np.array([0, 1]), "build_time_s": np.array([0.1, 0.3])}
    packs, per_real, src = point_costs(scal, 40, {"cpu_time": 9.0}, bench)
    assert packs == {0: 0.1, 1: 0.3} and per_real == pytest.approx(0.1) and "per-pack" in src
    no_times = {"pack_index": np.array([0, 1])}
    packs, per_real, src = point_costs(no_times, 40, {"cpu_time": 9.0}, None)
    assert packs == {0: 4.5, 1: 4.5} and math.isnan(per_real) and "unknown" in src


def test_ensemble_size_job_on_tiny_stores(tmp_path):
    prof, x, packs = synthetic_profiles(6, 4, row_noise=0.3, pack_shift=0.1, seed=8)
    resp = tmp_path / "resp.zarr"
    write_arrays(
        resp,
        {"profiles": prof, "bin_centres": x, "pack_index": packs},
        {"depth": DEPTH, "point_id": "sequential/tiny", "family": "sequential",
         "n_attempted": prof.shape[0]},
        schema=RESPONSE_SCHEMA,
    )  # fmt: skip
    nets = [sequential(30, 8.0, 1.4, seed=k) for k in range(6)]
    ens = tmp_path / "ens.zarr"
    write_ensemble(
        ens, nets, attrs={"family": "sequential", "parameters": {}, "config_seed": 1},
        scalars={"pack_index": np.arange(6), "build_time_s": np.full(6, 0.2)},
    )  # fmt: skip
    bench = tmp_path / "respond.tsv"
    bench.write_text("s\tcpu_time\n1.0\t2.4\n")
    point = {"id": "sequential/tiny", "kind": "bidisperse", "response": str(resp),
             "ensemble": str(ens), "build_benchmark": str(tmp_path / "none.tsv"),
             "respond_benchmark": str(bench)}  # fmt: skip
    png, js = tmp_path / "es.png", tmp_path / "es.json"
    ensemble_size_job([point], 11, png, js, n_draws=2, n_bootstrap=10)
    data = json.loads(js.read_text())  # strict JSON: NaN written as null
    (rec,) = data["points"]
    assert rec["n_packs"] == 6 and rec["n_realisations"] == 24
    assert rec["cost_per_pack"] == pytest.approx(0.2)
    assert rec["cost_per_realisation"] == pytest.approx(0.1)
    assert rec["subsets"][-1]["cost"] == pytest.approx(6 * 0.2 + 24 * 0.1)
    assert data["error_unit"] == "packs" and rec["phi_error_unit"] == "packs"
    assert png.stat().st_size > 20_000


def test_pack_building_records_outcomes_of_each_setting(tmp_path):
    settings = build_settings(force_tols=(1e-8,), dphi_mins=(1e-4,))
    assert [s[0] for s in settings] == ["reference", "force_tol", "dphi_min"]
    records = pack_building_study(5, sizes=(32,), n_packs=2, settings=settings)
    assert len(records) == 6
    for r in records:
        assert r.status in ("isostatic", "gave_up", "error")
        assert (r.status == "isostatic") == (r.reason == "")
        if r.status == "isostatic":
            assert r.excess == 0 and 0.75 < r.phi < 0.9 and r.build_time > 0
    summaries = summarise_pack_building(records)
    assert len(summaries) == 3
    for s in summaries:
        assert 0.0 <= s.success_fraction <= 1.0
        assert s.success_fraction == s.n_isostatic / s.n_packs
        assert sum(s.statuses.values()) == s.n_packs == 2
    ref = summaries[0]
    assert ref.scan == "reference" and ref.force_tol == 1e-13 and ref.dphi_min == 1e-12
    if ref.n_isostatic:
        assert ref.phi_paired_deviation == 0.0
    # A step floor of 1e-4 keeps the contact-count bisection from landing (measured: every pack
    # at N = 32, 64 and 128 gave up, on the step floor or the minimisation budget); the failure
    # is recorded with its reason.
    coarse = [r for r in records if r.scan == "dphi_min"]
    assert all(r.status == "gave_up" and r.reason for r in coarse)
    assert all(("dphi_min" in r.reason) or ("max_minimisations" in r.reason) for r in coarse)
    # Same seeds, same settings: the same pack.
    again = pack_building_study(5, sizes=(32,), n_packs=1, settings=settings[:1])
    assert again[0].phi == records[0].phi and again[0].excess == records[0].excess
    with pytest.raises(ValueError, match="n_packs"):
        pack_building_study(5, sizes=(32,), n_packs=0)
    with pytest.raises(ValueError, match="force_tol"):
        build_settings(force_tols=(-1.0,))


def test_pack_building_reference_is_jammeds_default_at_every_size():
    # jammed's force_tol is 1e-13 up to N = 1,024 and 1e-13 * 1024 / N above: the reference row
    # (and the dphi_min scan) must use the builder's own default at each size, and a force_tol
    # scan value equal to it is the reference, not a second row.
    settings = build_settings(force_tols=(1e-10, 1e-13), dphi_mins=(1e-6,))
    small = settings_for_size(settings, 64, 1.4)
    assert small == [("reference", 1e-13, 1e-12), ("force_tol", 1e-10, 1e-12),
                     ("dphi_min", 1e-13, 1e-6)]  # fmt: skip
    large = settings_for_size(settings, 4096, 1.4)
    assert large == [("reference", 2.5e-14, 1e-12), ("force_tol", 1e-10, 1e-12),
                     ("force_tol", 1e-13, 1e-12), ("dphi_min", 2.5e-14, 1e-6)]  # fmt: skip
    assert large[0][1] == jammed_default_tolerances(4096, 1.4)["force_tol"]


def test_pack_building_job_writes_chart_and_json(tmp_path):
    png, js = tmp_path / "pb.png", tmp_path / "pb.json"
    pack_building_job(3, png, js, sizes=(32,), n_packs=2, force_tols=(1e-10,), dphi_mins=(1e-8,))
    data = json.loads(js.read_text())
    assert len(data["records"]) == 6 and len(data["summaries"]) == 3
    assert all(0 <= s["success_fraction"] <= 1 for s in data["summaries"])
    assert png.stat().st_size > 20_000


