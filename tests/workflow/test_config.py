"""Config schema, validation messages and sweep-point ids."""

from __future__ import annotations

import copy
import json
import pickle
from pathlib import Path

import jsonschema
import pytest
import yaml

from isostatic.errors import ConfigError
from isostatic.workflow.config import (
    CONFIG_SCHEMA,
    SweepPoint,
    default_config,
    format_value,
    load_config,
    point_by_id,
    schema_json,
    sweep_points,
    validate_config,
)

ROOT = Path(__file__).resolve().parents[2]

PAPER_IDS = [
    "sequential/bidisperse_alpha1.4_N512",
    "sequential/bidisperse_alpha2.0_N512",
    "sequential/bidisperse_alpha2.5_N512",
    "sequential/bidisperse_alpha3.0_N512",
    "sequential/bidisperse_alpha3.5_N512",
    "sequential/polydisperse_alpha1.1_N512",
    "sequential/polydisperse_alpha2.0_N512",
    "sequential/polydisperse_alpha3.0_N512",
    "sequential/polydisperse_alpha6.0_N512",
    "lattice/diagonal_beta0.2_N2340",
    "lattice/kagome_horizontal_beta0.2_N2340",
    "lattice/kagome_vertical_beta0.2_N2340",
    "lattice/kagome_horizontal_open_beta0.2_N2340",
    "isotropic/alpha1.4_N64",
    "isotropic/alpha1.4_N128",
    "isotropic/alpha1.4_N256",
    "isotropic/alpha1.4_N512",
]


def minimal(**sweep) -> dict:
    return {"seed": 1, "sweep": sweep or {"isotropic": {"alpha": [1.4]}}}


def test_schema_file_matches_module_and_is_valid():
    path = ROOT / "workflow" / "schemas" / "config.schema.json"
    assert path.read_text() == schema_json(), "regenerate with python -m isostatic.workflow.config"
    jsonschema.Draft202012Validator.check_schema(CONFIG_SCHEMA)


def test_every_object_forbids_unknown_keys_and_every_leaf_is_described():
    def walk(node, where):
        if node.get("type") == "object":
            assert node.get("additionalProperties") is False, where
        if "properties" in node:
            for key, sub in node["properties"].items():
                assert "description" in sub, f"{where}.{key}"
                walk(sub, f"{where}.{key}")

    walk(CONFIG_SCHEMA, "<config>")


def test_repository_config_is_valid_and_gives_the_paper_sweep():
    config = load_config(ROOT / "config.yaml")
    assert config["seed"] == 2012
    assert [p.id for p in sweep_points(config)] == PAPER_IDS
    assert [p.id for p in sweep_points(default_config())] == PAPER_IDS


def test_defaults_filled():
    config = validate_config(minimal())
    assert config["ensemble"]["packs"] == {"sequential": 20, "lattice": 10, "isotropic": 20}
    assert config["ensemble"]["max_failure_rate"] == 0.5
    assert config["response"] == {
        "depth": 5.0,
        "depths": [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0],
        "bin_width": 0.5,
        "strip_height": 1.0,
        "surface_band": 2.0,
        "floor_margin": 1.0,
        "isotropic_floor_margin": 2.0,
        "cluster_max_beads": None,
        "isotropic_n_splits": 25,
        "solver": "auto",
    }
    assert config["moduli"] == {"bootstrap": 1000, "margin": 0.1}
    assert config["dask"] == {"scheduler": None}
    assert config["sweep"]["isotropic"]["n_beads"] == [256]
    # absent families are not added: they would run sweeps nobody asked for
    assert set(config["sweep"]) == {"isotropic"}


