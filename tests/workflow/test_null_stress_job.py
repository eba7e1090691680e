"""The null_stress and pull_at_angle jobs on tiny stores (isostatic.workflow.jobs.null_stress,
isostatic.workflow.jobs.pull_at_angle)."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest

from isostatic.experiments.null_stress import NullStressSettings
from isostatic.forcing import ResponseSettings
from isostatic.packs.jammed import jammed
from isostatic.packs.sequential import sequential
from isostatic.workflow.config import SweepPoint, validate_config
from isostatic.workflow.jobs.moduli import run_moduli_job
from isostatic.workflow.jobs.null_stress import run_null_stress_job
from isostatic.workflow.jobs.pull_at_angle import run_pull_at_angle_job
from isostatic.workflow.stores import read_arrays, write_ensemble

SEQ = SweepPoint(
    "sequential",
    {"dispersity": "bidisperse", "alpha": 1.4, "n_beads": 150},
    "sequential/bidisperse_alpha1.4_N150",
)
ISO = SweepPoint("isotropic", {"alpha": 1.4, "n_beads": 128}, "isotropic/alpha1.4_N128")
#: The schema's defaults (every default exists once, in the config schema), made small.
SCHEMA_DEFAULTS = NullStressSettings.from_config(
    validate_config(
        {"seed": 5, "sweep": {"sequential": {"bidisperse_alpha": [1.4], "n_beads": [150]}}}
    )
)
SETTINGS = dataclasses.replace(
    SCHEMA_DEFAULTS,
    forcings_per_pack=3,
    angles=(0.0, 30.0, 60.0),
    w_ratio=1.5,
    n_locations=40,
    grid_spacing=1.0,
    bootstrap=20,
)
RESPONSE = ResponseSettings(depth=3.0, forcings=3)


def _store(path, networks, family):
    """A store of ``networks`` with the identity of SEQ or ISO (the jobs' readers check it)."""
    point = SEQ if family == "sequential" else ISO
    return write_ensemble(
        path,
        networks,
        attrs={
            "family": family,
            "parameters": dict(point.parameters),
            "config_seed": 5,
            "point_id": point.id,
        },
        scalars={"pack_index": np.arange(len(networks), dtype=np.int64)},
    )


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    root = tmp_path_factory.mktemp("null_stress")
    seq = [sequential(150, 12.0, 1.4, seed=s, floor="drawn", placement="anywhere")
           for s in range(4)]  # fmt: skip
    iso = [jammed(128, 1.4, seed=s) for s in (1, 2, 3)]
    seq_path = _store(root / "seq.zarr", seq, "sequential")
    iso_path = _store(root / "iso.zarr", iso, "isotropic")
    moduli = root / "moduli.json"
    run_moduli_job(iso_path, moduli, point_id=ISO.id, parameters=ISO.parameters)
    cone = root / "cone.json"
    cone.write_text(json.dumps({"fit": {"phi": 44.0, "phi_error": 2.0, "status": "two_peaks"}}))
    return root, seq_path, iso_path, moduli, cone


def _run(stores, out):
    _, seq_path, iso_path, moduli, cone = stores
    outputs = {
        "json": out / "ns.json",
        "store": out / "maps.zarr",
        "figure": out / "ns.png",
        "maps_figure": out / "maps.png",
    }
    record = run_null_stress_job(
        SEQ, ISO, seq_path, iso_path, moduli, cone, outputs,
        settings=SETTINGS, response=RESPONSE, seed=5,
    )  # fmt: skip
    return record, outputs


def test_null_stress_job_writes_json_store_and_figures(stores, tmp_path):
    _, outputs = _run(stores, tmp_path)
    for path in outputs.values():
        assert path.exists()
    on_disk = json.loads(outputs["json"].read_text())
    assert on_disk["sequential_point"] == SEQ.id and on_disk["isotropic_point"] == ISO.id
    n = on_disk["realisations"]
    assert n["sequential"] == 4 * 3 and n["sequential_ceiling"] == 4 * 3
    assert n["isotropic_ceiling"] == 3 * 3
    # nu is the ratio of the ensemble moduli of the moduli JSON.
    packs = [p for p in json.loads(stores[3].read_text())["packs"] if p["status"] == "ok"]
    k = np.mean([p["K"] for p in packs])
    g = np.mean([p["G"] for p in packs])
    assert on_disk["nu"]["value"] == pytest.approx((k - g) / (k + g))
    assert on_disk["light_cone"]["tan_phi"] == pytest.approx(math.tan(math.radians(44.0)))
    # Uniform load: the closed form sigma_xy / sigma_yy = -tan(theta) for every pack mean.
    for row in on_disk["uniform_load"]["sequential"]:
        assert row["ratio_xy"] == pytest.approx(-math.tan(math.radians(row["angle"])), abs=1e-9)
    for row in on_disk["uniform_load"]["elastic_strip"]:
        assert row["ratio_xx"] == pytest.approx(on_disk["nu"]["value"], rel=1e-9)
    for name in ("sequential", "isotropic_ceiling", "elastic_strip"):
        block = on_disk[name]
        assert len(block["ratio_xx"]) == len(block["ratio_xy"]) == block["n_kept"]
        assert set(block["symmetry_lines"]) == {"x = 0", "x = W/2"}
    arrays, attrs = read_arrays(outputs["store"])
    assert attrs["nu"] == pytest.approx(on_disk["nu"]["value"])
    for name in ("isotropic_ceiling", "sequential_ceiling", "elastic_strip"):
        sig = arrays[f"{name}/sigma"]
        assert sig.shape == (arrays[f"{name}/y"].size, arrays[f"{name}/x"].size, 2, 2)
        assert np.all(arrays[f"{name}/count"] >= 0)
    # The sequential packs with a ceiling carry compression below the source.
    ys = arrays["sequential_ceiling/y"]
    below = arrays["sequential_ceiling/sigma"][ys < -1.5, :, 1, 1]
    assert np.nanmean(below) > 0


@pytest.mark.slow
def test_null_stress_job_is_deterministic(stores, tmp_path):
    a, _ = _run(stores, tmp_path / "a")
    b, _ = _run(stores, tmp_path / "b")
    assert a["sequential"]["ratio_xx"].tolist() == b["sequential"]["ratio_xx"].tolist()
    assert a["sequential"]["fit"] == b["sequential"]["fit"]


def test_pull_at_angle_job(stores, tmp_path):
    _, seq_path, *_ = stores
    outputs = {"json": tmp_path / "pull.json", "figure": tmp_path / "pull.png"}
    record = run_pull_at_angle_job(
        SEQ, seq_path, outputs, settings=SETTINGS, response=RESPONSE, seed=5
    )
    assert outputs["figure"].exists()
    on_disk = json.loads(outputs["json"].read_text())
    assert [r["angle"] for r in on_disk["peaks"]] == list(SETTINGS.angles)
    assert on_disk["n_realisations_per_angle"] == record["n_realisations_per_angle"] == 4 * 3
    for row in on_disk["peaks"]:
        assert row["x_left"] < 0 < row["x_right"]
        assert row["x_left_error"] >= 0 and row["x_right_error"] >= 0
    for side in ("left", "right"):
        t = on_disk["constancy_test"][side]
        assert t["dof"] == len(SETTINGS.angles) - 1 and 0.0 <= t["p_value"] <= 1.0


def test_settings_from_config():
    config = validate_config(
        {
            "seed": 1,
            "sweep": {
                "sequential": {"bidisperse_alpha": [2.0, 1.4], "n_beads": [100]},
                "isotropic": {"alpha": [1.4], "n_beads": [64, 256, 1024]},
            },
        }
    )
    settings = NullStressSettings.from_config(config)
    assert settings.angles == (0.0, 15.0, 30.0, 45.0, 60.0)
    assert settings.w_map == 1.0 and settings.w_ratio == 4.0
