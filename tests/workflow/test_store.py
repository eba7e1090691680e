"""Ensemble stores: exact round trips, plain-zarr readability, atomic writes, stable bytes."""

from __future__ import annotations

import json
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import zarr
from scipy.spatial import Delaunay

from isostatic.network import ContactNetwork
from isostatic.workflow.stores import (
    IncompleteStoreError,
    csr_concatenate,
    csr_split,
    is_complete,
    read_arrays,
    read_attrs,
    read_ensemble,
    read_scalars,
    write_arrays,
    write_ensemble,
)

DOC = Path(__file__).resolve().parents[2] / "docs" / "store_schema.md"
ATTRS = {"family": "toy", "parameters": {"alpha": 1.4, "n_beads": 12}, "config_seed": 2012}


def toy_network(n_beads: int, seed: int, *, periodic: bool = False) -> ContactNetwork:
    """Random points joined by their Delaunay edges; radii scaled to mean diameter 1."""
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0.0, 6.0, size=(n_beads, 2))
    tri = Delaunay(pts)
    edges = set()
    for simplex in tri.simplices:
        for a in range(3):
            i, j = sorted((int(simplex[a]), int(simplex[(a + 1) % 3])))
            edges.add((i, j))
    contacts = np.array(sorted(edges), dtype=np.int64)
    radii = rng.uniform(0.5, 1.0, n_beads)
    radii /= 2.0 * radii.mean()
    fixed = pts[:, 1] < 1.0
    end_active = rng.random(contacts.shape) > 0.1
    return ContactNetwork(
        positions=pts,
        radii=radii,
        contacts=contacts,
        box=(6.0, 6.0) if periodic else None,
        periodic=(periodic, False),
        fixed=fixed,
        end_active=end_active,
        info={
            "status": "isostatic",
            "phi": float(rng.uniform(0.8, 0.85)),
            "n_rattlers": int(rng.integers(0, 5)),
            "converged": bool(seed % 2),
            "history": [1, 2, seed],
            "build_time_s": 0.25 * seed,
        },
    )


@pytest.fixture
def networks() -> list[ContactNetwork]:
    nets = [toy_network(8 + 3 * k, seed=k, periodic=k % 2 == 1) for k in range(5)]
    single = ContactNetwork(
        positions=[[0.5, 0.5]],
        radii=[0.5],
        contacts=np.zeros((0, 2), np.int64),
        info={"status": "failed", "reason": "no contacts", "phi": 0.1},
    )
    return [*nets, single]


def assert_same_network(a: ContactNetwork, b: ContactNetwork) -> None:
    for field in ("positions", "radii", "contacts", "fixed", "end_active"):
        x, y = getattr(a, field), getattr(b, field)
        assert x.dtype == y.dtype and x.shape == y.shape, field
        assert x.tobytes() == y.tobytes(), field
    assert a.box == b.box
    assert a.periodic == b.periodic


def test_round_trip_is_exact(tmp_path, networks):
    path = write_ensemble(tmp_path / "e.zarr", networks, attrs=ATTRS)
    back = read_ensemble(path)
    assert len(back) == len(networks)
    for a, b in zip(networks, back, strict=True):
        assert_same_network(a, b)
        expected = dict(a.info)
        expected.setdefault("reason", "")
        # lists come back from JSON; scalars with their Python types
        assert dict(b.info) == expected
        for key in ("phi", "n_rattlers", "converged"):
            if key in b.info:
                assert type(b.info[key]) is type(a.info[key])


