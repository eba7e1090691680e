"""Atomic, locked writes: a writer-unique temporary renamed into place, a lock file per
store, recovery of a store a crashed overwrite left aside, and the manifest.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import fcntl
import json
import os
import shutil
import socket
import uuid
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from isostatic.workflow.identity import identity_record, package_version
from isostatic.workflow.stores._encoding import (
    _chunk_files,
    _chunk_shape,
    _json_hash,
    _jsonable,
    _n_chunks,
    _zarr_dtype_name,
    content_hash,
    csr_concatenate,
    fill_value_for,
)
from isostatic.workflow.stores._errors import StoreLockedError
from isostatic.workflow.stores._layout import (
    _COMPRESSORS,
    _IDENTITY_ATTRS,
    _RESERVED_ATTRS,
    ARRAYS_SCHEMA,
    MANIFEST_VERSION,
    SCHEMA_VERSION,
    STRING_FILL,
    array_layout,
)


def _prepare(name: str, value: np.ndarray) -> np.ndarray:
    """The array as stored: C-contiguous, at least 1-d, strings as ``str_``; sentinels refused."""
    data = np.ascontiguousarray(value)
    if data.ndim == 0:
        data = data.reshape(1)
    if data.dtype.kind in "UOT":
        data = data.astype(str)
        if data.size and bool(np.any(data == STRING_FILL)):
            raise ValueError(f"array {name!r} holds the string fill value {STRING_FILL!r}")
    else:
        fill = fill_value_for(data.dtype)  # refuses dtypes zarr should not get
        if data.dtype.kind in "iu" and data.size and bool(np.any(data == fill)):
            raise ValueError(
                f"array {name!r} holds {fill}, the fill value of {data.dtype} arrays "
                "(reserved to mark missing chunks)"
            )
    return data


def _write_one(
    group: zarr.Group,
    name: str,
    data: np.ndarray,
    attrs: Mapping[str, Any],
    dims: Sequence[str] | None = None,
) -> None:
    """Write one prepared array (:func:`_prepare`) as a few large chunks, every chunk stored."""
    if dims is None:
        dims = array_layout(ARRAYS_SCHEMA, name, data.ndim)[0]
    arr = group.create_array(
        name,
        shape=data.shape,
        dtype=str if data.dtype.kind == "U" else data.dtype,
        chunks=_chunk_shape(data.shape),
        fill_value=fill_value_for(data.dtype),
        compressors=_COMPRESSORS,
        dimension_names=tuple(dims),
        # Chunks equal to the fill value are written too, so a missing chunk file is damage.
        config={"write_empty_chunks": True},
    )
    if data.size:
        arr[...] = data
    if attrs:
        arr.attrs.update(dict(attrs))


def _manifest_entry(data: np.ndarray, attrs: Mapping[str, Any]) -> dict[str, Any]:
    chunks = _chunk_shape(data.shape)
    return {
        "shape": list(data.shape),
        "dtype": _zarr_dtype_name(data.dtype),
        "chunk_shape": list(chunks),
        "n_chunks": _n_chunks(data.shape, chunks),
        "stored_bytes": None,  # filled in from the written files
        "attrs_sha256": _json_hash(dict(attrs)),
        "sha256": content_hash(data),
    }


def _siblings(path: Path, kind: str) -> list[Path]:
    return sorted(path.parent.glob(f".{path.name}.{kind}-*"))


def _lock_holder(fd: int) -> dict[str, Any]:
    try:
        os.lseek(fd, 0, os.SEEK_SET)
        holder = json.loads(os.read(fd, 4096).decode("utf-8") or "{}")
    except (OSError, UnicodeDecodeError, ValueError):
        holder = {}
    return holder if isinstance(holder, dict) else {}


@contextlib.contextmanager
def _writer_lock(path: Path):
    """Hold the store's lock file ``.<name>.lock`` (an exclusive ``flock``) while writing.

    The kernel releases the lock when the writer dies, so a lock file left by a crashed writer
    is taken over; a live holder gives :class:`StoreLockedError` at once (no waiting: two
    writers of one store are a workflow error, not contention).
    """
    lock = path.with_name(f".{path.name}.lock")
    while True:
        fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _lock_holder(fd)
            os.close(fd)
            raise StoreLockedError(path, holder) from None
        try:
            same = os.fstat(fd).st_ino == os.stat(lock).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the previous holder removed the file between our open and flock
    try:
        record = {
            "pid": os.getpid(),
            "host": socket.gethostname(),
            "started": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
        }
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(record).encode("utf-8"))
        yield
    finally:
        with contextlib.suppress(FileNotFoundError):
            os.unlink(lock)
        os.close(fd)


def _recover_locked(path: Path) -> Path | None:
    """Undo a crash between the two renames of an overwrite (the lock is held).

    Without a store at ``path``, the newest ``.<name>.old-*`` sibling (the previous complete
    store) is renamed back; with one, ``.old-*`` leftovers are removed. Returns the restored
    store's former path, or None.
    """
    olds = _siblings(path, "old")
    restored = None
    if olds and not path.exists():
        newest = max(olds, key=lambda q: q.stat().st_mtime_ns)
        os.replace(newest, path)
        olds.remove(newest)
        restored = newest
    for old in olds:
        shutil.rmtree(old, ignore_errors=True)
    return restored


def recover_store(path: str | os.PathLike) -> Path | None:
    """Restore a store that a crashed overwrite left only as ``.<name>.old-<hex>``.

    :func:`write_arrays` does the same before every write; call this (or
    ``python -m isostatic.workflow.stores --recover PATH``) to read the previous store without
    writing a new one.

    Returns
    -------
    Path or None
        The hidden directory that was renamed back to ``path``; None when there was none.

    Raises
    ------
    StoreLockedError
        A writer is writing the store now.
    """
    path = Path(path)
    with _writer_lock(path):
        return _recover_locked(path)


def _store_identity(
    root_attrs: Mapping[str, Any], identity: Mapping[str, Any] | None
) -> dict[str, Any]:
    """The identity record of a new store: the writer's, completed from the root attributes."""
    derived = identity_record(**{k: root_attrs[k] for k in _IDENTITY_ATTRS if k in root_attrs})
    if identity is None:
        return derived
    return {**derived, **_jsonable(dict(identity), "identity")}