def test_validation_does_not_mutate_its_input():
    raw = minimal()
    before = copy.deepcopy(raw)
    validate_config(raw)
    assert raw == before


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"sweep": {"sequential": {"bidisperse_alpha": [1.4, 2.0, 0.5]}}},
            "sweep.sequential.bidisperse_alpha[2] = 0.5: must be >= 1",
        ),
        (
            {"sweep": {"sequential": {"polydisperse_alpha": [0.9]}}},
            "sweep.sequential.polydisperse_alpha[0] = 0.9: must be >= 1",
        ),
        ({"sweep": {"isotropic": {"alpha": [0.99]}}}, "sweep.isotropic.alpha[0] = 0.99"),
        ({"sweep": {"lattice": {"beta": [0.2, -0.1]}}}, "sweep.lattice.beta[1] = -0.1: must be >="),
        (
            {"sweep": {"lattice": {"kind": ["diagonal", "square"]}}},
            "sweep.lattice.kind[1] = 'square': must be one of diagonal, kagome_horizontal",
        ),
        (
            {"sweep": {"isotropic": {"n_beads": [0]}}},
            "sweep.isotropic.n_beads[0] = 0: must be >= 1",
        ),
        ({"sweep": {"isotropic": {"n_beads": [64.5]}}}, "sweep.isotropic.n_beads[0] = 64.5"),
        ({"sweep": {"isotropic": {"alpha": 1.4}}}, "sweep.isotropic.alpha = 1.4: must be of type"),
        ({"sweep": {"isotropic": {"alpha": [1.4, 1.4]}}}, "sweep.isotropic.alpha = [1.4, 1.4]"),
        ({"sweep": {"isotropic": {"alpha": [float("inf")]}}}, "sweep.isotropic.alpha[0] = inf"),
        ({"ensemble": {"packs": {"lattice": 0}}}, "ensemble.packs.lattice = 0: must be >= 1"),
        (
            {"ensemble": {"forcings_per_pack": {"sequential": -2}}},
            "ensemble.forcings_per_pack.sequential = -2",
        ),
        ({"ensemble": {"max_failure_rate": 1.5}}, "ensemble.max_failure_rate = 1.5: must be <= 1"),
        ({"response": {"depth": 0}}, "response.depth = 0: must be > 0"),
        ({"response": {"bin_width": -0.5}}, "response.bin_width = -0.5"),
        ({"dask": {"scheduler": "localhost"}}, "dask.scheduler = 'localhost'"),
        ({"response": {"cluster_max_beads": 0}}, "response.cluster_max_beads = 0: must be >= 1"),
        ({"response": {"cluster_max_beads": 2.5}}, "response.cluster_max_beads = 2.5"),
        ({"response": {"isotropic_n_splits": 1}}, "response.isotropic_n_splits = 1"),
        ({"response": {"solver": "lsqr"}}, "response.solver = 'lsqr'"),
        ({"response": {"surface_band": -1}}, "response.surface_band = -1: must be >= 0"),
        ({"moduli": {"bootstrap": 0}}, "moduli.bootstrap = 0: must be >= 1"),
        ({"moduli": {"margin": 0.5}}, "moduli.margin = 0.5: must be < 0.5"),
        ({"seed": -3}, "seed = -3: must be >= 0"),
        ({"seed": "2012"}, "seed = '2012': must be of type integer"),
        ({"seed": True}, "seed = True"),
        (
            {"sweep": {"sequential": {"bidisperse_alpha": [1.4], "width": 0}}},
            "sweep.sequential.width = 0: must be > 0",
        ),
        ({"sweep": {}}, "no sweep point"),
    ],
)
def test_bad_values_name_the_key(change, message):
    config = minimal()
    for key, value in change.items():
        config[key] = value
    with pytest.raises(ConfigError) as info:
        validate_config(config)
    assert message in str(info.value)


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ({"seed": 1, "sweep": {"isotropic": {"alpha": [1.4]}}, "seeds": 2}, "seeds: unknown key"),
        ({"seed": 1, "sweep": {"isotropic": {"alpha": [1.4], "N": [5]}}}, "sweep.isotropic.N"),
        ({"seed": 1, "sweep": {"jammed": {"alpha": [1.4]}}}, "sweep.jammed: unknown key"),
        (
            {"seed": 1, "sweep": {"lattice": {}}, "ensemble": {"packs": {"lattices": 3}}},
            "ensemble.packs.lattices: unknown key",
        ),
        ({"seed": 1, "sweep": {"lattice": {}}, "dask": {"workers": 4}}, "dask.workers"),
        ({"seed": 1, "sweep": {"lattice": {}}, "moduli": {"boot": 4}}, "moduli.boot"),
        ({"seed": 1, "sweep": {"lattice": {}}, "response": {"splits": 4}}, "response.splits"),
        ({"sweep": {"lattice": {}}}, "'seed' is a required property"),
    ],
)
def test_unknown_and_missing_keys_rejected(config, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[")):
        validate_config(config)


def test_config_error_is_a_value_error():
    with pytest.raises(ValueError, match="seed"):
        validate_config({"seed": -1, "sweep": {}})


def test_sweep_ids_are_stable_and_new_values_work():
    config = minimal(
        sequential={"bidisperse_alpha": [1.75, 2], "n_beads": [300]},
        lattice={"kind": ["kagome_vertical"], "beta": [0, 0.05]},
        isotropic={"alpha": [1.4], "n_beads": [1000]},
    )
    ids = [p.id for p in sweep_points(config)]
    assert ids == [
        "sequential/bidisperse_alpha1.75_N300",
        "sequential/bidisperse_alpha2.0_N300",
        "lattice/kagome_vertical_beta0.0_N2340",
        "lattice/kagome_vertical_beta0.05_N2340",
        "isotropic/alpha1.4_N1000",
    ]
    again = [p.id for p in sweep_points(yaml.safe_load(yaml.safe_dump(config)))]
    assert again == ids
    point = point_by_id(config, "sequential/bidisperse_alpha1.75_N300")
    assert point.family == "sequential" and point.name == "bidisperse_alpha1.75_N300"
    assert dict(point.parameters) == {
        "dispersity": "bidisperse",
        "alpha": 1.75,
        "n_beads": 300,
        "width": None,
        "placement": "anywhere",
        "floor": "drawn",
    }
    with pytest.raises(ConfigError, match=r"alpha9\.9"):
        point_by_id(config, "sequential/bidisperse_alpha9.9_N300")


def test_explicit_width_is_part_of_the_id():
    config = minimal(sequential={"bidisperse_alpha": [1.4], "width": 30, "n_beads": [512]})
    (point,) = sweep_points(config)
    assert point.id == "sequential/bidisperse_alpha1.4_N512_W30.0"
    assert point.parameters["width"] == 30.0


def test_sweep_point_is_immutable_and_picklable():
    point = sweep_points(minimal())[0]
    with pytest.raises(TypeError):
        point.parameters["alpha"] = 2.0  # type: ignore[index]
    copy_ = pickle.loads(pickle.dumps(point))
    assert copy_ == point and isinstance(copy_, SweepPoint)
    assert json.loads(json.dumps(point.to_dict()))["id"] == point.id


def test_format_value():
    assert format_value(1.4) == "1.4"
    assert format_value(2.0) == "2.0"
    assert format_value(512) == "512"
    assert format_value(1e-5) == "1e-05"


def test_paper_config_is_valid_and_has_the_paper_ensemble_sizes():
    config = load_config(ROOT / "workflow" / "profiles" / "paper" / "config.yaml")
    ens = config["ensemble"]
    assert ens["packs"]["sequential"] * ens["forcings_per_pack"]["sequential"] == 2970
    assert ens["packs"]["lattice"] * ens["forcings_per_pack"]["lattice"] == 450
    assert ens["packs"]["isotropic"] >= 100
    ids = [p.id for p in sweep_points(config)]
    assert set(PAPER_IDS) <= set(ids)
