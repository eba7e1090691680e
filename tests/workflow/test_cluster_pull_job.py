"""The cluster_pull job (paper Sec. IV.B, Fig. ClusterPull): the point choice, the response
statistics read from stores, and (slow) the whole job on tiny stores. The science is tested in
memory in tests/experiments/test_cluster_pull.py."""

from __future__ import annotations

import json

import numpy as np
import pytest

from isostatic.errors import IsostaticError
from isostatic.forcing import ResponseSettings
from isostatic.mechanics.cluster_forces import cluster_cap
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.cluster_pull import nearest_point, response_statistics
from isostatic.workflow.stores import write_arrays

#: Small depth and margin so that a 63-bead pack (box ~ 7.5 d) has forcing candidates.
SETTINGS = ResponseSettings(depth=1.0, floor_margin=0.5, rule="interior", cluster=True)


def test_nearest_point():
    pts = [
        SweepPoint("sequential", {"n_beads": 512}, "sequential/a"),
        SweepPoint("isotropic", {"n_beads": 256, "alpha": 1.4}, "isotropic/b"),
        SweepPoint("isotropic", {"n_beads": 1024, "alpha": 1.4}, "isotropic/c"),
    ]
    assert nearest_point(pts, 512).id == "isotropic/b"  # 256 away from both: first wins
    assert nearest_point(pts, 700).id == "isotropic/c"
    assert nearest_point(pts[:1], 512) is None


def write_store(path, label_rows):
    """A response store with only the arrays the statistics read."""
    b, k, p, fk, fp, fs = label_rows
    arrays = {
        "cluster_beads": np.array(b, dtype=np.int64),
        "floppy_modes": np.array(k, dtype=np.int64),
        "point_projection": np.array(p, dtype=np.float64),
        "pack_index": np.arange(len(b), dtype=np.int64) // 2,
        "failures/floppy_modes": np.array(fk, dtype=np.int64),
        "failures/point_projection": np.array(fp, dtype=np.float64),
        "failures/status": np.array(fs, dtype=str),
        "failures/pack_index": np.zeros(len(fk), dtype=np.int64),
    }
    return write_arrays(path, arrays, {"point_id": "isotropic/x"}, schema="isostatic.responses")


def test_response_statistics_against_hand_counts(tmp_path):
    # 6 ok loads on packs with k = 4 (cap 3) and k = 7 (cap 5); 2 failures, one unreachable
    rows = (
        [1, 1, 2, 3, 1, 5],
        [4, 4, 4, 4, 7, 7],
        [0.0, 1e-14, 1e-3, 0.05, 2e-12, 0.2],
        [7, 7],
        [0.3, np.nan],
        ["unreachable", "no_candidate"],
    )
    path = write_store(tmp_path / "a.zarr", rows)
    stats = response_statistics({"a": path})
    s = stats["pooled"]
    assert (s["n_ok"], s["n_unreachable"], s["n_failed"], s["n_decided"]) == (6, 1, 2, 7)
    assert s["n_alone"] == 3 and s["single_bead_fraction"] == pytest.approx(3 / 7)
    assert s["beads_histogram"] == {"1": 3, "2": 1, "3": 1, "5": 1}
    assert s["by_k"]["4"] == {
        "loads": 4,
        "unreachable": 0,
        "cap": 3,
        "mean_beads": 1.75,
        "median_beads": 1.5,
        "max_beads": 3,
        "fraction_alone": 0.5,
        "fraction_at_cap": 0.25,
    }
    assert s["by_k"]["7"]["unreachable"] == 1 and s["by_k"]["7"]["fraction_at_cap"] == 0.5
    assert s["mean_cap"] == pytest.approx((4 * 3 + 2 * 5) / 6)
    assert s["fraction_below_cap"] == pytest.approx(4 / 6)
    ratio = 2 * np.array([1, 1, 2, 3, 1, 5]) / (np.array([4, 4, 4, 4, 7, 7]) + 2)
    assert s["components_over_k_plus_2"]["mean"] == pytest.approx(ratio.mean())
    assert s["projection_alone"]["q100"] == 2e-12 and s["projection_alone"]["q00"] == 0.0
    assert s["projection_cluster"]["q00"] == 1e-3 and s["projection_unreachable"]["q50"] == 0.3
    gap = s["gap"]
    # sorted log10: -17 (the zero, at the floor), -14, -11.7, -3, -1.3, -0.7, -0.52: widest
    # empty interval from 2e-12 to 1e-3
    assert gap["lower"] == pytest.approx(2e-12) and gap["upper"] == pytest.approx(1e-3)
    assert gap["decades"] == pytest.approx(np.log10(1e-3 / 2e-12))
    assert (gap["alone_below"], gap["cluster_above"], gap["unreachable_above"]) == (3, 3, 1)
    assert gap["cluster_below"] == gap["unreachable_below"] == gap["rejected_below_packs"] == 0
    assert stats["per_store"]["a"]["n_ok"] == 6
    assert stats["per_store"]["a"]["path"] == str(path)
    assert stats["per_store"]["a"]["point_id"] == "isotropic/x"


def test_response_statistics_refuses_old_stores(tmp_path):
    path = write_arrays(
        tmp_path / "old.zarr",
        {"cluster_beads": np.ones(2, np.int64)},
        {},
        schema="isostatic.responses",
    )
    with pytest.raises(IsostaticError, match="point_projection"):
        response_statistics({"old": path})


@pytest.mark.slow
def test_cluster_pull_job_end_to_end(tmp_path):
    """Build two N = 64 isotropic packs, their floor responses, then the job's JSON and PNG."""
    from isostatic.workflow.config import sweep_points, validate_config
    from isostatic.workflow.jobs.build import run_build_job
    from isostatic.workflow.jobs.cluster_pull import cluster_pull_job
    from isostatic.workflow.jobs.respond import read_responses, run_isotropic_job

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
