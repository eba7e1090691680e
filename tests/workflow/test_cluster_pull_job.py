"""The cluster_pull job (paper Sec. IV.B, Fig. ClusterPull): the response statistics of stores
equal those of the same arrays in memory, and (slow) the whole job on tiny stores. The science,
with its hand counts, is tested in memory in tests/experiments/test_cluster_pull.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

from isostatic.errors import IsostaticError
from isostatic.experiments.cluster_pull import response_statistics
from isostatic.forcing import ResponseSettings
from isostatic.mechanics.cluster_forces import cluster_cap
from isostatic.workflow.jobs.cluster_pull import read_floor_stores
from isostatic.workflow.jsonfile import json_safe
from isostatic.workflow.stores import write_arrays


def arrays_of(b, k, p, fk, fp, fs):
    """The arrays of a response store that the statistics read."""
    return {
        "cluster_beads": np.array(b, dtype=np.int64),
        "floppy_modes": np.array(k, dtype=np.int64),
        "point_projection": np.array(p, dtype=np.float64),
        "pack_index": np.arange(len(b), dtype=np.int64) // 2,
        "failures/floppy_modes": np.array(fk, dtype=np.int64),
        "failures/point_projection": np.array(fp, dtype=np.float64),
        "failures/status": np.array(fs, dtype=str),
        "failures/pack_index": np.zeros(len(fk), dtype=np.int64),
    }


def test_statistics_of_stores_equal_those_in_memory(tmp_path):
    stores, memory = {}, {}
    rows = {
        "a": ([1, 1, 2, 3, 1, 5], [4, 4, 4, 4, 7, 7], [0.0, 1e-14, 1e-3, 0.05, 2e-12, 0.2],
              [7, 7], [0.3, np.nan], ["unreachable", "no_candidate"]),
        "b": ([2, 1], [5, 5], [0.4, 3e-13], [5], [0.7], ["unreachable"]),
    }  # fmt: skip
    for label, r in rows.items():
        attrs = {"point_id": f"isotropic/{label}", "parameters": {"n_beads": 64}, "n_packs": 3}
        stores[label] = write_arrays(
            tmp_path / f"{label}.zarr", arrays_of(*r), attrs, schema="isostatic.responses"
        )
        memory[label] = (arrays_of(*r), {**attrs, "path": str(stores[label])})
    from_stores = response_statistics(read_floor_stores(stores))
    in_memory = response_statistics(memory)
    assert json.dumps(json_safe(from_stores)) == json.dumps(json_safe(in_memory))
    assert from_stores["per_store"]["a"]["path"] == str(stores["a"])
    assert from_stores["pooled"]["n_ok"] == 8


def test_response_statistics_refuses_old_stores(tmp_path):
    path = write_arrays(
        tmp_path / "old.zarr",
        {"cluster_beads": np.ones(2, np.int64)},
        {},
        schema="isostatic.responses",
    )
    with pytest.raises(IsostaticError, match="point_projection"):
        response_statistics(read_floor_stores({"old": path}))


@pytest.mark.slow
def test_cluster_pull_job_end_to_end(tmp_path):
    """Build two N = 64 isotropic packs, their floor responses, then the job's JSON and PNG."""
    from isostatic.workflow.config import sweep_points, validate_config
    from isostatic.workflow.jobs.build import run_build_job
    from isostatic.workflow.jobs.cluster_pull import cluster_pull_job
    from isostatic.workflow.jobs.respond import run_isotropic_job
    from isostatic.workflow.stores import read_responses

    config = validate_config(
        {
            "seed": 3,
            "sweep": {"isotropic": {"alpha": [1.4], "n_beads": [64]}},
            "response": {"depth": 1.0, "isotropic_floor_margin": 0.5},
        }
    )
    (point,) = sweep_points(config)
    ens = run_build_job(point, tmp_path / "e.zarr", n_packs=2, seed=3, max_failure_rate=1.0)
    settings = ResponseSettings.from_config(config, "isotropic")
    floor, _ = run_isotropic_job(
        point,
        ens,
        {"floor": tmp_path / "f.zarr", "ceiling": tmp_path / "c.zarr"},
        settings=settings,
        seed=3,
        max_failure_rate=1.0,
    )
    arrays, _ = read_responses(floor)
    assert np.all(arrays["floppy_modes"] >= 0)
    # a realisation accepted alone has a point projection at rounding level
    alone = arrays["cluster_beads"] == 1
    assert np.all(arrays["point_projection"][alone] < 1e-8)
    record = cluster_pull_job(
        point,
        ens,
        {"N64": floor},
        tmp_path / "cp.json",
        tmp_path / "cp.png",
        settings=settings,
        null_space=16,
        packs=2,
        height_step=2.0,
        require_cluster=False,
    )
    on_disk = json.loads((tmp_path / "cp.json").read_text())
    assert on_disk["drawn"]["k"] == record["drawn"]["k"]
    assert on_disk["drawn"]["cap"] == cluster_cap(record["drawn"]["k"])
    assert (tmp_path / "cp.png").stat().st_size > 10_000
    pooled = on_disk["statistics"]["pooled"]
    assert pooled["n_ok"] == arrays["cluster_beads"].size
    assert pooled["n_alone"] == int(alone.sum())