def write_arrays(
    path: str | os.PathLike,
    arrays: Mapping[str, np.ndarray | Sequence[np.ndarray]],
    attrs: Mapping[str, Any],
    *,
    array_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    overwrite: bool = False,
    schema: str = ARRAYS_SCHEMA,
    dims: Mapping[str, Sequence[str]] | None = None,
    identity: Mapping[str, Any] | None = None,
) -> Path:
    """Write named arrays to a new zarr v3 store, atomically, with a manifest.

    Parameters
    ----------
    path : path-like
        Final store directory (conventionally ending in ``.zarr``).
    arrays : mapping name -> ndarray or sequence of ndarray
        An ndarray is stored as is (a 0-d array as shape (1,)). A list/tuple of arrays is stored
        ragged: its concatenation along axis 0 as ``name`` and the CSR offsets as
        ``name + "_offsets"``. Names containing ``/`` create subgroups. Unicode/object arrays
        are stored as zarr ``string``. Integer data equal to the integer fill value and string
        data equal to :data:`STRING_FILL` are refused (ValueError).
    attrs : mapping
        JSON-serialisable root attributes; ``schema``, ``schema_version``, ``created``,
        ``package_version``, ``ragged``, ``manifest`` and ``complete`` are added (and may not
        be given). ``identity`` may be given here instead of as the keyword.
    array_attrs : mapping name -> mapping, optional
        Attributes for individual arrays (over the defaults of :func:`array_layout`).
    overwrite : bool
        Replace an existing store at ``path`` (swapped in by rename after the new one is
        complete). Otherwise an existing ``path`` raises ``FileExistsError`` before any work.
    schema : str
        Value of the ``schema`` attribute; also selects the default dimension names and units
        (:data:`LAYOUTS`).
    dims : mapping name -> sequence of str, optional
        Dimension names of individual arrays (over :func:`array_layout`); for a ragged entry,
        those of its concatenation.
    identity : mapping, optional
        Identity record (:func:`isostatic.workflow.identity.identity_record`); its missing
        fields are taken from ``attrs`` (``point_id``, ``parameters``, ``config_seed``) and the
        running code (package version, code hash). Stored as the root attribute ``identity``.

    Returns
    -------
    Path
        The final path.

    Raises
    ------
    StoreLockedError
        Another process is writing the same store.
    """
    path = Path(path)
    clash = _RESERVED_ATTRS & set(attrs)
    if clash:
        raise ValueError(f"attrs may not set reserved keys {sorted(clash)}")
    attrs = dict(attrs)
    if identity is None:
        identity = attrs.pop("identity", None)
    elif "identity" in attrs:
        raise ValueError("give identity either in attrs or as the keyword, not both")
    root_attrs = _jsonable(attrs, "attrs")
    root_attrs["identity"] = _store_identity(root_attrs, identity)
    array_attrs = {
        k: _jsonable(dict(v), f"array_attrs.{k}") for k, v in (array_attrs or {}).items()
    }
    prepared, ragged = _prepare_all(arrays)
    unknown = (set(array_attrs) | set(dims or {})) - set(prepared)
    if unknown:
        raise ValueError(f"array_attrs or dims name arrays not written: {sorted(unknown)}")
    layout = _layouts(schema, prepared, array_attrs, dims or {})
    if path.exists() and not overwrite:
        raise FileExistsError(f"store {str(path)!r} exists; pass overwrite=True to replace it")
    entries = {name: _manifest_entry(data, layout[name][1]) for name, data in prepared.items()}
    path.parent.mkdir(parents=True, exist_ok=True)
    with _writer_lock(path):
        _recover_locked(path)
        if path.exists() and not overwrite:
            raise FileExistsError(f"store {str(path)!r} exists; pass overwrite=True to replace it")
        # The lock is held, so any partial sibling is a crashed earlier write.
        for stale in _siblings(path, "partial"):
            shutil.rmtree(stale, ignore_errors=True)
        _write_locked(path, schema, root_attrs, prepared, ragged, layout, entries)
    return path


