"""Every store kind opens with xarray (labelled dims, coordinates, units), and the public readers
of :mod:`isostatic.workflow.readers` return what they document.

Ensemble and response stores written by the real jobs are opened in
``test_store_integrity.py::test_xarray_opens_every_real_store_with_labelled_dims``; here each
writer is fed small known data so that the values can be checked exactly."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr
import zarr
from test_store_integrity import check_arrays_against, doc_table

from isostatic.network import ContactNetwork
from isostatic.observables.realisations import PackResponses
from isostatic.workflow import readers
from isostatic.workflow.identity import StoreIdentityError
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.stores import (
    NULL_STRESS_SCHEMA,
    RESPONSE_SCHEMA,
    CorruptStoreError,
    array_layout,
    write_arrays,
    write_ensemble,
    write_responses,
)

ATTRS = {"family": "toy", "parameters": {"n": 3}, "config_seed": 4, "point_id": "toy/n3"}
NBINS, DEPTHS = 4, np.array([2.0, 4.0])


def chain(n: int, shift: float) -> ContactNetwork:
    return ContactNetwork(
        positions=[[i + shift, 0.5 * i] for i in range(n)],
        radii=np.full(n, 0.5),
        contacts=[[i, i + 1] for i in range(n - 1)],
        box=(10.0, 10.0) if n % 2 else None,
        info={"status": "ok", "phi": 0.1 * n, "build_time": 0.25},
    )


def pack_responses(pack: int, statuses: tuple[str, ...]) -> PackResponses:
    k = len(statuses)
    rng = np.random.default_rng(pack)
    return PackResponses(
        pack_index=pack,
        forcing_bead=np.arange(k, dtype=np.int64) + 1,
        forcing_position=rng.uniform(size=(k, 2)),
        status=statuses,
        reason=tuple("" if s == "ok" else "no balance" for s in statuses),
        method=("lu",) * k,
        profiles=rng.normal(size=(k, NBINS, 2)),
        bin_edges=np.linspace(-2.0, 2.0, NBINS + 1),
        residual=np.full(k, 1e-14),
        max_abs_force=np.full(k, 2.0),
        backward_error=np.full(k, 1e-16),
        condition_estimate=np.full(k, 10.0),
        cluster_beads=np.ones(k, dtype=np.int64),
        integral=rng.normal(size=(k, 2)),
        bin_width=1.0,
        seconds=0.0,
        depth_profiles=rng.normal(size=(k, DEPTHS.size, NBINS, 2)),
        depths=DEPTHS,
        point_projection=np.zeros(k),
        floppy_mode_count=0,
    )


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    root = tmp_path_factory.mktemp("xr")
    nets = [chain(3, 0.0), chain(4, 1.0), chain(5, 2.0)]
    ensemble = write_ensemble(
        root / "e.zarr",
        nets,
        attrs=ATTRS,
        scalars={
            "pack_index": np.array([0, 2, 3], dtype=np.int64),
            "seed_entropy": np.ones((3, 9), dtype=np.uint64),
        },
    )
    results = [pack_responses(0, ("ok", "ok", "unreachable")), pack_responses(2, ("ok", "ok"))]
    responses = write_responses(root / "r.zarr", results, {**ATTRS, "depth": 3.0})
    ny, nx = 3, 5
    maps = {}
    for name in ("isotropic_ceiling", "sequential_ceiling", "elastic_strip"):
        maps[f"{name}/x"] = np.linspace(-2.0, 2.0, nx)
        maps[f"{name}/y"] = np.linspace(0.0, 1.0, ny)
        maps[f"{name}/sigma"] = np.arange(ny * nx * 4, dtype=np.float64).reshape(ny, nx, 2, 2)
        maps[f"{name}/count"] = np.full((ny, nx), 7, dtype=np.int64)
    stress = write_arrays(
        root / "maps.zarr", maps, {"config_seed": 4}, schema=NULL_STRESS_SCHEMA
    )
    generic = write_arrays(
        root / "g.zarr",
        {"grid/values": np.ones((2, 3)), "rows": [np.zeros((2, 2)), np.ones((1, 2))]},
        {"note": "generic"},
        dims={"grid/values": ("a", "b")},
    )
    return {
        "ensemble": (ensemble, nets),
        "responses": (responses, results),
        "stress": (stress, maps),
        "generic": (generic, None),
    }


def test_every_array_of_every_store_has_dimension_names(stores):
    for path, _ in stores.values():
        g = zarr.open_group(str(path), mode="r")
        for name, array in g.members(max_depth=None):
            if isinstance(array, zarr.Array):
                dims = array.metadata.dimension_names
                assert dims is not None and len(dims) == array.ndim, (path.name, name)
                assert all(isinstance(d, str) and d for d in dims), (path.name, name)


def test_ensemble_store_in_xarray(stores):
    path, nets = stores["ensemble"]
    ds = xr.open_zarr(path)
    assert dict(ds.sizes) == {
        "pack": 3, "pack_boundary": 4, "bead": 12, "contact": 9, "xy": 2, "end": 2
    }  # fmt: skip
    assert ds.pack.values.tolist() == [0, 2, 3] and "pack" in ds.indexes
    assert ds.radii.attrs["units"] == "mean bead diameters"
    np.testing.assert_array_equal(ds.positions.values[3:7], nets[1].positions)
    assert np.isnan(ds.box.sel(pack=2).values).all()  # chain(4) has no box
    assert ds.box.sel(pack=3).values.tolist() == [10.0, 10.0]
    timings = xr.open_zarr(path, group="timings")
    assert timings.build_time.dims == ("pack",) and timings.build_time.attrs["units"] == "s"
    assert timings.build_time.dtype == np.float64  # "s" is not decoded as a timedelta
    scalars = xr.open_zarr(path, group="scalars")
    np.testing.assert_allclose(scalars.phi.values, [0.3, 0.4, 0.5])
    assert scalars.status.values.tolist() == ["ok"] * 3


def test_response_store_in_xarray(stores):
    path, results = stores["responses"]
    ds = xr.open_zarr(path)
    assert ds.profiles.dims == ("realisation", "bin_centres", "component")
    assert ds.depth_profiles.dims == ("realisation", "depths", "bin_centres", "component")
    assert dict(ds.sizes) == {
        "realisation": 4, "bin_centres": NBINS, "bin_edges": NBINS + 1, "component": 2,
        "depths": 2, "xy": 2,
    }  # fmt: skip
    assert ds.pack_index.values.tolist() == [0, 0, 2, 2] and "pack_index" in ds.coords
    np.testing.assert_allclose(ds.bin_centres.values, [-1.5, -0.5, 0.5, 1.5])
    ok = np.concatenate([results[0].profiles[:2], results[1].profiles])
    np.testing.assert_array_equal(ds.profiles.values, ok)
    np.testing.assert_array_equal(
        ds.depth_profiles.sel(depths=4.0).values,
        np.concatenate([results[0].depth_profiles[:2, 1], results[1].depth_profiles[:, 1]]),
    )
    fails = xr.open_zarr(path, group="failures")
    assert fails.status.dims == ("failure",) and fails.status.values.tolist() == ["unreachable"]
    assert fails.pack_index.values.tolist() == [0] and "pack_index" in fails.coords


def test_null_stress_map_store_in_xarray_and_as_documented(stores):
    path, maps = stores["stress"]
    tree = xr.open_datatree(path, engine="zarr")
    assert set(tree.children) == {"isotropic_ceiling", "sequential_ceiling", "elastic_strip"}
    node = tree["isotropic_ceiling"].ds
    assert node.sigma.dims == ("y", "x", "i", "j") and node["count"].dims == ("y", "x")
    assert set(node.indexes) == {"x", "y"} and node.x.attrs["units"] == "mean bead diameters"
    assert (
        float(node.sigma.sel(x=2.0, y=0.0, i=0, j=1)) == maps["isotropic_ceiling/sigma"][0, 4, 0, 1]
    )
    rows = [
        {**r, "array": r["array"].replace("<map>", name)}
        for name in ("isotropic_ceiling", "sequential_ceiling", "elastic_strip")
        for r in doc_table("Null-stress map stores", "array")
    ]
    check_arrays_against(rows, path, {"nx": 5, "ny": 3})


def test_generic_store_gets_generic_or_given_dims(stores):
    path, _ = stores["generic"]
    assert dict(xr.open_zarr(path).sizes) == {
        "rows_dim_0": 3, "rows_dim_1": 2, "rows_offsets_dim_0": 3
    }  # fmt: skip
    assert xr.open_zarr(path, group="grid")["values"].dims == ("a", "b")
    assert array_layout("isostatic.arrays", "x/y", 2)[0] == ("y_dim_0", "y_dim_1")
    with pytest.raises(ValueError, match="axes"):
        write_arrays(path.with_name("bad.zarr"), {"a": np.ones(2)}, {}, dims={"a": ("p", "q")})
    with pytest.raises(ValueError, match="must have 3 axes"):
        array_layout(RESPONSE_SCHEMA, "profiles", 2)


# ------------------------------------------------------------------------------ readers
def test_open_ensemble_and_its_tree(stores):
    path, nets = stores["ensemble"]
    back = readers.open_ensemble(path, expect={"point_id": "toy/n3"})
    assert [n.n_beads for n in back] == [3, 4, 5]
    np.testing.assert_array_equal(back[2].positions, nets[2].positions)
    tree = readers.open_ensemble_tree(path)
    assert tree["scalars"].ds.seed_entropy.dims == ("pack", "entropy_word")
    assert tree["scalars"].ds.pack.values.tolist() == [0, 2, 3]  # inherited from the root
    assert tree.ds.positions.attrs["units"] == "mean bead diameters"
    assert "manifest" not in tree.ds.attrs and tree.ds.attrs["identity"]["point_id"] == "toy/n3"
    with pytest.raises(StoreIdentityError, match="point_id"):
        readers.open_ensemble(path, expect={"point_id": "toy/n4"})
    with pytest.raises(ValueError, match=r"not 'isostatic\.responses'"):
        readers.open_responses(path)


def test_open_responses_and_failures(stores):
    path, results = stores["responses"]
    ds = readers.open_responses(path, expect={"config_seed": 4})
    assert isinstance(ds.profiles.data, np.ndarray)  # loaded, not lazy
    assert ds.profiles.dims == ("realisation", "bin_centres", "component")
    assert ds.pack_index.values.tolist() == [0, 0, 2, 2]
    mean = ds.profiles.mean("realisation").sel(component=1)
    ok = np.concatenate([results[0].profiles[:2], results[1].profiles])
    np.testing.assert_allclose(mean.values, ok[:, :, 1].mean(axis=0))
    assert ds.attrs["depth"] == 3.0 and ds.attrs["n_failed"] == 1
    assert "coordinates" not in ds.profiles.attrs and ds.profiles.attrs["units"]
    xr.testing.assert_equal(ds.profiles, xr.open_zarr(path).profiles.load())
    fails = readers.open_response_failures(path)
    assert fails.reason.values.tolist() == ["no balance"] and fails.pack_index.values[0] == 0


def test_open_stress_maps_and_open_store(stores):
    path, maps = stores["stress"]
    tree = readers.open_stress_maps(path)
    np.testing.assert_array_equal(
        tree["elastic_strip"].ds.sigma.values, maps["elastic_strip/sigma"]
    )
    assert tree["sequential_ceiling"].ds["count"].values.sum() == 7 * 15
    generic = readers.open_store(stores["generic"][0])
    assert generic["grid"].ds["values"].dims == ("a", "b")


def test_readers_refuse_a_damaged_store(tmp_path):
    path = write_arrays(tmp_path / "s.zarr", {"a": np.arange(5.0)}, {}, schema=RESPONSE_SCHEMA)
    chunk = next(p for p in (path / "a" / "c").rglob("*") if p.is_file())
    chunk.unlink()
    with pytest.raises(CorruptStoreError, match="'a'"):
        readers.open_responses(path)
    assert np.isnan(xr.open_zarr(path).a.values).all()  # plain xarray: the fill value, NaN


def test_open_table_and_open_result(tmp_path):
    csv = tmp_path / "t.csv"
    csv.write_text("point_id,phi,angle_deg\nsequential/a,0.8,39.1\nsequential/b,,41.0\n")
    table = readers.open_table(csv)
    assert table.columns.tolist() == ["point_id", "phi", "angle_deg"]
    assert table.angle_deg.tolist() == [39.1, 41.0] and np.isnan(table.phi[1])
    tsv = tmp_path / "b.tsv"
    tsv.write_text("s\tmax_rss\n1.5\t100\n")
    assert readers.open_table(tsv).max_rss.tolist() == [100]
    result = tmp_path / "r.json"
    write_json_atomic(result, {"slope": -0.5}, identity={"point_id": "a/b"})
    assert readers.open_result(result, expect={"point_id": "a/b"})["slope"] == -0.5
    with pytest.raises(StoreIdentityError):
        readers.open_result(result, expect={"point_id": "a/c"})
    assert json.loads(result.read_text())["identity"] == {"point_id": "a/b"}
