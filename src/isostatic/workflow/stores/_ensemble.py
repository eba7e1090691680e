"""Ensemble stores: networks in CSR layout, per-pack info columns, and their readers."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.network import ContactNetwork
from isostatic.workflow.stores._encoding import _jsonable
from isostatic.workflow.stores._errors import _corrupt
from isostatic.workflow.stores._layout import (
    _CORE_ARRAYS,
    _REQUIRED_ENSEMBLE_ATTRS,
    ENSEMBLE_SCHEMA,
    UNITS,
    _is_volatile,
)
from isostatic.workflow.stores._read import _Store
from isostatic.workflow.stores._write import write_arrays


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
    identity: Mapping[str, Any] | None = None,
) -> Path:
    """Write an ensemble of networks to one zarr v3 store (layout: docs/store_schema.md).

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
    identity : mapping, optional
        See :func:`write_arrays` (default: drawn from ``attrs`` and the running code).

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
    pack = np.asarray(scalars.get("pack_index", np.arange(p)), dtype=np.int64).reshape(-1)
    arrays: dict[str, np.ndarray] = {
        # The index coordinate of the ``pack`` dimension (xarray: ``ds.box.sel(pack=3)``).
        "pack": pack if pack.size == p else np.arange(p, dtype=np.int64),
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
        identity=identity,
    )


def read_scalars(
    path: str | os.PathLike, *, expect: Mapping[str, Any] | None = None
) -> dict[str, np.ndarray]:
    """Per-pack arrays under ``scalars/`` of a complete ensemble store (hash-checked).

    String arrays are returned as numpy ``str_`` arrays; ``info_json`` is left encoded. Timing
    entries (under ``timings/``) are included under their names. ``expect``: as for
    :func:`read_ensemble`.
    """
    store = _Store(path, ENSEMBLE_SCHEMA, expect)
    out = {}
    for group_name in ("scalars", "timings"):
        for name in store.names(f"{group_name}/"):
            out[name.split("/", 1)[1]] = store.read(name)
    return out


def read_ensemble(
    path: str | os.PathLike, *, expect: Mapping[str, Any] | None = None
) -> list[ContactNetwork]:
    """Rebuild the networks of a complete ensemble store, in pack order (hash-checked).

    ``info`` of each network holds its scalar info entries and its ``info_json`` entries (JSON
    types: tuples come back as lists), exactly as written.

    Parameters
    ----------
    path : path-like
    expect : mapping, optional
        Identity fields the store must have, e.g. ``{"point_id": point.id, "parameters":
        dict(point.parameters), "config_seed": seed}``; a mismatch raises
        :class:`StoreIdentityError` naming the store, the field and both values. None: no check.
    """
    store = _Store(path, ENSEMBLE_SCHEMA, expect)
    missing = [name for name in _CORE_ARRAYS if name not in store.entries]
    if missing:
        raise _corrupt(store.path, missing[0], "a core array of an ensemble store is missing")
    a = {name: store.read(name) for name in _CORE_ARRAYS}
    columns = {}
    for group_name in ("scalars", "timings"):
        for full in store.names(f"{group_name}/"):
            attrs = store.array_attrs(full)
            if attrs.get("source") == "info":
                columns[full.split("/", 1)[1]] = (store.read(full), attrs)
    json_rows = store.read("scalars/info_json") if "scalars/info_json" in store.entries else None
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
