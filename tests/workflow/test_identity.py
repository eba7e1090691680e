"""Identity records (issue 28.1, 28.3): stores and JSON results know what made them, and readers
given ``expect`` refuse a file made for something else."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

import isostatic
from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.workflow import identity as ident
from isostatic.workflow import provenance
from isostatic.workflow.config import sweep_points, validate_config
from isostatic.workflow.jsonfile import read_json, write_json_atomic
from isostatic.workflow.stores import (
    StoreIdentityError,
    expected_identity,
    main,
    read_arrays,
    read_attrs,
    read_ensemble,
    read_identity,
    read_scalars,
    verify_store,
    write_arrays,
    write_ensemble,
)

CONFIG = validate_config(
    {"seed": 7, "sweep": {"sequential": {"bidisperse_alpha": [1.4, 2.0], "n_beads": [64]}}}
)
POINTS = {p.parameters["alpha"]: p for p in sweep_points(CONFIG) if p.family == "sequential"}


def pair(shift: float) -> ContactNetwork:
    return ContactNetwork(
        positions=[[0.0, 0.0], [1.0 + shift, 0.0]],
        radii=[0.5, 0.5],
        contacts=[[0, 1]],
        info={"status": "ok"},
    )


def point_store(path: Path, alpha: float, seed: int = 7) -> Path:
    point = POINTS[alpha]
    attrs = {
        "family": point.family,
        "parameters": dict(point.parameters),
        "point_id": point.id,
        "config_seed": seed,
    }
    return write_ensemble(path, [pair(alpha), pair(0.0)], attrs=attrs)


# --------------------------------------------------------------------------- the record
def test_version_is_single_sourced_from_the_distribution():
    from importlib.metadata import version

    assert isostatic.__version__ == version("isostatic") == ident.package_version()


def test_code_hash_covers_the_library_not_the_workflow(tmp_path):
    root = tmp_path / "isostatic"
    for rel, text in {
        "__init__.py": "x = 1\n",
        "network.py": "y = 2\n",
        "workflow/jobs.py": "z = 3\n",
        "plotting/draw.py": "w = 4\n",
    }.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text)
    base = provenance.code_hash(str(root))
    assert len(base) == 16 and int(base, 16) >= 0
    (root / "workflow/jobs.py").write_text("z = 30\n")
    (root / "plotting/draw.py").write_text("w = 40\n")
    provenance.code_hash.cache_clear()
    assert provenance.code_hash(str(root)) == base  # I/O and drawing do not change results
    (root / "network.py").write_text("y = 3\n")
    provenance.code_hash.cache_clear()
    assert provenance.code_hash(str(root)) != base  # a library edit does
    provenance.code_hash.cache_clear()
    assert provenance.code_hash() == provenance.code_hash(str(Path(isostatic.__file__).parent))


def test_every_store_records_point_parameters_seed_and_code(tmp_path):
    path = point_store(tmp_path / "a.zarr", 1.4)
    record = read_identity(path)
    assert record == {
        "point_id": POINTS[1.4].id,
        "parameters": dict(POINTS[1.4].parameters),
        "config_seed": 7,
        "package_version": isostatic.__version__,
        "code_hash": provenance.code_hash(),
    }
    assert read_attrs(path)["identity"] == record
    given = {"config": {"ensemble.packs": 2}, "code_hash": "feedfacecafebeef"}
    other = write_arrays(tmp_path / "b.zarr", {"a": np.ones(2)}, {"config_seed": 3}, identity=given)
    assert read_identity(other) == {
        "config": {"ensemble.packs": 2},
        "config_seed": 3,
        "package_version": isostatic.__version__,
        "code_hash": "feedfacecafebeef",
    }


# --------------------------------------------------------------------------- the readers
def test_swapped_ensemble_stores_are_refused_naming_both_values(tmp_path):
    """28.1: the alpha 2.0 packs at the alpha 1.4 path were read as alpha 1.4."""
    a = point_store(tmp_path / "a.zarr", 1.4)
    b = point_store(tmp_path / "b.zarr", 2.0)
    shutil.move(a, tmp_path / "tmp.zarr")
    shutil.move(b, a)  # the alpha 2.0 store now sits at alpha 1.4's path
    expect = {"point_id": POINTS[1.4].id, "parameters": dict(POINTS[1.4].parameters)}
    with pytest.raises(StoreIdentityError) as err:
        read_ensemble(a, expect=expect)
    e = err.value
    assert isinstance(e, IsostaticError)
    assert e.path == str(a) and e.field == "point_id"
    assert e.stored == POINTS[2.0].id and e.expected == POINTS[1.4].id
    assert str(a) in str(e) and POINTS[2.0].id in str(e) and POINTS[1.4].id in str(e)
    # a nested mapping is compared key by key and named by its dotted field
    with pytest.raises(StoreIdentityError, match=r"parameters\.alpha = 2\.0.*1\.4") as err:
        read_scalars(a, expect={"parameters": {"alpha": 1.4}})
    assert err.value.field == "parameters.alpha"
    with pytest.raises(StoreIdentityError, match="config_seed"):
        read_arrays(a, expect={"config_seed": 8})
    with pytest.raises(StoreIdentityError, match="code_hash"):
        verify_store(a, expect={"code_hash": "0" * 16})
    # the right expectation reads, and no expectation reads as before
    assert len(read_ensemble(tmp_path / "tmp.zarr", expect=expect)) == 2
    assert len(read_ensemble(a)) == 2
    assert read_ensemble(a, expect={"parameters": {"alpha": 2.0}})[0].positions[1, 0] == 3.0


def test_a_store_without_identity_is_checked_by_its_root_attributes(tmp_path):
    path = point_store(tmp_path / "a.zarr", 1.4)
    meta = json.loads((path / "zarr.json").read_text())
    record = meta["attributes"]["identity"]
    stored = ident.identity_from_attrs(
        {k: v for k, v in meta["attributes"].items() if k != "identity"}
    )
    assert stored["point_id"] == record["point_id"] and "code_hash" not in stored
    with pytest.raises(StoreIdentityError) as err:
        ident.check_identity(path, stored, {"code_hash": "abc"})
    assert err.value.stored == ident.ABSENT and err.value.expected == "abc"


def test_json_results_carry_and_check_their_identity(tmp_path):
    path = tmp_path / "fit.json"
    record = ident.identity_record(point_id="sequential/x", config_seed=7, config={"depth": 3.0})
    write_json_atomic(path, {"slope": -0.5}, identity=record)
    data = json.loads(path.read_text())
    assert data["identity"]["point_id"] == "sequential/x" and data["slope"] == -0.5
    assert data["identity"]["code_hash"] == provenance.code_hash()
    assert read_json(path, expect={"config": {"depth": 3.0}, "config_seed": 7}) == data
    with pytest.raises(StoreIdentityError) as err:
        read_json(path, expect={"config": {"depth": 5.0}})
    assert err.value.field == "config.depth" and err.value.stored == 3.0
    assert str(path) in str(err.value)
    with pytest.raises(ValueError, match="identity"):
        write_json_atomic(path, {"identity": 1}, identity=record)
    with pytest.raises(TypeError):
        write_json_atomic(path, [1, 2], identity=record)
    assert read_json(path) == data  # untouched by the refused writes
    # without an identity key, the top-level fields are compared
    write_json_atomic(path, {"point_id": "a/b", "value": 1})
    with pytest.raises(StoreIdentityError, match="point_id"):
        read_json(path, expect={"point_id": "a/c"})


# --------------------------------------------------------------------------- the checker
def test_checker_compares_stores_with_the_config(tmp_path, capsys):
    folder = tmp_path / "results" / "ensembles" / "sequential"
    a = point_store(folder / f"{POINTS[1.4].name}.zarr", 1.4)
    b = point_store(folder / f"{POINTS[2.0].name}.zarr", 2.0)
    assert expected_identity(a, CONFIG) == {
        "config_seed": 7,
        "point_id": POINTS[1.4].id,
        "parameters": dict(POINTS[1.4].parameters),
    }
    config_file = tmp_path / "config.yaml"
    config_file.write_text(
        "seed: 7\nsweep:\n  sequential:\n    bidisperse_alpha: [1.4, 2.0]\n    n_beads: [64]\n"
    )
    assert main([str(tmp_path / "results"), "--config", str(config_file)]) == 0
    assert capsys.readouterr().out.count("ok   ") == 2
    # swap the two stores: plain verification passes, the config check does not
    shutil.move(a, tmp_path / "x.zarr")
    shutil.move(b, a)
    shutil.move(tmp_path / "x.zarr", b)
    assert main([str(tmp_path / "results")]) == 0
    capsys.readouterr()
    assert main([str(tmp_path / "results"), "--config", str(config_file)]) == 1
    out = capsys.readouterr().out
    assert out.count("BAD  ") == 2 and f"point_id = '{POINTS[2.0].id}'" in out
    # another seed in the config is caught too
    config_file.write_text(config_file.read_text().replace("seed: 7", "seed: 8"))
    shutil.move(a, tmp_path / "x.zarr")
    shutil.move(b, a)
    shutil.move(tmp_path / "x.zarr", b)
    assert main([str(tmp_path / "results"), "--config", str(config_file)]) == 1
    assert "config_seed = 7" in capsys.readouterr().out


def test_a_config_excerpt_is_compared_key_by_key():
    excerpt = {"seed": 7, "sweep.sequential.n_beads": [64]}
    record = ident.identity_record(config=excerpt, config_seed=7)
    assert not ident.identity_mismatches(record, {"config": {"seed": 7}})
    assert ident.identity_mismatches(record, {"config": {"sweep.sequential.n_beads": [128]}}) == [
        ("config.sweep.sequential.n_beads", [64], [128])
    ]
