"""Ensemble and response stores: one zarr v3 group per sweep point, ragged data in CSR layout.

A store is a directory that plain ``zarr`` (>= 3) reads without this package. It is written
once, by one writer, atomically: everything goes to a hidden temporary sibling
(``.<name>.partial-<hex>``), the completion marker ``complete = true`` is set last, and the
directory is then renamed to its final name. A store therefore exists under its final name only
when it is complete; a crash leaves at most a ``.partial`` sibling, removed by the next write.

Ensemble store schema (``schema = "isostatic.workflow.jobs.build"``, ``schema_version = 1``)
-------------------------------------------------------------------------------
P packs; pack p owns beads ``bead_offsets[p]:bead_offsets[p+1]`` and contacts
``contact_offsets[p]:contact_offsets[p+1]`` of the concatenated arrays. Lengths are in mean bead
diameters.

=====================  ===============  =======  ==============================================
array                  shape            dtype    meaning
=====================  ===============  =======  ==============================================
``bead_offsets``       (P+1,)           int64    CSR offsets into the per-bead arrays
``contact_offsets``    (P+1,)           int64    CSR offsets into the per-contact arrays
``positions``          (sum N, 2)       float64  bead centres (x, y), mean diameters
``radii``              (sum N,)         float64  bead radii, mean diameters
``fixed``              (sum N,)         bool     bead has no force-balance rows
``contacts``           (sum n, 2)       int64    bead pairs (i, j), PACK-LOCAL indices
``end_active``         (sum n, 2)       bool     contact end k enters bead contacts[c, k]'s
                                                 force balance
``box``                (P, 2)           float64  box lengths (Lx, Ly); NaN when the pack has no box
``periodic``           (P, 2)           bool     periodic axes (x, y)
``scalars/<name>``     (P,) or (P, k)   various  per-pack scalars (see below)
``timings/<name>``     (P,)             float64  per-pack timings from info (vary between runs)
=====================  ===============  =======  ==============================================

``scalars/`` holds one array per scalar entry of the packs' ``info`` (numbers as int64 or
float64, booleans as bool, strings as zarr ``string``; always ``status`` and ``reason``) plus
arrays passed explicitly (e.g. ``pack_index`` (P,) int64, ``seed_entropy`` (P, 9) uint64: the
words of each pack's :class:`numpy.random.SeedSequence` entropy). Each scalar array has the
attributes ``source`` ("info" or "extra") and ``missing_packs`` (packs whose info lacked the
entry; their value is the fill: NaN, 0/False or ""). Non-scalar info entries that fit in JSON go
to ``scalars/info_json`` (one JSON object per pack, source "info_json").

Root attributes: ``schema``, ``schema_version``, ``complete`` (true), ``created`` (ISO 8601,
UTC), ``package_version``, ``n_packs``, ``units``, ``family``, ``parameters``, ``config_seed``,
plus whatever the writer adds (e.g. ``n_requested``, ``n_failed``, ``failure_rate``,
``failures``).

Generic array stores (``schema = "isostatic.arrays"``)
------------------------------------------------------
:func:`write_arrays` stores named arrays (``"a/b"`` names make subgroups). A list of per-item
arrays is stored ragged: the concatenation along axis 0 as ``<name>`` and ``<name>_offsets``
(P+1,) int64; the root attribute ``ragged`` lists such names.

The full description, with an example reading a store with plain zarr, is in
``docs/store_schema.md``.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import shutil
import uuid
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork

__all__ = [
    "ARRAYS_SCHEMA",
    "CHUNK_ROWS",
    "ENSEMBLE_SCHEMA",
    "SCHEMA_VERSION",
    "UNITS",
    "IncompleteStoreError",
    "csr_concatenate",
    "csr_split",
    "is_complete",
    "read_arrays",
    "read_attrs",
    "read_ensemble",
    "read_scalars",
    "write_arrays",
    "write_ensemble",
]


ENSEMBLE_SCHEMA = "isostatic.workflow.jobs.build"


ARRAYS_SCHEMA = "isostatic.arrays"


SCHEMA_VERSION = 1


#: Rows per chunk along axis 0: a few MB per chunk keeps the file count small (design notes:
#: 1000 packs of 1000 beads in a few dozen files) while keeping partial reads cheap.
CHUNK_ROWS = 1 << 18


UNITS = {
    "length": "mean bead diameter",
    "force": "unit applied force",
    "positions": "mean bead diameters",
    "radii": "mean bead diameters",
    "box": "mean bead diameters",
}


_CORE_ARRAYS = (
    "bead_offsets",
    "contact_offsets",
    "positions",
    "radii",
    "fixed",
    "contacts",
    "end_active",
    "box",
    "periodic",
)


_REQUIRED_ENSEMBLE_ATTRS = ("family", "parameters", "config_seed")


#: Info entries that measure time: kept apart under ``timings/`` so that ``scalars/`` and the
#: core arrays are byte-identical between runs and worker counts.
_VOLATILE_SUFFIXES = ("_time_s", "_seconds", "_elapsed", "_wall_time")


_VOLATILE_NAMES = ("build_time", "elapsed", "seconds", "wall_time")


def _is_volatile(name: str) -> bool:
    return name.endswith(_VOLATILE_SUFFIXES) or name in _VOLATILE_NAMES


class IncompleteStoreError(IsostaticError, FileNotFoundError):
    """A store is missing or lacks its completion marker (a crashed or running write)."""


# ---------------------------------------------------------------------------------------- utils
def _package_version() -> str:
    try:
        from importlib.metadata import version

        return version("isostatic")
    except Exception:  # pragma: no cover - only without an installed distribution
        return "unknown"


def _jsonable(value: Any, where: str) -> Any:
    """``value`` with numpy scalars/arrays and tuples turned into JSON types; refuses the rest."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if not math.isfinite(v):
            # JSON has no NaN/inf; zarr would write a non-standard token.
            raise ValueError(f"{where} = {v!r}: attributes must be finite numbers")
        return v
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist(), where)
    if isinstance(value, Mapping):
        out = {}
        for k, v in value.items():
            if not isinstance(k, str):
                raise ValueError(f"{where} has a non-string key {k!r}")
            out[k] = _jsonable(v, f"{where}.{k}")
        return out
    if isinstance(value, (list, tuple)):
        return [_jsonable(v, f"{where}[{i}]") for i, v in enumerate(value)]
    raise ValueError(f"{where} = {value!r}: not JSON-serialisable")


