"""Ensemble runner: seeds, failure bookkeeping, the Snakemake job body, worker-count invariance."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import cloudpickle
import numpy as np
import pytest
from scipy.spatial import Delaunay

from isostatic.errors import ConvergenceError
from isostatic.experiments.ensemble import (
    BUILDERS,
    EnsembleFailureError,
    build_pack,
    builder_for,
)
from isostatic.experiments.ensemble import pack_seed_sequence as _pack_seed_sequence
from isostatic.network import ContactNetwork
from isostatic.seeding import as_generator, derive_seed_sequence
from isostatic.workflow.config import SweepPoint, point_by_id, validate_config
from isostatic.workflow.jobs.build import build_ensemble, run_build_job
from isostatic.workflow.stores import is_complete, read_attrs, read_ensemble, read_scalars


def pack_seed_sequence(seed, point, k):
    """The SeedSequence of pack ``k`` of ``point`` (its family and parameters)."""
    return _pack_seed_sequence(seed, point.family, point.parameters, k)


# Dask workers are separate processes: send this module's toy builders by value.
cloudpickle.register_pickle_by_value(sys.modules[__name__])

POINT = SweepPoint("toy", {"n_beads": 12, "fail_p": 0.0}, "toy/N12")


def toy_builder(parameters, seed) -> ContactNetwork:
    """Random points with Delaunay contacts; fails (raises or flags) with probability fail_p."""
    rng = as_generator(seed)
    n = int(parameters["n_beads"])
    u = rng.random()
    if u < parameters["fail_p"] / 2:
        raise ConvergenceError(f"toy builder gave up (u={u:.3f})")
    pts = rng.uniform(0.0, 5.0, size=(n, 2))
    edges = set()
    for s in Delaunay(pts).simplices:
        for a in range(3):
            edges.add(tuple(sorted((int(s[a]), int(s[(a + 1) % 3])))))
    radii = rng.uniform(0.4, 0.6, n)
    radii /= 2 * radii.mean()
    status = "gave_up" if u < parameters["fail_p"] else "isostatic"
    return ContactNetwork(
        positions=pts,
        radii=radii,
        contacts=np.array(sorted(edges)),
        info={"status": status, "reason": "toy: not isostatic" if status != "isostatic" else "",
              "phi": float(rng.uniform(0.8, 0.85)), "build_time_s": float(rng.random())},
    )  # fmt: skip


def test_family_builders_are_registered():
    assert set(BUILDERS) == {"sequential", "lattice", "isotropic"}
    with pytest.raises(ValueError, match="family = 'toy'"):
        builder_for("toy")


def test_pack_seeds_come_from_the_identity():
    ss = pack_seed_sequence(2012, POINT, 3)
    expected = derive_seed_sequence(2012, "toy", dict(POINT.parameters), 3)
    assert ss.entropy == expected.entropy
    assert pack_seed_sequence(2012, POINT, 4).entropy != ss.entropy
    outcome = build_pack(toy_builder, "toy", dict(POINT.parameters), 2012, 3)
    assert outcome.ok and outcome.entropy == tuple(expected.entropy)
    ref = toy_builder(dict(POINT.parameters), expected)
    assert outcome.network.positions.tobytes() == ref.positions.tobytes()


def test_serial_build_is_reproducible_and_in_pack_order(tmp_path):
    log = tmp_path / "build.log"
    a = build_ensemble(POINT, 6, 7, builder=toy_builder, log=log)
    b = build_ensemble(POINT, 6, 7, builder=toy_builder, progress=False)
    assert [o.pack_index for o in a.outcomes] == list(range(6))
    assert len(a.networks) == 6 and a.failure_rate == 0.0
    for x, y in zip(a.networks, b.networks, strict=True):
        assert x.positions.tobytes() == y.positions.tobytes()
    # distinct packs get distinct draws
    assert len({n.positions.tobytes() for n in a.networks}) == 6
    lines = log.read_text().splitlines()
    assert sum("pack" in line and "done" in line for line in lines) == 6
    assert "6/6 packs ok" in lines[-1]
    c = build_ensemble(POINT, 6, 8, builder=toy_builder, progress=False)
    assert c.networks[0].positions.tobytes() != a.networks[0].positions.tobytes()


def test_failures_are_recorded_not_fatal(tmp_path):
    point = SweepPoint("toy", {"n_beads": 10, "fail_p": 0.5}, "toy/fail")
    result = build_ensemble(point, 20, 1, builder=toy_builder, log=tmp_path / "x.log")
    failures = result.failures
    assert 0 < len(failures) < 20
    assert {f.status for f in failures} <= {"error", "gave_up"}
    assert any(
        f.status == "error" and "ConvergenceError: toy builder gave up" in f.reason
        for f in failures
    )
    assert any(f.status == "gave_up" and f.reason == "toy: not isostatic" for f in failures)
    assert result.failure_rate == pytest.approx(len(failures) / 20)
    kept = [o.pack_index for o in result.outcomes if o.ok]
    assert kept == sorted(kept) and len(result.networks) == 20 - len(failures)
    assert result.scalars()["pack_index"].tolist() == kept
    assert "FAILED" in (tmp_path / "x.log").read_text()
    with pytest.raises(EnsembleFailureError, match=r"toy/fail: \d+ of 20 packs failed"):
        build_ensemble(point, 20, 1, builder=toy_builder, max_failure_rate=0.1, progress=False)


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [({"n_packs": 0}, "n_packs"), ({"seed": -1}, "seed"), ({"threads": 0}, "threads")],
)
def test_bad_arguments_rejected(kwargs, name):
    args = {"n_packs": 2, "seed": 1, **kwargs}
    with pytest.raises(ValueError, match=name):
        build_ensemble(POINT, args.pop("n_packs"), args.pop("seed"), builder=toy_builder, **args)


def job_config(packs: int = 5, fail_rate: float = 0.5) -> dict:
    return validate_config(
        {
            "seed": 99,
            "sweep": {"isotropic": {"alpha": [1.4], "n_beads": [16]}},
            "ensemble": {"packs": {"isotropic": packs}, "max_failure_rate": fail_rate},
        }
    )


def _run_build(point_id, config, out, threads, log, *, builder):
    """run_build_job with the values the Snakefile passes as params, taken from a config."""
    config = validate_config(config)
    point = point_by_id(config, point_id)
    return run_build_job(
        point, out, n_packs=config["ensemble"]["packs"][point.family], seed=config["seed"],
        max_failure_rate=config["ensemble"]["max_failure_rate"], threads=threads, log_path=log,
        scheduler=config["dask"]["scheduler"], builder=builder,
    )  # fmt: skip


def toy_job_builder(parameters, seed):
    return toy_builder({"n_beads": parameters["n_beads"], "fail_p": 0.0}, seed)


def test_run_build_job_writes_and_then_skips(tmp_path):
    config = job_config()
    out = tmp_path / "results" / "ensembles" / "isotropic" / "alpha1.4_N16.zarr"
    log = tmp_path / "logs" / "build.log"
    _run_build("isotropic/alpha1.4_N16", config, out, 1, log, builder=toy_job_builder)
    assert is_complete(out)
    attrs = read_attrs(out)
    assert attrs["family"] == "isotropic" and attrs["point_id"] == "isotropic/alpha1.4_N16"
    assert attrs["parameters"] == {"alpha": 1.4, "n_beads": 16}
    assert attrs["config_seed"] == 99 and attrs["n_requested"] == 5
    assert attrs["n_failed"] == 0 and attrs["failure_rate"] == 0.0 and attrs["failures"] == []
    doc = (Path(__file__).resolve().parents[2] / "docs" / "store_schema.md").read_text()
    assert not [key for key in attrs if f"`{key}`" not in doc], "undocumented attributes"
    nets = read_ensemble(out)
    point = point_by_id(config, "isotropic/alpha1.4_N16")
    for k, net in enumerate(nets):
        ref = toy_job_builder(point.parameters, pack_seed_sequence(99, point, k))
        assert net.positions.tobytes() == ref.positions.tobytes()
    scalars = read_scalars(out)
    assert scalars["pack_index"].tolist() == list(range(5))
    for k in range(5):
        words = [int(w) for w in scalars["seed_entropy"][k]]
        assert words == list(pack_seed_sequence(99, point, k).entropy)
    stamp = (out / "positions" / "zarr.json").stat().st_mtime_ns
    _run_build("isotropic/alpha1.4_N16", config, out, 1, log, builder=toy_job_builder)
    assert (out / "positions" / "zarr.json").stat().st_mtime_ns == stamp
    assert "skipping" in log.read_text().splitlines()[-1]
    # other settings: rebuilt, not skipped
    _run_build("isotropic/alpha1.4_N16", job_config(packs=3), out, 1, log, builder=toy_job_builder)
    assert read_attrs(out)["n_requested"] == 3 and len(read_ensemble(out)) == 3


def test_run_build_job_replaces_an_incomplete_directory(tmp_path):
    out = tmp_path / "p.zarr"
    out.mkdir()
    (out / "junk").write_text("left by a crashed tool")
    _run_build("isotropic/alpha1.4_N16", job_config(), out, 1, None, builder=toy_job_builder)
    assert is_complete(out) and not (out / "junk").exists()


def failing_job_builder(parameters, seed):
    return toy_builder({"n_beads": parameters["n_beads"], "fail_p": 2.0}, seed)


def test_run_build_job_over_failure_threshold_writes_nothing(tmp_path):
    out = tmp_path / "p.zarr"
    log = tmp_path / "b.log"
    with pytest.raises(EnsembleFailureError, match=r"max_failure_rate 0\.5"):
        _run_build("isotropic/alpha1.4_N16", job_config(), out, 1, log, builder=failing_job_builder)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["b.log"]
    assert "ERROR" in log.read_text()


def _array_bytes(path: Path) -> dict[str, bytes]:
    out = {}
    for p in sorted(path.rglob("*")):
        name = p.relative_to(path).as_posix()
        if p.is_file() and name != "zarr.json" and not name.startswith("timings/"):
            out[name] = p.read_bytes()
    return out


def test_one_and_two_workers_give_identical_bytes(tmp_path):
    """A real two-process LocalCluster against the serial path (a few seconds)."""
    config = job_config(packs=6)
    serial, parallel = tmp_path / "serial.zarr", tmp_path / "parallel.zarr"
    _run_build(
        "isotropic/alpha1.4_N16", config, serial, 1, tmp_path / "s.log", builder=toy_job_builder
    )
    _run_build(
        "isotropic/alpha1.4_N16", config, parallel, 2, tmp_path / "p.log", builder=toy_job_builder
    )
    a, b = _array_bytes(serial), _array_bytes(parallel)
    assert a.keys() == b.keys() and len(a) > 10
    for name in a:
        assert a[name] == b[name], name
    meta = json.loads((parallel / "zarr.json").read_text())["attributes"]
    assert meta["threads"] == 2 and meta["n_packs"] == 6
    assert "LocalCluster(2 processes)" in (tmp_path / "p.log").read_text()


def test_all_failed_but_tolerated_writes_an_empty_store(tmp_path):
    out = tmp_path / "p.zarr"
    config = job_config(fail_rate=1.0)
    _run_build("isotropic/alpha1.4_N16", config, out, 1, None, builder=failing_job_builder)
    attrs = read_attrs(out)
    assert attrs["n_packs"] == 0 and attrs["n_failed"] == 5 and attrs["failure_rate"] == 1.0
    assert [f["pack_index"] for f in attrs["failures"]] == list(range(5))
    assert read_ensemble(out) == []


def test_existing_scheduler_address(tmp_path):
    """Tasks sent to an already running cluster give the serial bytes."""
    from distributed import LocalCluster

    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        remote = build_ensemble(
            POINT, 4, 3, scheduler=cluster.scheduler_address, builder=toy_builder, progress=False
        )
    local = build_ensemble(POINT, 4, 3, builder=toy_builder, progress=False)
    assert [o.pack_index for o in remote.outcomes] == [0, 1, 2, 3]
    for x, y in zip(remote.networks, local.networks, strict=True):
        assert x.positions.tobytes() == y.positions.tobytes()
