"""Store integrity: missing or damaged chunks, manifests, fill values, Snakemake's timestamp file,
and the schema document checked against stores written by the real writers."""

from __future__ import annotations

import json
import re
import shutil
import warnings
from pathlib import Path

import google_crc32c
import numpy as np
import pytest
import zarr

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.workflow.config import sweep_points, validate_config
from isostatic.workflow.stores import (
    INT_FILL,
    STRING_FILL,
    CorruptStoreError,
    IncompleteStoreError,
    content_hash,
    is_complete,
    main,
    read_arrays,
    read_attrs,
    read_ensemble,
    read_scalars,
    verify_store,
    write_arrays,
    write_ensemble,
)

DOC = Path(__file__).resolve().parents[2] / "docs" / "store_schema.md"
ATTRS = {"family": "toy", "parameters": {"n_beads": 40}, "config_seed": 3}


def toy_network(n_beads: int, rng: np.random.Generator) -> ContactNetwork:
    pos = rng.uniform(0.0, 6.0, size=(n_beads, 2))
    pairs = np.array([(i, i + 1) for i in range(n_beads - 1)], dtype=np.int64)
    return ContactNetwork(
        positions=pos,
        radii=np.full(n_beads, 0.5),
        contacts=pairs,
        box=(6.0, 6.0),
        periodic=(True, False),
        fixed=pos[:, 1] < 1.0,
        info={"status": "ok", "packing_fraction": float(rng.uniform(0.8, 0.85))},
    )


@pytest.fixture
def store(tmp_path) -> Path:
    rng = np.random.default_rng(5)
    nets = [toy_network(40, rng) for _ in range(6)]
    return write_ensemble(
        tmp_path / "e.zarr",
        nets,
        attrs=ATTRS,
        scalars={"pack_index": np.arange(6, dtype=np.int64)},
    )


def chunk(path: Path, name: str) -> Path:
    files = sorted(p for p in (path / name / "c").rglob("*") if p.is_file())
    assert len(files) == 1, files
    return files[0]


def rewrite_root(path: Path, edit) -> None:
    meta = json.loads((path / "zarr.json").read_text())
    edit(meta)
    (path / "zarr.json").write_text(json.dumps(meta))


# ------------------------------------------------------------------------------ missing chunks
def test_deleted_float_chunk_is_an_error_not_zero(store):
    chunk(store, "scalars/packing_fraction").unlink()
    with pytest.raises(CorruptStoreError) as err:
        read_scalars(store)
    assert err.value.path == str(store) and err.value.array == "scalars/packing_fraction"
    assert str(store) in str(err.value) and "'scalars/packing_fraction'" in str(err.value)
    assert isinstance(err.value, IsostaticError)
    with pytest.raises(CorruptStoreError, match="packing_fraction"):
        read_ensemble(store)
    assert not is_complete(store) and not is_complete(store, data=False)
    # plain zarr reads the fill value: NaN, never a believable 0.0
    assert np.isnan(zarr.open_group(str(store), mode="r")["scalars/packing_fraction"][...]).all()


def test_deleted_int_and_string_chunks_read_as_sentinels_in_plain_zarr(store):
    for name in ("bead_offsets", "scalars/status"):
        chunk(store, name).unlink()
    g = zarr.open_group(str(store), mode="r")
    assert (g["bead_offsets"][...] == INT_FILL).all() and INT_FILL == -(2**63)
    assert set(g["scalars/status"][...].tolist()) == {STRING_FILL}
    with pytest.raises(CorruptStoreError, match="bead_offsets"):
        read_ensemble(store)


def test_deleted_profile_chunk_of_a_response_store(tmp_path):
    from isostatic.workflow.stores import read_responses

    rng = np.random.default_rng(0)
    path = write_arrays(
        tmp_path / "r.zarr",
        {"profiles": rng.normal(size=(30, 21, 2)), "bin_centres": np.linspace(-5, 5, 21)},
        {"depth": 5.0},
        schema="isostatic.responses",
    )
    chunk(path, "profiles").unlink()
    with pytest.raises(CorruptStoreError, match=r"r\.zarr.*'profiles'"):
        read_arrays(path)
    with pytest.raises(CorruptStoreError, match="profiles"):
        read_responses(path)


