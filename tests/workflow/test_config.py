"""Config schema, validation messages, strict YAML, study points and sweep-point ids."""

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
    SCHEMA_PATH,
    SweepPoint,
    default_config,
    format_value,
    load_config,
    point_by_id,
    sweep_points,
    validate_config,
)
from isostatic.workflow.yaml_strict import loads_strict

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
    # Lattice ids carry the built number of free beads (issue 28.9): n_beads 2340 builds 51 x 46
    # = 2346 diagonal beads and 30 rows x 77 = 2310 beads of the open kagome lattice.
    "lattice/diagonal_beta0.2_N2346",
    "lattice/kagome_horizontal_beta0.2_N2340",
    "lattice/kagome_vertical_beta0.2_N2340",
    "lattice/kagome_horizontal_open_beta0.2_N2310",
    "isotropic/alpha1.4_N64",
    "isotropic/alpha1.4_N128",
    "isotropic/alpha1.4_N256",
    "isotropic/alpha1.4_N512",
]


def minimal(**sweep) -> dict:
    return {"seed": 1, "sweep": sweep or {"isotropic": {"alpha": [1.4]}}}


def test_schema_file_is_valid_and_strict_yaml():
    assert SCHEMA_PATH == ROOT / "workflow" / "schemas" / "config.schema.yaml"
    jsonschema.Draft202012Validator.check_schema(CONFIG_SCHEMA)
    assert loads_strict(SCHEMA_PATH.read_text()) == CONFIG_SCHEMA


@pytest.mark.parametrize("name", ["config.yaml", "workflow/configs/paper.yaml"])
def test_defaults_are_those_of_snakemake_validate(name):
    """validate_config's defaults are those of snakemake.utils.validate(set_default=True) on the raw
    config, and the input is not modified."""
    from snakemake.utils import validate

    raw = loads_strict((ROOT / name).read_text())
    if name != "config.yaml":  # a --configfile merged over config.yaml, as Snakemake does
        from snakemake.utils import update_config

        base = loads_strict((ROOT / "config.yaml").read_text())
        sweep = raw["sweep"]
        update_config(base, raw)
        raw = {**base, "sweep": sweep}
    theirs = json.loads(json.dumps(raw))
    validate(theirs, str(SCHEMA_PATH), set_default=True)
    assert validate_config(raw) == theirs
    assert raw == json.loads(json.dumps(raw))  # not modified


def test_every_default_is_valid_and_every_size_has_an_upper_bound():
    """Issue 28.10: every number of the schema is bounded above (or a fraction / an angle)."""

    def walk(node, where):
        if "$ref" in node:
            name = node["$ref"].rsplit("/", 1)[1]
            node = {**CONFIG_SCHEMA["$defs"][name], **node}
        types = node.get("type", [])
        types = types if isinstance(types, list) else [types]
        if {"number", "integer"} & set(types) and "enum" not in node:
            assert "maximum" in node or "exclusiveMaximum" in node, where
        if "array" in types:
            assert "maxItems" in node or "enum" in node.get("items", {}), where  # enum: bounded
            walk(node.get("items", {}), f"{where}[]")
        for key, sub in node.get("properties", {}).items():
            walk(sub, f"{where}.{key}")

    walk(CONFIG_SCHEMA, "<config>")


def test_every_object_forbids_unknown_keys_and_every_leaf_is_described():
    def walk(node, where):
        if node.get("type") == "object":
            assert node.get("additionalProperties") is False, where
        if "properties" in node:
            for key, sub in node["properties"].items():
                assert "description" in sub, f"{where}.{key}"
                walk(sub, f"{where}.{key}")

    walk(CONFIG_SCHEMA, "<config>")
    for name, sub in CONFIG_SCHEMA["$defs"].items():
        assert "description" in sub, name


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
        "depths": [3.0, 4.0, 5.0, 6.0, 7.0],
        "bin_width": 0.5,
        "strip_height": 1.0,
        "surface_band": 2.0,
        "floor_margin": 1.0,
        "isotropic_floor_margin": 2.0,
        "cluster_max_beads": None,
        "isotropic_n_splits": 25,
        "solver": "auto_lu",
    }
    assert config["moduli"] == {"bootstrap": 1000, "margin": 0.1}
    assert config["dask"] == {"scheduler": None, "parallel_above_seconds": 60}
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
    config = load_config(ROOT / "workflow" / "configs" / "paper.yaml")
    ens = config["ensemble"]
    assert ens["packs"]["sequential"] * ens["forcings_per_pack"]["sequential"] == 2970
    assert ens["packs"]["lattice"] * ens["forcings_per_pack"]["lattice"] == 450
    assert ens["packs"]["isotropic"] >= 100
    ids = [p.id for p in sweep_points(config)]
    assert set(PAPER_IDS) <= set(ids)