def test_scalars_and_attrs(tmp_path, networks):
    entropy = np.arange(len(networks) * 9, dtype=np.uint64).reshape(-1, 9) + np.uint64(2**63)
    path = write_ensemble(
        tmp_path / "e.zarr",
        networks,
        attrs=ATTRS,
        scalars={"seed_entropy": entropy, "pack_index": np.arange(len(networks))},
    )
    s = read_scalars(path)
    assert s["status"].tolist() == ["isostatic"] * 5 + ["failed"]
    assert s["reason"].tolist() == [""] * 5 + ["no contacts"]
    assert s["phi"].dtype == np.float64
    np.testing.assert_array_equal(s["phi"], [n.info["phi"] for n in networks])
    assert s["n_rattlers"].dtype == np.float64  # missing in the last pack: float with NaN
    assert np.isnan(s["n_rattlers"][-1])
    assert s["build_time_s"].tolist()[:5] == [0.0, 0.25, 0.5, 0.75, 1.0]
    g = zarr.open_group(str(path), mode="r")
    assert "build_time_s" in g["timings"] and "build_time_s" not in g["scalars"]
    assert s["seed_entropy"].dtype == np.uint64
    np.testing.assert_array_equal(s["seed_entropy"], entropy)
    attrs = read_attrs(path)
    assert attrs["complete"] is True
    assert attrs["schema"] == "isostatic.workflow.jobs.build" and attrs["schema_version"] == 1
    assert attrs["n_packs"] == len(networks)
    assert attrs["family"] == "toy" and attrs["config_seed"] == 2012
    assert attrs["parameters"] == ATTRS["parameters"]
    assert attrs["units"]["length"] == "mean bead diameter"
    for key in ("created", "package_version"):
        assert key in attrs


def test_plain_zarr_reads_pack_three(tmp_path, networks):
    """A user with only zarr rebuilds pack 3 from the documented arrays."""
    path = write_ensemble(tmp_path / "e.zarr", networks, attrs=ATTRS)
    g = zarr.open_group(str(path), mode="r")
    assert g.attrs["complete"] is True
    bo = g["bead_offsets"][...]
    co = g["contact_offsets"][...]
    assert bo.dtype == np.int64 and bo.shape == (len(networks) + 1,)
    positions = g["positions"][bo[3] : bo[4]]
    contacts = g["contacts"][co[3] : co[4]]
    np.testing.assert_array_equal(positions, networks[3].positions)
    np.testing.assert_array_equal(contacts, networks[3].contacts)
    np.testing.assert_array_equal(g["radii"][bo[3] : bo[4]], networks[3].radii)
    np.testing.assert_array_equal(g["box"][3], networks[3].box)
    assert np.isnan(g["box"][2]).all()  # pack 2 has no box
    assert g["periodic"][3].tolist() == [True, False]
    assert str(g["scalars/status"][3]) == "isostatic"
    # pack-local indices: the largest index is below the pack's bead count
    assert contacts.max() < bo[4] - bo[3]
    expected = {
        "positions": ("float64", 2),
        "radii": ("float64", 1),
        "fixed": ("bool", 1),
        "contacts": ("int64", 2),
        "end_active": ("bool", 2),
        "box": ("float64", 2),
        "periodic": ("bool", 2),
        "contact_offsets": ("int64", 1),
    }
    for name, (dtype, ndim) in expected.items():
        assert str(g[name].dtype) == dtype and g[name].ndim == ndim, name


def test_schema_document_names_every_array_and_attribute(tmp_path, networks):
    text = DOC.read_text()
    path = write_ensemble(tmp_path / "e.zarr", networks, attrs=ATTRS)
    g = zarr.open_group(str(path), mode="r")
    for name in g.array_keys():
        assert f"`{name}`" in text, name
    for name in ("status", "reason", "pack_index", "seed_entropy", "info_json"):
        assert f"`scalars/{name}`" in text, name
    for key in g.attrs:
        assert f"`{key}`" in text, key


def test_empty_ensemble(tmp_path):
    path = write_ensemble(tmp_path / "e.zarr", [], attrs=ATTRS)
    assert read_ensemble(path) == []
    assert read_attrs(path)["n_packs"] == 0
    assert read_scalars(path)["status"].shape == (0,)