def test_truncated_chunk_and_missing_array_metadata(store):
    c = chunk(store, "radii")
    c.write_bytes(c.read_bytes()[:-7])
    with pytest.raises(CorruptStoreError, match=r"'radii': .*stored bytes"):
        verify_store(store, data=False)
    shutil.rmtree(store / "positions")  # consolidated metadata still names it
    (store / "radii" / "zarr.json").unlink()
    with pytest.raises(CorruptStoreError, match=r"'positions'|'radii'"):
        read_attrs(store)


# ---------------------------------------------------------------------------------- bit flips
def test_sixty_single_bit_flips_in_a_compressed_chunk_are_all_detected(tmp_path):
    rng = np.random.default_rng(1)
    nets = [toy_network(200, rng) for _ in range(4)]
    path = write_ensemble(tmp_path / "e.zarr", nets, attrs=ATTRS)
    target = chunk(path, "positions")
    good = target.read_bytes()
    assert len(good) > 1000  # compressed: far below the 12.8 kB of raw float64
    positions = np.linspace(0, len(good) - 1, 60).astype(int)
    detected = []
    for k, pos in enumerate(positions):
        bad = bytearray(good)
        bad[pos] ^= 1 << (k % 8)
        target.write_bytes(bytes(bad))
        try:
            read_ensemble(path)
        except CorruptStoreError as exc:
            assert exc.array == "positions", exc
            detected.append(int(pos))
        target.write_bytes(good)
    assert detected == positions.tolist()
    assert len(read_ensemble(path)) == 4  # restored


def test_zstd_failure_behind_a_valid_crc_becomes_a_corrupt_store_error(store):
    c = chunk(store, "radii")
    raw = bytearray(c.read_bytes()[:-4])
    raw[0] ^= 0xFF  # break the zstd frame magic, then give it a valid CRC-32C
    c.write_bytes(bytes(raw) + np.uint32(google_crc32c.value(bytes(raw))).tobytes())
    with pytest.raises(CorruptStoreError, match="'radii': a chunk cannot be decoded") as err:
        read_ensemble(store)
    assert isinstance(err.value.__cause__, RuntimeError)  # numcodecs' zstd error, converted


def test_altered_contents_with_valid_checksums_fail_the_content_hash(store):
    """A valid chunk with other numbers, its size put into the manifest: the hash catches it."""
    name = "scalars/packing_fraction"
    g = zarr.open_group(str(store), mode="r+", zarr_format=3)
    g[name][0] = g[name][0] + 1e-3  # a new chunk with a valid CRC-32C
    size = chunk(store, name).stat().st_size
    rewrite_root(
        store, lambda m: m["attributes"]["manifest"]["arrays"][name].update(stored_bytes=size)
    )
    verify_store(store, data=False)  # the layout looks right
    with pytest.raises(CorruptStoreError, match="'scalars/packing_fraction': decoded contents"):
        read_scalars(store)


# ----------------------------------------------------------------------------------- manifest
def test_truncated_root_metadata_is_incomplete(store):
    text = (store / "zarr.json").read_text()
    cut = text.index('"manifest"') + 40
    (store / "zarr.json").write_text(text[:cut])
    with pytest.raises(IncompleteStoreError, match=r"e\.zarr.*unreadable"):
        read_attrs(store)
    assert not is_complete(store)


def test_removed_manifest_is_incomplete(store):
    rewrite_root(store, lambda m: m["attributes"].pop("manifest"))
    with pytest.raises(IncompleteStoreError, match="no manifest"):
        read_scalars(store)
    assert not is_complete(store)


def test_edited_attributes_or_manifest_are_corrupt(store):
    rewrite_root(store, lambda m: m["attributes"].update(config_seed=4))
    with pytest.raises(CorruptStoreError, match="root attributes"):
        read_attrs(store)


def test_edited_manifest_shape_is_corrupt(store):
    rewrite_root(store, lambda m: m["attributes"]["manifest"]["arrays"]["radii"].update(shape=[1]))
    with pytest.raises(CorruptStoreError, match=r"'radii': .*\['shape'\]"):
        read_ensemble(store)