# ------------------------------------------------------------------------------ strict YAML
@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("seed: 012\n", "line 1: seed = 012: a leading zero: YAML 1.1 reads octal (012 = 10"),
        (
            "sweep:\n  isotropic:\n    n_beads: [0512]\n",
            "line 3: sweep.isotropic.n_beads[0] = 0512: a leading zero",
        ),
        ("seed: 1:30\n", "line 1: seed = 1:30: YAML 1.1 reads base 60 (1:30 = 90)"),
        ("seed: 1_000\n", "seed = 1_000: an underscore in a number"),
        ("allow_expensive: yes\n", "allow_expensive = yes: YAML 1.1 reads a boolean"),
        ("moduli:\n  bootstrap: 1e3\n", "line 2: moduli.bootstrap = 1e3: YAML 1.2 reads a number"),
        ("seed: 0o12\n", "seed = 0o12: YAML 1.1 and 1.2 disagree"),
        (
            "sweep:\n  sequential: {n_beads: [64]}\n  lattice: {}\n  sequential: {n_beads: [32]}\n",
            "line 4: duplicate key 'sequential' in sweep (lines 2 and 4)",
        ),
        ("seed: 1\nseed: 2\n", "duplicate key 'seed' (lines 1 and 2)"),
        ("a: &x [1, 2]\nb: *x\n", "line 1: anchor &x: anchors and aliases are not accepted"),
        ("b: *x\n", "alias *x"),
        ("a: {b: 1}\nc:\n  <<: {b: 2}\n", "merge keys (<<) are not accepted"),
    ],
)
def test_strict_yaml_refuses_the_yaml_1_1_traps(text, message):
    with pytest.raises(ConfigError) as info:
        loads_strict(text, "my.yaml")
    assert message in str(info.value) and str(info.value).startswith("my.yaml")


def test_strict_yaml_refuses_an_alias_bomb_at_once():
    """Issue 28.5: nine levels of ten aliases (10^9 leaves) are refused before any expansion."""
    import time

    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 9)]
    start = time.perf_counter()
    with pytest.raises(ConfigError, match="anchor &a0"):
        loads_strict("\n".join(lines))
    assert time.perf_counter() - start < 1.0


def test_strict_yaml_accepts_what_both_versions_read_alike():
    text = "seed: 12\nf: [1.0e-08, 0.5, -3, 1.5e+3, .inf]\ns: '012'\nb: true\nn: null\nz: 0\n"
    assert loads_strict(text) == {
        "seed": 12, "f": [1e-8, 0.5, -3, 1500.0, float("inf")], "s": "012", "b": True,
        "n": None, "z": 0,
    }  # fmt: skip
    assert yaml.safe_load(text) == loads_strict(text)


def test_load_config_is_strict(tmp_path):
    path = tmp_path / "c.yaml"
    path.write_text("seed: 012\nsweep: {isotropic: {}}\n")
    with pytest.raises(ConfigError, match=r"c\.yaml, line 1: seed = 012"):
        load_config(path)


# ------------------------------------------------------------------------------ bounds
@pytest.mark.parametrize(
    ("change", "message"),
    [
        (
            {"sweep": {"sequential": {"bidisperse_alpha": [1e6]}}},
            "bidisperse_alpha[0] = 1000000.0: must be <= 10",
        ),
        (
            {"sweep": {"isotropic": {"n_beads": [10**9]}}},
            "sweep.isotropic.n_beads[0] = 1000000000: must be <= 65536",
        ),
        ({"moduli": {"bootstrap": 10**12}}, "moduli.bootstrap = 1000000000000: must be <= 100000"),
        (
            {"response": {"isotropic_n_splits": 10**9}},
            "response.isotropic_n_splits = 1000000000: must be <= 10000",
        ),
        (
            {"ensemble": {"forcings_per_pack": {"isotropic": 10**9}}},
            "ensemble.forcings_per_pack.isotropic = 1000000000: must be <= 10000",
        ),
        (
            {"ensemble": {"packs": {"isotropic": 10**6}}},
            "ensemble.packs.isotropic = 1000000: must be <= 100000",
        ),
        (
            {"sweep": {"isotropic": {"n_beads": list(range(16, 1000, 8))}}},
            "sweep.isotropic.n_beads: 123 entries, at most 100",
        ),
    ],
)
def test_unbounded_work_is_refused(change, message):
    config = minimal()
    config.update(change)
    with pytest.raises(ConfigError) as info:
        validate_config(config)
    assert message in str(info.value)