def _store_files(path: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()
    }


def test_identical_input_gives_identical_bytes(tmp_path, networks):
    a = _store_files(write_ensemble(tmp_path / "a.zarr", networks, attrs=ATTRS))
    b = _store_files(write_ensemble(tmp_path / "b.zarr", networks, attrs=ATTRS))
    assert a.keys() == b.keys()
    for name in a:
        if name == "zarr.json":  # root metadata holds the creation time
            ma, mb = json.loads(a[name]), json.loads(b[name])
            ma["attributes"].pop("created")
            mb["attributes"].pop("created")
            assert ma == mb
        else:
            assert a[name] == b[name], name


def test_existing_store_is_not_overwritten_unless_asked(tmp_path, networks):
    path = write_ensemble(tmp_path / "e.zarr", networks[:2], attrs=ATTRS)
    with pytest.raises(FileExistsError, match=r"e\.zarr"):
        write_ensemble(path, networks, attrs=ATTRS)
    assert len(read_ensemble(path)) == 2
    write_ensemble(path, networks, attrs=ATTRS, overwrite=True)
    assert len(read_ensemble(path)) == len(networks)
    assert [p.name for p in tmp_path.iterdir()] == ["e.zarr"]


def test_failed_write_leaves_nothing(tmp_path, networks, monkeypatch):
    import isostatic.workflow.stores._write as store

    calls = []
    real = store._write_one

    def failing(group, name, data, attrs, *dims):
        calls.append(name)
        if len(calls) == 4:
            raise OSError("disk full (simulated)")
        real(group, name, data, attrs, *dims)

    monkeypatch.setattr(store, "_write_one", failing)
    with pytest.raises(OSError, match="simulated"):
        write_ensemble(tmp_path / "e.zarr", networks, attrs=ATTRS)
    assert list(tmp_path.iterdir()) == []


CRASH = textwrap.dedent(
    """
    import os, sys
    import numpy as np
    import isostatic.workflow.stores._write as store
    from isostatic.network import ContactNetwork

    real = store._write_one
    calls = []

    def crashing(group, name, data, attrs, *dims):
        calls.append(name)
        if len(calls) == 5:
            os._exit(17)  # a hard crash: no cleanup runs
        real(group, name, data, attrs, *dims)

    store._write_one = crashing
    nets = [
        ContactNetwork(positions=[[0, 0], [1, 0]], radii=[0.5, 0.5], contacts=[[0, 1]],
                       info={"status": "isostatic"})
        for _ in range(4)
    ]
    from isostatic.workflow.stores import write_ensemble

    write_ensemble(sys.argv[1], nets,
                         attrs={"family": "toy", "parameters": {}, "config_seed": 1})
    """
)


def test_crash_mid_write_leaves_no_complete_store(tmp_path, networks):
    final = tmp_path / "point.zarr"
    proc = subprocess.run([sys.executable, "-c", CRASH, str(final)], check=False)
    assert proc.returncode == 17
    assert not final.exists()
    assert not is_complete(final)
    # The crashed writer's lock file stays (its flock died with it) beside the partial write.
    partial = sorted(p.name for p in tmp_path.iterdir() if p.name != ".point.zarr.lock")
    assert (tmp_path / ".point.zarr.lock").is_file()
    assert len(partial) == 1 and re.fullmatch(r"\.point\.zarr\.partial-[0-9a-f]+", partial[0])
    assert not is_complete(tmp_path / partial[0])  # the marker is written last
    with pytest.raises(IncompleteStoreError):
        read_ensemble(final)
    # Re-running completes and clears the crashed attempt.
    write_ensemble(final, networks, attrs=ATTRS)
    assert is_complete(final)
    assert [p.name for p in tmp_path.iterdir()] == ["point.zarr"]
    assert len(read_ensemble(final)) == len(networks)