def csr_concatenate(items: Sequence[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Concatenate per-item arrays along axis 0 and return ``(data, offsets)``.

    Parameters
    ----------
    items : sequence of ndarray, shapes (n_p, ...) with equal trailing shapes

    Returns
    -------
    data : ndarray, shape (sum n_p, ...)
    offsets : ndarray, shape (P+1,), int64
        Item p is ``data[offsets[p]:offsets[p+1]]``.
    """
    arrays = [np.asarray(a) for a in items]
    lengths = np.array([a.shape[0] if a.ndim else 1 for a in arrays], dtype=np.int64)
    offsets = np.zeros(len(arrays) + 1, dtype=np.int64)
    np.cumsum(lengths, out=offsets[1:])
    if not arrays:
        return np.zeros(0, dtype=np.float64), offsets
    trailing = {a.shape[1:] for a in arrays}
    if len(trailing) > 1:
        raise ValueError(f"items must share their trailing shape; got {sorted(trailing)}")
    return np.concatenate([np.atleast_1d(a) for a in arrays], axis=0), offsets


def csr_split(data: np.ndarray, offsets: np.ndarray) -> list[np.ndarray]:
    """Inverse of :func:`csr_concatenate`: the list of ``data[offsets[p]:offsets[p+1]]``."""
    offsets = np.asarray(offsets, dtype=np.int64)
    return [data[offsets[p] : offsets[p + 1]] for p in range(offsets.size - 1)]


# ------------------------------------------------------------------------------ atomic writing
def _partial_siblings(path: Path) -> list[Path]:
    return sorted(path.parent.glob(f".{path.name}.partial-*"))


def _write_one(group: zarr.Group, name: str, data: np.ndarray, attrs: Mapping[str, Any]) -> None:
    """Write one whole array as a few large chunks (one writer, so no chunk races)."""
    data = np.ascontiguousarray(data)
    chunks = (max(1, min(data.shape[0], CHUNK_ROWS)), *(max(1, s) for s in data.shape[1:]))
    if data.ndim == 0:
        data = data.reshape(1)
        chunks = (1,)
    if data.dtype.kind in "UOT":
        arr = group.create_array(name, shape=data.shape, dtype=str, chunks=chunks)
        data = data.astype(str)
    else:
        arr = group.create_array(name, shape=data.shape, dtype=data.dtype, chunks=chunks)
    if data.size:
        arr[...] = data
    if attrs:
        arr.attrs.update(dict(attrs))


def write_arrays(
    path: str | os.PathLike,
    arrays: Mapping[str, np.ndarray | Sequence[np.ndarray]],
    attrs: Mapping[str, Any],
    *,
    array_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    overwrite: bool = False,
    schema: str = ARRAYS_SCHEMA,
) -> Path:
    """Write named arrays to a new zarr v3 store, atomically.

    Parameters
    ----------
    path : path-like
        Final store directory (conventionally ending in ``.zarr``).
    arrays : mapping name -> ndarray or sequence of ndarray
        An ndarray is stored as is. A list/tuple of arrays is stored ragged: its concatenation
        along axis 0 as ``name`` and the CSR offsets as ``name + "_offsets"``. Names containing
        ``/`` create subgroups. Unicode/object arrays are stored as zarr ``string``.
    attrs : mapping
        JSON-serialisable root attributes; ``schema``, ``schema_version``, ``created``,
        ``package_version``, ``ragged`` and ``complete`` are added (and may not be given).
    array_attrs : mapping name -> mapping, optional
        Attributes for individual arrays.
    overwrite : bool
        Replace an existing store at ``path`` (swapped in by rename after the new one is
        complete). Otherwise an existing ``path`` raises ``FileExistsError`` before any work.
    schema : str
        Value of the ``schema`` attribute.

    Returns
    -------
    Path
        The final path.
    """
    path = Path(path)
    reserved = {"schema", "schema_version", "created", "package_version", "ragged", "complete"}
    clash = reserved & set(attrs)
    if clash:
        raise ValueError(f"attrs may not set reserved keys {sorted(clash)}")
    root_attrs = _jsonable(dict(attrs), "attrs")
    array_attrs = {
        k: _jsonable(dict(v), f"array_attrs.{k}") for k, v in (array_attrs or {}).items()
    }
    prepared: dict[str, np.ndarray] = {}
    ragged: list[str] = []
    for name, value in arrays.items():
        if not isinstance(name, str) or not name or name.startswith("/") or ".." in name:
            raise ValueError(f"array name {name!r} is not a valid relative zarr path")
        if isinstance(value, (list, tuple)):
            data, offsets = csr_concatenate(value)
            prepared[name] = data
            prepared[f"{name}_offsets"] = offsets
            ragged.append(name)
        else:
            prepared[name] = np.asarray(value)
    unknown = set(array_attrs) - set(prepared)
    if unknown:
        raise ValueError(f"array_attrs names arrays that are not written: {sorted(unknown)}")
    if path.exists() and not overwrite:
        raise FileExistsError(f"store {str(path)!r} exists; pass overwrite=True to replace it")

    path.parent.mkdir(parents=True, exist_ok=True)
    # One writer per store (design notes), so any partial sibling is a crashed earlier write.
    for stale in _partial_siblings(path):
        shutil.rmtree(stale, ignore_errors=True)
    tmp = path.with_name(f".{path.name}.partial-{uuid.uuid4().hex}")
    try:
        group = zarr.open_group(str(tmp), mode="w-", zarr_format=3)
        meta = {
            "schema": schema,
            "schema_version": SCHEMA_VERSION,
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "package_version": _package_version(),
            **root_attrs,
            "ragged": ragged,
            "complete": False,
        }
        group.attrs.update(meta)
        for name, data in prepared.items():
            _write_one(group, name, data, array_attrs.get(name, {}))
        # The marker goes last: a store whose marker is true has every array.
        group.attrs["complete"] = True
        if path.exists():
            old = path.with_name(f".{path.name}.old-{uuid.uuid4().hex}")
            os.replace(path, old)
            os.replace(tmp, path)
            shutil.rmtree(old, ignore_errors=True)
        else:
            os.replace(tmp, path)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return path


# -------------------------------------------------------------------------------- ensembles
def _scalar_kind(value: Any) -> str | None:
    if isinstance(value, (bool, np.bool_)):
        return "bool"
    if isinstance(value, (int, np.integer)):
        return "int"
    if isinstance(value, (float, np.floating)):
        return "float"
    if isinstance(value, str):
        return "str"
    if isinstance(value, np.ndarray) and value.ndim == 0:
        return _scalar_kind(value.item())
    return None


def _info_columns(
    networks: Sequence[ContactNetwork],
) -> tuple[dict[str, np.ndarray], dict[str, dict[str, Any]], list[str], list[str]]:
    """Per-pack scalar columns from ``info``; also JSON rows for non-scalar entries."""
    p = len(networks)
    kinds: dict[str, set[str]] = {}
    for net in networks:
        for key, value in net.info.items():
            kind = _scalar_kind(value)
            if kind is not None:
                kinds.setdefault(key, set()).add(kind)
    columns: dict[str, np.ndarray] = {}
    attrs: dict[str, dict[str, Any]] = {}
    for key in sorted(set(kinds) | {"status", "reason"}):
        ks = kinds.get(key, {"str"})
        missing = [i for i, net in enumerate(networks) if _scalar_kind(net.info.get(key)) is None]
        if ks == {"str"}:
            col = np.array([str(net.info.get(key, "")) for net in networks], dtype=object)
            col = col.astype(str) if p else np.zeros(0, dtype="<U1")
        elif ks == {"bool"}:
            col = np.array([bool(net.info.get(key, False)) for net in networks], dtype=bool)
        elif ks <= {"int", "bool"} and not missing:
            col = np.array([int(net.info[key]) for net in networks], dtype=np.int64)
        elif ks <= {"int", "float", "bool"}:
            col = np.full(p, np.nan)
            for i, net in enumerate(networks):
                if i not in missing:
                    col[i] = float(net.info[key])
        else:
            raise ValueError(
                f"info[{key!r}] mixes strings and numbers across packs ({sorted(ks)}); "
                "give it one type"
            )
        columns[key] = col
        attrs[key] = {"source": "info", "missing_packs": missing, "kind": sorted(ks)}
    rows = []
    skipped: set[str] = set()
    for i, net in enumerate(networks):
        extra = {}
        for key, value in net.info.items():
            if key in columns:
                continue
            if isinstance(value, np.ndarray) and value.size > 64:
                skipped.add(key)
                continue
            try:
                extra[key] = _jsonable(value, f"networks[{i}].info.{key}")
            except ValueError:
                skipped.add(key)
        rows.append(json.dumps(extra, sort_keys=True))
    return columns, attrs, rows, sorted(skipped)


def write_ensemble(
    path: str | os.PathLike,
    networks: Sequence[ContactNetwork],
    *,
    attrs: Mapping[str, Any],
    scalars: Mapping[str, np.ndarray] | None = None,
    overwrite: bool = False,
) -> Path:
    """Write an ensemble of networks to one zarr v3 store (schema in the module docstring).

    Parameters
    ----------
    path : path-like
        Final store directory.
    networks : sequence of ContactNetwork, length P
        In pack order; P = 0 is allowed.
    attrs : mapping
        Root attributes; must include ``family``, ``parameters`` and ``config_seed``.
    scalars : mapping name -> ndarray of shape (P,) or (P, k), optional
        Extra per-pack arrays stored under ``scalars/`` (override info columns of the same name).
    overwrite : bool
        See :func:`write_arrays`.

    Returns
    -------
    Path
        The final path.
    """
    networks = list(networks)
    for i, net in enumerate(networks):
        if not isinstance(net, ContactNetwork):
            raise TypeError(f"networks[{i}] is a {type(net).__name__}, not a ContactNetwork")
    missing = [k for k in _REQUIRED_ENSEMBLE_ATTRS if k not in attrs]
    if missing:
        raise ValueError(f"attrs must include {missing}")
    p = len(networks)
    scalars = dict(scalars or {})
    for name, value in scalars.items():
        arr = np.asarray(value)
        if arr.ndim not in (1, 2) or arr.shape[0] != p:
            raise ValueError(
                f"scalars[{name!r}] must have shape ({p},) or ({p}, k); got {arr.shape}"
            )
        scalars[name] = arr

    def cat(rows, trailing, dtype):
        rows = list(rows)
        if not rows:
            return np.zeros((0, *trailing), dtype=dtype)
        return np.concatenate(rows, axis=0).astype(dtype, copy=False)

    bead_offsets = np.zeros(p + 1, dtype=np.int64)
    contact_offsets = np.zeros(p + 1, dtype=np.int64)
    np.cumsum([n.n_beads for n in networks], out=bead_offsets[1:])
    np.cumsum([n.n_contacts for n in networks], out=contact_offsets[1:])
    box = np.full((p, 2), np.nan)
    for i, net in enumerate(networks):
        if net.box is not None:
            box[i] = net.box
    arrays: dict[str, np.ndarray] = {
        "bead_offsets": bead_offsets,
        "contact_offsets": contact_offsets,
        "positions": cat((n.positions for n in networks), (2,), np.float64),
        "radii": cat((n.radii for n in networks), (), np.float64),
        "fixed": cat((n.fixed for n in networks), (), bool),
        "contacts": cat((n.contacts for n in networks), (2,), np.int64),
        "end_active": cat((n.end_active for n in networks), (2,), bool),
        "box": box,
        "periodic": np.array([n.periodic for n in networks], dtype=bool).reshape(p, 2),
    }
    columns, col_attrs, json_rows, skipped = _info_columns(networks)
    array_attrs: dict[str, dict[str, Any]] = {}
    for key, col in columns.items():
        if key not in scalars:
            group = "timings" if _is_volatile(key) else "scalars"
            arrays[f"{group}/{key}"] = col
            array_attrs[f"{group}/{key}"] = col_attrs[key]
    for key, arr in scalars.items():
        arrays[f"scalars/{key}"] = arr
        array_attrs[f"scalars/{key}"] = {"source": "extra", "missing_packs": []}
    arrays["scalars/info_json"] = np.array(json_rows, dtype=str) if p else np.zeros(0, "<U1")
    array_attrs["scalars/info_json"] = {"source": "info_json", "missing_packs": []}
    root = {**dict(attrs), "n_packs": p, "units": UNITS, "info_skipped": skipped}
    return write_arrays(
        path,
        arrays,
        root,
        array_attrs=array_attrs,
        overwrite=overwrite,
        schema=ENSEMBLE_SCHEMA,
    )


# ------------------------------------------------------------------------------------ reading
def is_complete(path: str | os.PathLike) -> bool:
    """True when ``path`` is a zarr group carrying the completion marker."""
    path = Path(path)
    if not (path / "zarr.json").is_file():
        return False
    try:
        meta = json.loads((path / "zarr.json").read_text())
    except (OSError, ValueError):
        return False
    return meta.get("attributes", {}).get("complete") is True


def _open(path: str | os.PathLike, schema: str | None) -> zarr.Group:
    if not is_complete(path):
        raise IncompleteStoreError(
            f"{str(path)!r} is not a complete store (missing, or written by a crashed job)"
        )
    group = zarr.open_group(str(path), mode="r", zarr_format=3)
    if schema is not None and group.attrs.get("schema") != schema:
        raise ValueError(
            f"{str(path)!r} has schema {group.attrs.get('schema')!r}, expected {schema!r}"
        )
    version = group.attrs.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ValueError(
            f"{str(path)!r} has schema_version {version!r}; this package reads {SCHEMA_VERSION}"
        )
    return group


def _decode(data: np.ndarray) -> np.ndarray:
    """zarr returns strings as numpy ``StringDType``; hand out plain ``str_`` arrays."""
    if data.dtype.kind != "T":
        return data
    return np.array(data.tolist(), dtype=str) if data.size else np.zeros(data.shape, "<U1")


def read_attrs(path: str | os.PathLike) -> dict[str, Any]:
    """Root attributes of a complete store."""
    return dict(_open(path, None).attrs)


def read_scalars(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Per-pack arrays under ``scalars/`` of a complete ensemble store.

    String arrays are returned as numpy ``str_`` arrays; ``info_json`` is left encoded. Timing
    entries (under ``timings/``) are included under their names.
    """
    group = _open(path, ENSEMBLE_SCHEMA)
    out = {}
    for group_name in ("scalars", "timings"):
        if group_name in group:
            for name, arr in sorted(group[group_name].arrays()):
                out[name] = _decode(arr[...])
    return out


def read_ensemble(path: str | os.PathLike) -> list[ContactNetwork]:
    """Rebuild the networks of a complete ensemble store, in pack order.

    ``info`` of each network holds its scalar info entries and its ``info_json`` entries (JSON
    types: tuples come back as lists), exactly as written.
    """
    group = _open(path, ENSEMBLE_SCHEMA)
    a = {name: group[name][...] for name in _CORE_ARRAYS}
    sub = group["scalars"]
    columns = {}
    for group_name in ("scalars", "timings"):
        if group_name not in group:
            continue
        for name, arr in group[group_name].arrays():
            attrs = dict(arr.attrs)
            if attrs.get("source") == "info":
                columns[name] = (_decode(arr[...]), attrs)
    json_rows = _decode(sub["info_json"][...]) if "info_json" in sub else None
    networks = []
    bo, co = a["bead_offsets"], a["contact_offsets"]
    for p in range(bo.size - 1):
        b = slice(int(bo[p]), int(bo[p + 1]))
        c = slice(int(co[p]), int(co[p + 1]))
        info: dict[str, Any] = {}
        if json_rows is not None:
            info.update(json.loads(str(json_rows[p])))
        for name, (data, attrs) in columns.items():
            if p in attrs.get("missing_packs", []) and name not in ("status", "reason"):
                continue
            value = data[p].item()
            if attrs.get("kind") == ["int"]:
                value = int(value)  # an int column with gaps is stored as float64
            info[name] = value
        box = (
            None if np.isnan(a["box"][p]).any() else (float(a["box"][p, 0]), float(a["box"][p, 1]))
        )
        networks.append(
            ContactNetwork(
                positions=a["positions"][b],
                radii=a["radii"][b],
                contacts=a["contacts"][c],
                box=box,
                periodic=(bool(a["periodic"][p, 0]), bool(a["periodic"][p, 1])),
                fixed=a["fixed"][b],
                end_active=a["end_active"][c],
                info=info,
            )
        )
    return networks


def read_arrays(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a store written by :func:`write_arrays`: ``(arrays, attrs)``.

    Ragged entries come back as lists of per-item arrays (their ``_offsets`` are consumed).
    """
    group = _open(path, None)
    attrs = dict(group.attrs)
    ragged = set(attrs.get("ragged", []))
    out: dict[str, Any] = {}

    def walk(g: zarr.Group, prefix: str) -> None:
        for name, arr in g.arrays():
            data = arr[...]
            out[prefix + name] = _decode(data)
        for name, sub in g.groups():
            walk(sub, f"{prefix}{name}/")

    walk(group, "")
    for name in ragged:
        out[name] = csr_split(out[name], out.pop(f"{name}_offsets"))
    return out, attrs