def _prepare_all(
    arrays: Mapping[str, np.ndarray | Sequence[np.ndarray]],
) -> tuple[dict[str, np.ndarray], list[str]]:
    """The arrays as stored (ragged entries split into data and offsets) and the ragged names."""
    prepared: dict[str, np.ndarray] = {}
    ragged: list[str] = []
    for name, value in arrays.items():
        if not isinstance(name, str) or not name or name.startswith("/") or ".." in name:
            raise ValueError(f"array name {name!r} is not a valid relative zarr path")
        if isinstance(value, (list, tuple)):
            data, offsets = csr_concatenate(value)
            prepared[name] = _prepare(name, data)
            prepared[f"{name}_offsets"] = _prepare(f"{name}_offsets", offsets)
            ragged.append(name)
        else:
            prepared[name] = _prepare(name, np.asarray(value))
    return prepared, ragged


def _layouts(
    schema: str,
    prepared: Mapping[str, np.ndarray],
    array_attrs: Mapping[str, Mapping[str, Any]],
    dims: Mapping[str, Sequence[str]],
) -> dict[str, tuple[tuple[str, ...], dict[str, Any]]]:
    """Dimension names and attributes of every array (explicit ones over :data:`LAYOUTS`)."""
    out = {}
    for name, data in prepared.items():
        names, attrs = array_layout(schema, name, data.ndim)
        if name in dims:
            names = tuple(dims[name])
            if len(names) != data.ndim:
                raise ValueError(f"dims[{name!r}] = {names}: the array has {data.ndim} axes")
        group = name.rpartition("/")[0]
        coords = [
            c
            for c in str(attrs.get("coordinates", "")).split()
            if (f"{group}/{c}" if group else c) in prepared and f"{group}/{c}".strip("/") != name
        ]
        attrs.pop("coordinates", None)
        if coords:
            attrs["coordinates"] = " ".join(coords)
        out[name] = (names, {**attrs, **dict(array_attrs.get(name, {}))})
    return out


def _write_locked(
    path: Path,
    schema: str,
    root_attrs: Mapping[str, Any],
    prepared: Mapping[str, np.ndarray],
    ragged: list[str],
    layout: Mapping[str, tuple[tuple[str, ...], dict[str, Any]]],
    entries: dict[str, dict[str, Any]],
) -> None:
    """Write to a writer-unique temporary, then rename it to ``path`` (the lock is held)."""
    tmp = path.with_name(f".{path.name}.partial-{uuid.uuid4().hex}")
    try:
        group = zarr.open_group(str(tmp), mode="w-", zarr_format=3)
        meta = {
            "schema": schema,
            "schema_version": SCHEMA_VERSION,
            "created": _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds"),
            "package_version": package_version(),
            **root_attrs,
            "ragged": ragged,
            "complete": False,
        }
        group.attrs.update(meta)
        for name, data in prepared.items():
            _write_one(group, name, data, layout[name][1], layout[name][0])
        for name, entry in entries.items():
            count, size = _chunk_files(tmp / name)
            if count != entry["n_chunks"]:
                raise RuntimeError(  # zarr skipped or added chunks: a bug, not bad input
                    f"writing {str(path)!r}: array {name!r} has {count} chunk files, expected "
                    f"{entry['n_chunks']}"
                )
            entry["stored_bytes"] = size
        with warnings.catch_warnings():
            # zarr notes that consolidated metadata is not (yet) in the v3 spec; it is only a
            # copy of the arrays' metadata in the root zarr.json, and readers work without it.
            warnings.filterwarnings("ignore", message="Consolidated metadata", module="zarr")
            group = zarr.consolidate_metadata(str(tmp), zarr_format=3)
        final = {**meta, "complete": True}
        manifest = {
            "version": MANIFEST_VERSION,
            "hash": "sha256",
            "attrs_sha256": _json_hash({k: v for k, v in final.items() if k != "created"}),
            "arrays": entries,
        }
        # The manifest and the marker go last, in one metadata write.
        group.attrs.update({"manifest": manifest, "complete": True})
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