def test_old_store_without_manifest_is_incomplete(tmp_path):
    g = zarr.open_group(str(tmp_path / "old.zarr"), mode="w", zarr_format=3)
    g.attrs.update({"schema": "isostatic.arrays", "schema_version": 1, "complete": True})
    g.create_array("x", data=np.arange(3.0))
    with pytest.raises(IncompleteStoreError, match="older version"):
        read_arrays(tmp_path / "old.zarr")


def test_manifest_records_every_array(store):
    manifest = verify_store(store)
    g = zarr.open_group(str(store), mode="r")
    names = []

    def walk(group, prefix=""):
        for name, arr in group.arrays():
            names.append(prefix + name)
            entry = manifest["arrays"][prefix + name]
            assert entry["shape"] == list(arr.shape) and entry["n_chunks"] >= 1
            assert entry["sha256"] == content_hash(arr[...])
        for name, sub in group.groups():
            walk(sub, f"{prefix}{name}/")

    walk(g)
    assert sorted(names) == sorted(manifest["arrays"])
    assert "manifest" not in read_attrs(store)


# ------------------------------------------------------------------------------ fill values
def test_writer_refuses_data_equal_to_a_fill_value(tmp_path):
    with pytest.raises(ValueError, match="'idx' holds -9223372036854775808"):
        write_arrays(tmp_path / "a.zarr", {"idx": np.array([0, INT_FILL])}, {})
    with pytest.raises(ValueError, match="'u' holds 18446744073709551615"):
        write_arrays(tmp_path / "a.zarr", {"u": np.array([2**64 - 1], dtype=np.uint64)}, {})
    with pytest.raises(ValueError, match="'s' holds the string fill"):
        write_arrays(tmp_path / "a.zarr", {"s": np.array(["ok", STRING_FILL])}, {})
    assert not list(tmp_path.iterdir())


def test_fill_values_and_codecs_in_the_metadata(store):
    g = zarr.open_group(str(store), mode="r")
    assert np.isnan(g["radii"].fill_value) and g["contacts"].fill_value == INT_FILL
    assert g["scalars/status"].fill_value == STRING_FILL
    codecs = json.loads((store / "radii" / "zarr.json").read_text())["codecs"]
    assert [c["name"] for c in codecs] == ["bytes", "zstd", "crc32c"]


def test_all_fill_chunks_are_written(tmp_path):
    path = write_arrays(
        tmp_path / "a.zarr", {"box": np.full((3, 2), np.nan), "flag": np.zeros(4, bool)}, {}
    )
    assert chunk(path, "box").stat().st_size > 0 and chunk(path, "flag").exists()
    arrays, _ = read_arrays(path)
    assert np.isnan(arrays["box"]).all() and not arrays["flag"].any()


# ------------------------------------------------------------------- Snakemake's timestamp file
def test_snakemake_timestamp_file_gives_no_warning(store):
    (store / ".snakemake_timestamp").touch()
    (store / "scalars" / ".snakemake_timestamp").touch()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        g = zarr.open_group(str(store), mode="r")
        members = dict(g.members(max_depth=None))
        g.tree()
        assert "scalars/status" in members and ".snakemake_timestamp" not in members
        verify_store(store)
        read_ensemble(store)
        read_scalars(store)
        read_arrays(store)


def test_plain_zarr_without_consolidated_metadata_would_warn(store):
    """Why the stores carry consolidated metadata."""
    (store / ".snakemake_timestamp").touch()
    g = zarr.open_group(str(store), mode="r", use_consolidated=False)
    with pytest.warns(UserWarning, match="snakemake_timestamp"):
        list(g.arrays())


# ------------------------------------------------------------------------------ rebuilding
def toy_builder(parameters, seed) -> ContactNetwork:
    from isostatic.seeding import as_generator

    return toy_network(int(parameters["n_beads"]), as_generator(seed))