def test_incomplete_store_is_refused(tmp_path):
    g = zarr.open_group(str(tmp_path / "x.zarr"), mode="w", zarr_format=3)
    g.attrs["schema"] = "isostatic.workflow.jobs.build"
    assert not is_complete(tmp_path / "x.zarr")
    with pytest.raises(IncompleteStoreError, match=r"x\.zarr"):
        read_attrs(tmp_path / "x.zarr")


def test_bad_attrs_rejected_before_work(tmp_path, networks):
    with pytest.raises(ValueError, match="config_seed"):
        write_ensemble(tmp_path / "e.zarr", networks, attrs={"family": "toy", "parameters": {}})
    with pytest.raises(ValueError, match=r"attrs\.parameters\.alpha = nan"):
        write_ensemble(
            tmp_path / "e.zarr",
            networks,
            attrs={**ATTRS, "parameters": {"alpha": float("nan")}},
        )
    with pytest.raises(ValueError, match="seed_entropy"):
        write_ensemble(
            tmp_path / "e.zarr", networks, attrs=ATTRS, scalars={"seed_entropy": np.zeros(2)}
        )
    assert list(tmp_path.iterdir()) == []


def test_write_arrays_ragged_round_trip(tmp_path):
    rng = np.random.default_rng(0)
    profiles = [rng.normal(size=(k, 3)) for k in (4, 0, 7)]
    arrays = {
        "profile": profiles,
        "edges": np.linspace(-5, 5, 21),
        "meta/status": np.array(["ok", "inconsistent", "ok"]),
    }
    path = write_arrays(tmp_path / "r.zarr", arrays, {"experiment": "floor"})
    out, attrs = read_arrays(path)
    assert attrs["ragged"] == ["profile"] and attrs["experiment"] == "floor"
    assert attrs["schema"] == "isostatic.arrays"
    assert len(out["profile"]) == 3
    for a, b in zip(profiles, out["profile"], strict=True):
        assert a.tobytes() == b.tobytes() and b.shape == a.shape
    np.testing.assert_array_equal(out["edges"], arrays["edges"])
    assert out["meta/status"].tolist() == ["ok", "inconsistent", "ok"]
    g = zarr.open_group(str(path), mode="r")
    assert g["profile_offsets"][...].tolist() == [0, 4, 4, 11]
    with pytest.raises(ValueError, match="reserved"):
        write_arrays(tmp_path / "s.zarr", {}, {"complete": True})


def test_csr_helpers():
    items = [np.arange(3), np.arange(0), np.arange(2) + 10]
    data, offsets = csr_concatenate(items)
    assert offsets.tolist() == [0, 3, 3, 5] and offsets.dtype == np.int64
    assert [x.tolist() for x in csr_split(data, offsets)] == [[0, 1, 2], [], [10, 11]]
    with pytest.raises(ValueError, match="trailing shape"):
        csr_concatenate([np.zeros((2, 2)), np.zeros((2, 3))])


# ------------------------------------------------------------------------- two writers (28.12)
HOLD = textwrap.dedent(
    """
    import sys, time
    import isostatic.workflow.stores._write as store

    real = store._write_one
    calls = []

    def slow(group, name, data, attrs, *dims):
        calls.append(name)
        if len(calls) == 2:
            print("writing", flush=True)
            time.sleep(float(sys.argv[2]))
        real(group, name, data, attrs, *dims)

    store._write_one = slow
    store.write_arrays(sys.argv[1], {"a": [1.0, 2.0], "b": [3, 4]}, {"who": "first"})
    """
)