def test_lattice_ids_carry_the_built_size():
    config = minimal(lattice={"kind": ["kagome_horizontal", "diagonal"], "n_beads": [2341, 1]})
    got = {p.id: p.parameters["n_beads"] for p in sweep_points(config)}
    # ids: what is built; parameters: what the builder is asked for (and what seeds the packs)
    assert got == {
        "lattice/kagome_horizontal_beta0.2_N2340": 2341,
        "lattice/kagome_horizontal_beta0.2_N6": 1,
        "lattice/diagonal_beta0.2_N2346": 2341,
        "lattice/diagonal_beta0.2_N2": 1,
    }
    from isostatic.packs.lattices import lattice

    for point in sweep_points(config):
        net = lattice(
            kind=point.parameters["kind"], n_beads=point.parameters["n_beads"], beta=0.2, seed=1
        )
        assert point.id.endswith(f"_N{len(net.free_beads())}")
    same = minimal(lattice={"kind": ["kagome_horizontal"], "n_beads": [2340, 2341]})
    with pytest.raises(ConfigError, match=r"duplicate sweep points .*N2340.*rounds"):
        sweep_points(same)


# ------------------------------------------------------------------------------ studies
def _with_studies(studies, **sections):
    config = minimal(
        sequential={"bidisperse_alpha": [1.4], "n_beads": [64]},
        isotropic={"alpha": [1.4], "n_beads": [64, 128]},
    )
    return {**config, "studies": studies, **sections}


def test_studies_default_to_none_and_name_their_points():
    assert validate_config(minimal())["studies"] == []
    ok = _with_studies(
        ["null_stress", "cluster_pull", "annealing"],
        null_stress={"sequential_point": "sequential/bidisperse_alpha1.4_N64"},
        cluster_pull={"point": "isotropic/alpha1.4_N128"},
        annealing={"points": ["isotropic/alpha1.4_N64"]},
    )
    assert validate_config(ok)["null_stress"]["isotropic_point"] is None


@pytest.mark.parametrize(
    ("config", "message"),
    [
        (
            _with_studies(["null_stress"]),
            "null_stress.sequential_point = None: study 'null_stress' is in studies and needs a "
            "sequential point here (sweep points: sequential/bidisperse_alpha1.4_N64)",
        ),
        (
            _with_studies(["cluster_pull"], cluster_pull={"point": "isotropic/alpha1.4_N512"}),
            "cluster_pull.point = 'isotropic/alpha1.4_N512': not a sweep point of this config "
            "(study 'cluster_pull'); isotropic points: isotropic/alpha1.4_N64, "
            "isotropic/alpha1.4_N128",
        ),
        (
            _with_studies(["annealing"], annealing={"points": ["isotropic/alpha1.4_N64", "x/y"]}),
            "annealing.points[1] = 'x/y': not a sweep point",
        ),
        (
            _with_studies(
                ["contact_swaps"],
                contact_swaps={"sequential_point": "isotropic/alpha1.4_N64"},
            ),
            "contact_swaps.sequential_point = 'isotropic/alpha1.4_N64': not a sequential point",
        ),
        (
            _with_studies(
                ["relation"], relation={"lattice_points": ["sequential/bidisperse_alpha1.4_N64"]}
            ),
            "relation.lattice_points[0] = 'sequential/bidisperse_alpha1.4_N64': "
            "not a lattice point",
        ),
        (_with_studies(["annealing"]), "annealing.points = []: study 'annealing' is in studies"),
        (_with_studies(["noise"]), "studies[0] = 'noise': must be one of null_stress"),
        (
            {**minimal(sequential={"bidisperse_alpha": [1.4]}), "studies": ["null_space"]},
            "studies: 'null_space' needs a isotropic point",
        ),
    ],
)
def test_study_points_are_checked(config, message):
    with pytest.raises(ConfigError) as info:
        validate_config(config)
    assert message in str(info.value)


def test_a_point_named_by_a_study_that_is_off_is_not_checked():
    config = _with_studies([], null_stress={"sequential_point": "sequential/none"})
    assert validate_config(config)["null_stress"]["sequential_point"] == "sequential/none"


def test_repository_config_names_points_of_its_sweep():
    config = load_config(ROOT / "config.yaml")
    assert {"null_stress", "contact_swaps", "cluster_pull", "annealing"} <= set(config["studies"])
    assert not {"speed_accuracy", "ensemble_size", "pack_building"} & set(config["studies"])