def test_build_job_rebuilds_a_damaged_store(tmp_path):
    from isostatic.workflow.config import SweepPoint
    from isostatic.workflow.jobs.build import run_build_job

    point = SweepPoint("isotropic", {"alpha": 1.4, "n_beads": 20}, "isotropic/alpha1.4_N20")
    out, log = tmp_path / "p.zarr", tmp_path / "b.log"

    def build():
        return run_build_job(
            point, out, n_packs=3, seed=9, max_failure_rate=0.5, log_path=log, builder=toy_builder
        )

    build()
    before = read_ensemble(out)
    good = chunk(out, "positions").read_bytes()
    bad = bytearray(good)
    bad[len(bad) // 2] ^= 0x10
    chunk(out, "positions").write_bytes(bytes(bad))
    assert not is_complete(out)
    build()
    assert log.read_text().count("removing incomplete") == 1
    assert is_complete(out) and chunk(out, "positions").read_bytes() == good
    for a, b in zip(before, read_ensemble(out), strict=True):
        assert a.positions.tobytes() == b.positions.tobytes()
    build()  # intact now: skipped
    assert "skipping" in log.read_text().splitlines()[-1]


def test_command_line_check(store, tmp_path, capsys):
    assert main([str(tmp_path)]) == 0
    assert f"ok   {store}" in capsys.readouterr().out
    chunk(store, "radii").unlink()
    assert main([str(store), "--layout-only"]) == 1
    assert "BAD" in capsys.readouterr().out


# ------------------------------------------------------------- the schema document vs stores
def doc_table(heading: str, first_column: str) -> list[dict[str, str]]:
    """Rows of the schema document's table under ``heading`` (or ``heading (...)``) whose first
    column is ``first_column``."""
    tables: list[tuple[str, list[str], list[dict[str, str]]]] = []
    title, header = "", None
    for line in DOC.read_text().splitlines():
        if line.startswith("#"):
            title, header = line.lstrip("#").strip(), None
            continue
        if not line.startswith("|"):
            header = None
            continue
        cells = [c.strip().replace("\\|", "|") for c in re.split(r"(?<!\\)\|", line)[1:-1]]
        if header is None:
            header = cells
            tables.append((title, header, []))
        elif not set("".join(cells)) <= set("- "):
            tables[-1][2].append(dict(zip(header, cells, strict=True)))
    found = [
        rows
        for t, h, rows in tables
        if (t == heading or t.startswith(f"{heading} (")) and h[0] == first_column
    ]
    assert len(found) == 1, (heading, first_column, [(t, h[0]) for t, h, _ in tables])
    return found[0]


def unquote(cell: str) -> str:
    return cell.strip().strip("`")


def shape_matches(pattern: str, shape: tuple[int, ...], sizes: dict[str, int]) -> bool:
    """``"(sum N, 2)"`` against a shape; ``"(P,) or (P, k)"`` allows alternatives, k any."""
    for alternative in pattern.split(" or "):
        dims = [d.strip() for d in alternative.strip().strip("()").split(",") if d.strip()]
        if len(dims) != len(shape):
            continue
        ok = True
        for dim, n in zip(dims, shape, strict=True):
            if dim == "k":
                continue
            m = re.fullmatch(r"(sum N|sum n|\w+)(?:\s*\+\s*(\d+))?", dim)
            assert m, f"shape {pattern!r}: cannot read {dim!r}"
            base = m[1].replace("sum ", "sum")
            value = int(base) if base.isdigit() else sizes[base]
            ok &= value + int(m[2] or 0) == n
        if ok:
            return True
    return False


def store_arrays(path: Path) -> dict[str, tuple[str, tuple[int, ...]]]:
    entries = json.loads((path / "zarr.json").read_text())["attributes"]["manifest"]["arrays"]
    return {name: (e["dtype"], tuple(e["shape"])) for name, e in entries.items()}


def dims_match(pattern: str, name: str, dims: tuple[str, ...]) -> bool:
    """``"(pack,) or (pack, <name>_dim_1)"`` against an array's stored dimension names."""
    leaf = name.rsplit("/", 1)[-1]
    for alternative in pattern.split(" or "):
        want = [d.strip() for d in alternative.strip().strip("()").split(",") if d.strip()]
        if tuple(d.replace("<name>", leaf) for d in want) == dims:
            return True
    return False


def stored_dims(path: Path, name: str) -> tuple[str, ...]:
    return tuple(json.loads((path / name / "zarr.json").read_text())["dimension_names"])


def check_arrays_against(rows: list[dict[str, str]], path: Path, sizes: dict[str, int]) -> None:
    documented = {unquote(r["array"]): r for r in rows}
    stored = store_arrays(path)
    for name, (dtype, shape) in stored.items():
        row = documented.get(name) or documented.get(name.split("/")[0] + "/<name>")
        assert row is not None, f"{path.name}: array {name!r} is not documented"
        dtypes = {d.strip() for d in row["dtype"].split("/")}
        assert dtype in dtypes, (name, dtype, row["dtype"])
        assert shape_matches(row["shape"], shape, sizes), (name, shape, row["shape"])
        dims = stored_dims(path, name)
        assert dims_match(row["dims"], name, dims), (name, dims, row["dims"])
    for name, row in documented.items():
        # A row documented as "<families> stores only" is absent from the other stores.
        optional = "stores only" in row.get("meaning", "")
        if "<name>" not in name and not optional:
            assert name in stored, f"{path.name}: documented array {name!r} is not stored"


def has_type(value, documented: str) -> bool:
    number = isinstance(value, (int, float)) and not isinstance(value, bool)
    return {
        "str": isinstance(value, str),
        "int": isinstance(value, int) and not isinstance(value, bool),
        "float": number,
        "float or null": value is None or number,
        "bool": isinstance(value, bool),
        "object": isinstance(value, dict),
        "list": isinstance(value, list),
    }[documented]


def check_attrs_against(rows: list[dict[str, str]], path: Path) -> None:
    documented = {unquote(r["attribute"]): r["type"] for r in rows}
    attrs = json.loads((path / "zarr.json").read_text())["attributes"]
    for key, value in attrs.items():
        assert key in documented, f"{path.name}: attribute {key!r} is not documented"
        assert has_type(value, documented[key]), (key, value, documented[key])
    missing = sorted(set(documented) - set(attrs))
    assert not missing, f"{path.name}: documented attributes not stored: {missing}"


@pytest.fixture(scope="module")
def real_stores(tmp_path_factory) -> dict[str, Path]:
    """Ensemble stores of all three families and response stores, by the workflow's jobs."""
    from isostatic.forcing import ResponseSettings
    from isostatic.workflow.jobs.build import run_build_job
    from isostatic.workflow.jobs.respond import run_isotropic_job, run_response_job

    root = tmp_path_factory.mktemp("real")
    config = validate_config(
        {
            "seed": 5,
            "sweep": {
                "sequential": {"bidisperse_alpha": [1.4], "n_beads": [80]},
                "lattice": {"kind": ["kagome_vertical"], "n_beads": [60], "beta": [0.2]},
                "isotropic": {"alpha": [1.4], "n_beads": [32]},
            },
            "response": {"depth": 3.0},
        }
    )
    out = {}
    points = {p.family: p for p in sweep_points(config)}
    for family, point in points.items():
        path = root / f"{family}.zarr"
        run_build_job(point, path, n_packs=2, seed=5, max_failure_rate=1.0)
        (path / ".snakemake_timestamp").touch()  # as Snakemake leaves it
        out[family] = path
    for family in ("sequential", "lattice"):
        out[f"response_{family}"] = run_response_job(
            points[family],
            out[family],
            root / f"response_{family}.zarr",
            settings=ResponseSettings.from_config(config, family),
            seed=5,
            max_failure_rate=1.0,
        )
    floor, _ = run_isotropic_job(
        points["isotropic"],
        out["isotropic"],
        {"floor": root / "iso_floor.zarr", "ceiling": root / "iso_ceiling.zarr"},
        settings=ResponseSettings.from_config(config, "isotropic"),
        seed=5,
        max_failure_rate=1.0,
    )
    out["response_isotropic_floor"] = floor
    return out


@pytest.mark.parametrize("family", ["sequential", "lattice", "isotropic"])
def test_doc_tables_match_real_ensemble_stores(real_stores, family):
    path = real_stores[family]
    attrs = read_attrs(path)
    g = zarr.open_group(str(path), mode="r")
    sizes = {
        "P": attrs["n_packs"],
        "sumN": int(g["bead_offsets"][-1]),
        "sumn": int(g["contact_offsets"][-1]),
    }
    check_arrays_against(doc_table("Ensemble stores", "array"), path, sizes)
    check_attrs_against(doc_table("Root attributes", "attribute"), path)
    assert attrs["schema"] == "isostatic.workflow.jobs.build" and attrs["family"] == family
    # status by family, exactly as documented
    by_family = {
        unquote(r["family"]): r["`scalars/status`"] for r in doc_table("Ensemble stores", "family")
    }
    scalars = read_scalars(path)
    assert attrs["n_packs"] >= 1
    assert set(scalars["status"].tolist()) == {unquote(by_family[family]).strip('"')}
    assert set(scalars["reason"].tolist()) == {""}  # documented: empty for stored packs
    # every scalars/timings array carries the documented attributes
    for name in store_arrays(path):
        if name.startswith(("scalars/", "timings/")):
            a = dict(g[name].attrs)
            assert a["source"] in ("info", "extra", "info_json") and "missing_packs" in a, name
    if family == "lattice":
        assert g["scalars/status"].attrs["missing_packs"] == list(range(attrs["n_packs"]))
    verify_store(path)


@pytest.mark.parametrize("which", ["sequential", "lattice", "isotropic_floor"])
def test_doc_tables_match_real_response_stores(real_stores, which):
    path = real_stores[f"response_{which}"]
    arrays, attrs = read_arrays(path)
    sizes = {
        "R": attrs["n_realisations"],
        "F": attrs["n_failed"],
        "nbins": arrays["bin_centres"].size,
        "D": arrays["depths"].size if "depths" in arrays else 0,
    }
    check_arrays_against(doc_table("Response stores", "array"), path, sizes)
    check_attrs_against(doc_table("Root attributes of response stores", "attribute"), path)
    assert attrs["schema"] == "isostatic.responses"
    assert set(arrays["status"].tolist()) <= {"ok"}
    assert attrs["n_attempted"] == attrs["n_realisations"] + attrs["n_failed"]


@pytest.mark.parametrize(
    "which",
    ["sequential", "lattice", "isotropic", "response_sequential", "response_isotropic_floor"],
)
def test_xarray_opens_every_real_store_with_labelled_dims(real_stores, which):
    """xarray (no isostatic code) opens the real stores: dims, coordinates, units, subgroups."""
    import xarray as xr

    path = real_stores[which]
    ds = xr.open_zarr(path)
    tree = xr.open_datatree(path, engine="zarr")
    if which.startswith("response"):
        arrays, attrs = read_arrays(path)
        r, nbins = attrs["n_realisations"], arrays["bin_centres"].size
        assert ds.profiles.dims == ("realisation", "bin_centres", "component")
        assert ds.sizes["realisation"] == r and ds.sizes["bin_centres"] == nbins
        assert "pack_index" in ds.coords and "bin_centres" in ds.indexes
        np.testing.assert_array_equal(ds.pack_index.values, arrays["pack_index"])
        np.testing.assert_array_equal(ds.profiles.values, arrays["profiles"])
        assert ds.bin_centres.attrs["units"] == "mean bead diameters"
        assert ds.profiles.attrs["units"] == "unit applied force per mean bead diameter"
        failures = xr.open_zarr(path, group="failures", consolidated=True)
        assert (
            set(failures.dims) <= {"failure"}
            and failures.sizes.get("failure", 0) == (attrs["n_failed"])
        )
        assert set(tree.children) == {"failures"}
    else:
        attrs = read_attrs(path)
        networks = read_ensemble(path)
        assert ds.positions.dims == ("bead", "xy") and ds.box.dims == ("pack", "xy")
        assert ds.sizes["bead"] == sum(n.n_beads for n in networks)
        assert ds.sizes["contact"] == sum(n.n_contacts for n in networks)
        assert ds.sizes["pack"] == attrs["n_packs"] == len(networks)
        assert ds.positions.attrs["units"] == "mean bead diameters"
        scalars = xr.open_zarr(path, group="scalars")
        np.testing.assert_array_equal(ds.pack.values, scalars.pack_index.values)
        assert scalars.seed_entropy.dims == ("pack", "entropy_word")
        assert tree["scalars"].ds.sizes["pack"] == len(networks)
        assert {"scalars"} <= set(tree.children)
        p = len(networks) - 1
        bo = ds.bead_offsets.values
        np.testing.assert_array_equal(ds.positions.values[bo[p] : bo[p + 1]], networks[p].positions)
    assert ds.attrs["identity"]["point_id"] == attrs["point_id"]