def test_second_writer_fails_naming_the_first_and_the_first_wins(tmp_path):
    import os
    import socket

    from isostatic.workflow.stores import StoreLockedError

    final = tmp_path / "s.zarr"
    first = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(final), "20"], stdout=subprocess.PIPE, text=True
    )
    try:
        assert first.stdout.readline().strip() == "writing"  # it holds the lock now
        with pytest.raises(StoreLockedError) as err:
            write_arrays(final, {"a": np.zeros(3)}, {"who": "second"}, overwrite=True)
        message = str(err.value)
        assert str(final) in message and f"pid {first.pid}" in message
        assert socket.gethostname() in message
        assert err.value.holder["pid"] == first.pid and err.value.path == str(final)
        assert not final.exists()  # the second writer wrote nothing
    finally:
        first.terminate()
        first.wait(timeout=60)
        first.stdout.close()
    # The first writer was killed mid-write: its lock died with it, the next writer proceeds.
    assert (tmp_path / ".s.zarr.lock").exists() and not final.exists()
    write_arrays(final, {"a": np.arange(3.0)}, {"who": "third"})
    arrays, attrs = read_arrays(final)
    assert attrs["who"] == "third" and arrays["a"].tolist() == [0.0, 1.0, 2.0]
    assert sorted(os.listdir(tmp_path)) == ["s.zarr"]


def test_a_finished_writer_releases_the_lock(tmp_path, networks):
    path = write_ensemble(tmp_path / "e.zarr", networks[:2], attrs=ATTRS)
    write_ensemble(path, networks, attrs=ATTRS, overwrite=True)  # no stale lock in the way
    assert len(read_ensemble(path)) == len(networks)
    assert [p.name for p in tmp_path.iterdir()] == ["e.zarr"]


SWAP_CRASH = textwrap.dedent(
    """
    import os, sys
    import isostatic.workflow.stores._write as store

    real = os.replace

    def crashing(src, dst, **kwargs):
        real(src, dst, **kwargs)
        if ".old-" in str(dst):
            os._exit(23)  # between the two renames: old store moved aside, new not in place

    store.os.replace = crashing
    store.write_arrays(sys.argv[1], {"a": [9.0, 9.0, 9.0]}, {"who": "new"}, overwrite=True)
    """
)


def test_crash_between_the_two_renames_is_detected_and_restored(tmp_path):
    from isostatic.workflow.stores import main, recover_store

    final = tmp_path / "s.zarr"
    write_arrays(final, {"a": np.array([1.0, 2.0])}, {"who": "old"})
    proc = subprocess.run([sys.executable, "-c", SWAP_CRASH, str(final)], check=False)
    assert proc.returncode == 23
    hidden = [p for p in tmp_path.iterdir() if ".old-" in p.name]
    assert not final.exists() and len(hidden) == 1
    # Every reader says where the previous store is, instead of "missing".
    with pytest.raises(IncompleteStoreError, match=r"previous complete store survives") as err:
        read_arrays(final)
    assert str(hidden[0]) in str(err.value) and "--recover" in str(err.value)
    assert not is_complete(final)
    # The checker's --recover (like the next write) puts it back, complete and unchanged.
    assert main(["--recover", str(final)]) == 0
    arrays, attrs = read_arrays(final)
    assert attrs["who"] == "old" and arrays["a"].tolist() == [1.0, 2.0]
    assert recover_store(final) is None  # nothing left to restore


def test_next_write_restores_the_previous_store_first(tmp_path):
    final = tmp_path / "s.zarr"
    write_arrays(final, {"a": np.array([1.0, 2.0])}, {"who": "old"})
    proc = subprocess.run([sys.executable, "-c", SWAP_CRASH, str(final)], check=False)
    assert proc.returncode == 23 and not final.exists()
    # A write without overwrite finds the restored store: it is refused, not silently replaced.
    with pytest.raises(FileExistsError):
        write_arrays(final, {"a": np.zeros(1)}, {"who": "other"})
    assert read_arrays(final)[1]["who"] == "old"
    write_arrays(final, {"a": np.zeros(1)}, {"who": "other"}, overwrite=True)
    assert read_arrays(final)[1]["who"] == "other"
    assert [p.name for p in tmp_path.iterdir()] == ["s.zarr"]
