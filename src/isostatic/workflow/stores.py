"""Zarr v3 stores of the workflow: one group per sweep point, ragged data in CSR layout.

The layout of every store kind (arrays, dimension names, dtypes, units, root attributes), the
integrity guarantees and how to open a store with plain zarr or xarray are described once, in
``docs/store_schema.md`` (checked against real stores by ``tests/workflow``). In short:

* a store is written by one writer (a lock file ``.<name>.lock`` beside it; a second writer gets
  :class:`StoreLockedError` naming the holder's pid and host) into a writer-unique hidden
  temporary ``.<name>.partial-<hex>``, and renamed to its final name when complete; a store
  replaced by ``overwrite=True`` is moved aside as ``.<name>.old-<hex>`` for the moment between
  the two renames, and restored by the next write or :func:`recover_store` after a crash there;
* every chunk is written and ends in a CRC-32C (zarr's ``crc32c`` codec), fill values are not
  data (NaN, the extreme integers, :data:`STRING_FILL`), and the root attribute ``manifest``
  (written last, with ``complete = true``) lists every array's metadata, chunk count, stored
  bytes and content hash: the readers check the layout and the hashes, so a missing chunk
  never reads as data (:class:`CorruptStoreError`, :class:`IncompleteStoreError`);
* every array carries zarr v3 ``dimension_names`` (and ``units`` where it has one), so
  ``xarray.open_zarr(store)`` (``group="scalars"`` etc. for subgroups) or
  ``xarray.open_datatree(store, engine="zarr")`` opens it; the names come from :data:`LAYOUTS`;
* the root attribute ``identity`` records the point id, parameters, config values, seed,
  package version and code hash (:mod:`isostatic.workflow.identity`); readers given
  ``expect=`` refuse a store made for something else (:class:`StoreIdentityError`).

``python -m isostatic.workflow.stores [--config CONFIG] STORE...`` verifies stores from the
shell. The public, user-facing readers are in :mod:`isostatic.workflow.readers`.
"""

from __future__ import annotations

import argparse
import contextlib
import datetime as _dt
import fcntl
import hashlib
import json
import math
import os
import shutil
import socket
import sys
import uuid
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.codecs import Crc32cCodec, ZstdCodec

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.workflow.identity import (
    StoreIdentityError,
    check_identity,
    identity_from_attrs,
    identity_record,
    package_version,
)

__all__ = [
    "ARRAYS_SCHEMA",
    "CHUNK_ROWS",
    "ENSEMBLE_SCHEMA",
    "INT_FILL",
    "LAYOUTS",
    "MANIFEST_VERSION",
    "NULL_STRESS_SCHEMA",
    "RESPONSE_SCHEMA",
    "SCHEMA_VERSION",
    "STRING_FILL",
    "UNITS",
    "CorruptStoreError",
    "IncompleteStoreError",
    "StoreError",
    "StoreIdentityError",
    "StoreLockedError",
    "array_layout",
    "content_hash",
    "csr_concatenate",
    "csr_split",
    "expected_identity",
    "fill_value_for",
    "group_names",
    "is_complete",
    "read_arrays",
    "read_attrs",
    "read_ensemble",
    "read_group",
    "read_identity",
    "read_scalars",
    "recover_store",
    "verify_store",
    "write_arrays",
    "write_ensemble",
]


ENSEMBLE_SCHEMA = "isostatic.workflow.jobs.build"


ARRAYS_SCHEMA = "isostatic.arrays"


#: Schema of response stores (written by ``jobs/respond.py`` through :func:`write_arrays`).
RESPONSE_SCHEMA = "isostatic.responses"


#: Schema of the null-stress map store (written by ``jobs/null_stress.py``).
NULL_STRESS_SCHEMA = "isostatic.null_stress_maps"


SCHEMA_VERSION = 1


#: Version of the ``manifest`` root attribute's layout.
MANIFEST_VERSION = 1


#: Rows per chunk along axis 0: a few MB per chunk keeps the file count small (design notes:
#: 1000 packs of 1000 beads in a few dozen files) while keeping partial reads cheap.
CHUNK_ROWS = 1 << 18


#: Fill value of signed integer arrays (what a missing chunk reads as in plain zarr): the most
#: negative int64, which no offset, index, count or seed word takes. The writer refuses it as
#: data. Unsigned arrays use their largest value in the same way.
INT_FILL = int(np.iinfo(np.int64).min)


#: Fill value of string arrays. A NUL never occurs in the stores' strings (statuses, reasons,
#: solver names, and JSON text, which escapes NUL as ``\u0000``); the writer refuses it as data.
#: It does not end in NUL because numpy's fixed-width strings drop trailing NULs.
STRING_FILL = "\x00<missing>"


UNITS = {
    "length": "mean bead diameter",
    "force": "unit applied force",
    "positions": "mean bead diameters",
    "radii": "mean bead diameters",
    "box": "mean bead diameters",
}


_LENGTH = {"units": "mean bead diameters"}
_NONE: dict[str, Any] = {}
_REALISATION = ("realisation",)
_BY_REALISATION = {"coordinates": "pack_index"}

#: Dimension names and default attributes (``units``; ``coordinates``: the non-index coordinate
#: arrays xarray attaches) of the arrays of each schema, by array name. ``"g/*"`` matches every
#: array of subgroup ``g``, ``"*/leaf"`` an array ``leaf`` in any subgroup. An array with more
#: axes than listed gets ``<leaf>_dim_<i>`` for the rest; arrays of no entry (generic stores)
#: get ``<leaf>_dim_<i>`` for every axis. docs/store_schema.md documents the same names.
LAYOUTS: dict[str, dict[str, tuple[tuple[str, ...], dict[str, Any]]]] = {
    ENSEMBLE_SCHEMA: {
        "pack": (("pack",), {"long_name": "index of the pack in the requested ensemble"}),
        "bead_offsets": (("pack_boundary",), _NONE),
        "contact_offsets": (("pack_boundary",), _NONE),
        "positions": (("bead", "xy"), _LENGTH),
        "radii": (("bead",), _LENGTH),
        "fixed": (("bead",), _NONE),
        "contacts": (("contact", "end"), _NONE),
        "end_active": (("contact", "end"), _NONE),
        "box": (("pack", "xy"), _LENGTH),
        "periodic": (("pack", "xy"), _NONE),
        "scalars/seed_entropy": (("pack", "entropy_word"), _NONE),
        "scalars/*": (("pack",), _NONE),
        "timings/*": (("pack",), {"units": "s"}),
    },
    RESPONSE_SCHEMA: {
        "profiles": (
            ("realisation", "bin_centres", "component"),
            {"units": "unit applied force per mean bead diameter", **_BY_REALISATION},
        ),
        "bin_centres": (("bin_centres",), _LENGTH),
        "bin_edges": (("bin_edges",), _LENGTH),
        "forcing_position": (("realisation", "xy"), {**_LENGTH, **_BY_REALISATION}),
        "max_abs_force": (_REALISATION, {"units": "unit applied force", **_BY_REALISATION}),
        "integral": (
            ("realisation", "component"),
            {"units": "unit applied force", **_BY_REALISATION},
        ),
        "depths": (("depths",), _LENGTH),
        "depth_profiles": (
            ("realisation", "depths", "bin_centres", "component"),
            {"units": "unit applied force per mean bead diameter", **_BY_REALISATION},
        ),
        "pack_index": (_REALISATION, _NONE),
        "failures/pack_index": (("failure",), _NONE),
        "failures/*": (("failure",), {"coordinates": "pack_index"}),
        "*": (_REALISATION, _BY_REALISATION),
    },
    NULL_STRESS_SCHEMA: {
        "*/x": (("x",), _LENGTH),
        "*/y": (("y",), _LENGTH),
        "*/sigma": (
            ("y", "x", "i", "j"),
            {"units": "force per length per unit applied force, compression positive"},
        ),
        "*/count": (("y", "x"), _NONE),
    },
}


def array_layout(schema: str, name: str, ndim: int) -> tuple[tuple[str, ...], dict[str, Any]]:
    """Dimension names and default attributes of array ``name`` of a store of ``schema``.

    Parameters
    ----------
    schema : str
        The store's schema (:data:`LAYOUTS`; other schemas get generic names).
    name : str
        Array path in the store (``"scalars/phi"``).
    ndim : int
        Number of axes of the stored array.

    Returns
    -------
    dims : tuple of str, length ``ndim``
    attrs : dict
        Default array attributes (``units``, ``coordinates``, ``long_name``); may be empty.
    """
    table = LAYOUTS.get(schema, {})
    group, _, leaf = name.rpartition("/")
    keys = [name, f"{group}/*", f"*/{leaf}"] if group else [name, "*"]
    dims: tuple[str, ...] = ()
    attrs: dict[str, Any] = {}
    for key in keys:
        if key in table:
            dims, attrs = table[key]
            break
    if len(dims) > ndim:
        raise ValueError(f"array {name!r} of a {schema!r} store must have {len(dims)} axes")
    return (*dims, *(f"{leaf}_dim_{i}" for i in range(len(dims), ndim))), dict(attrs)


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


_RESERVED_ATTRS = frozenset(
    {"schema", "schema_version", "created", "package_version", "ragged", "complete", "manifest"}
)


#: Root attributes from which a store's identity record is drawn when the writer gives none.
_IDENTITY_ATTRS = ("point_id", "parameters", "config_seed")


#: Root attributes not covered by the manifest's attribute hash: the manifest itself, and the
#: creation time (so that identical input gives an identical manifest).
_UNHASHED_ATTRS = ("manifest", "created")


#: zstd at zarr's default level (the bytes compressed as before), then a CRC-32C of the
#: compressed chunk, checked on read before the decompressor sees the bytes (it detects every
#: single-bit flip and burst up to 32 bits; the manifest's content hash covers the rest).
_COMPRESSORS = (ZstdCodec(level=0, checksum=False), Crc32cCodec())


#: Info entries that measure time: kept apart under ``timings/`` so that ``scalars/`` and the
#: core arrays are byte-identical between runs and worker counts.
_VOLATILE_SUFFIXES = ("_time_s", "_seconds", "_elapsed", "_wall_time")


_VOLATILE_NAMES = ("build_time", "elapsed", "seconds", "wall_time")


def _is_volatile(name: str) -> bool:
    return name.endswith(_VOLATILE_SUFFIXES) or name in _VOLATILE_NAMES


# --------------------------------------------------------------------------------- errors
_REBUILD = "delete the store and re-run the job that writes it (docs/store_schema.md)"


class StoreError(IsostaticError):
    """A store cannot be used. ``path`` is the store, ``array`` the array concerned (or None)."""

    def __init__(self, message: str, path: str | os.PathLike, array: str | None = None):
        super().__init__(message)
        self.path = str(path)
        self.array = array


class IncompleteStoreError(StoreError, FileNotFoundError):
    """A store is missing, lacks its completion marker or its manifest (a crashed or running
    write, or a store written before manifests existed)."""


class CorruptStoreError(StoreError):
    """A complete store does not match its manifest: a chunk or metadata file is missing,
    truncated or altered."""


class StoreLockedError(StoreError):
    """Another writer holds the store's lock. ``holder`` is its record (pid, host, started)."""

    def __init__(self, path: str | os.PathLike, holder: Mapping[str, Any]):
        who = f"pid {holder.get('pid', '?')} on host {holder.get('host', '?')!r}"
        super().__init__(
            f"store {str(path)!r} is being written by another writer ({who}, since "
            f"{holder.get('started', '?')}); wait for it, or stop that process. Two writers of "
            "one store mean two jobs make the same output (e.g. an orphaned job of a killed "
            "run): the lock file is released when the writer exits",
            path,
        )
        self.holder = dict(holder)


def _incomplete(path: Path, what: str) -> IncompleteStoreError:
    return IncompleteStoreError(
        f"store {str(path)!r} is not a complete store: {what}; {_REBUILD}", path
    )


def _corrupt(path: Path, array: str | None, what: str) -> CorruptStoreError:
    where = f"array {array!r}" if array is not None else "root metadata"
    return CorruptStoreError(
        f"store {str(path)!r} is damaged: {where}: {what}; {_REBUILD}", path, array
    )


# ---------------------------------------------------------------------------------- utils
def _package_version() -> str:
    return package_version()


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


def _json_hash(value: Any) -> str:
    """SHA-256 of the canonical JSON text of ``value`` (sorted keys, no spaces)."""
    text = json.dumps(value, sort_keys=True, separators=(",", ":"), allow_nan=False)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def content_hash(data: np.ndarray) -> str:
    """SHA-256 of an array's decoded contents, as recorded in a store's manifest.

    Numbers and booleans: the C-order little-endian bytes. Strings: the int64 little-endian
    UTF-8 lengths of the elements in C order, then their UTF-8 bytes (unambiguous for any
    strings). Shape and data type are checked separately.

    Parameters
    ----------
    data : ndarray, any shape; numeric, bool or string (``str_``, object or ``StringDType``)

    Returns
    -------
    str
        64 hexadecimal digits.
    """
    h = hashlib.sha256()
    if data.dtype.kind in "UOT":
        items = [str(s).encode("utf-8") for s in data.reshape(-1).tolist()]
        h.update(np.array([len(b) for b in items], dtype="<i8").tobytes())
        h.update(b"".join(items))
    else:
        flat = np.ascontiguousarray(data, dtype=data.dtype.newbyteorder("<")).reshape(-1)
        h.update(flat.view(np.uint8))
    return h.hexdigest()


def fill_value_for(dtype: np.dtype) -> Any:
    """Fill value of a stored array of ``dtype`` (what a missing chunk reads as in plain zarr).

    NaN for floating and complex types, the most negative value for signed integers, the
    largest for unsigned integers, False for booleans, :data:`STRING_FILL` for strings.
    """
    dtype = np.dtype(dtype)
    if dtype.kind in "fc":
        return float("nan")
    if dtype.kind == "i":
        return int(np.iinfo(dtype).min)
    if dtype.kind == "u":
        return int(np.iinfo(dtype).max)
    if dtype.kind == "b":
        return False
    if dtype.kind in "UOT":
        return STRING_FILL
    raise ValueError(f"dtype {dtype} cannot be stored (numbers, booleans and strings only)")


def _zarr_dtype_name(dtype: np.dtype) -> str:
    """The zarr v3 ``data_type`` name of a prepared array (numpy name; ``string`` for text)."""
    return "string" if dtype.kind in "UOT" else np.dtype(dtype).name


def _chunk_shape(shape: tuple[int, ...]) -> tuple[int, ...]:
    """Chunks of whole rows, at most :data:`CHUNK_ROWS` rows (one writer, so no chunk races)."""
    return (max(1, min(shape[0], CHUNK_ROWS)), *(max(1, s) for s in shape[1:]))


def _n_chunks(shape: Sequence[int], chunks: Sequence[int]) -> int:
    if any(s == 0 for s in shape):
        return 0
    return math.prod(-(-s // c) for s, c in zip(shape, chunks, strict=True))


def _chunk_files(array_dir: Path) -> tuple[int, int]:
    """(number, total bytes) of the chunk files of an array (``<array>/c/...``)."""
    count = size = 0
    for root, _, files in os.walk(array_dir / "c"):
        for name in files:
            count += 1
            size += os.stat(os.path.join(root, name)).st_size
    return count, size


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
            "package_version": _package_version(),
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


# ------------------------------------------------------------------------------------ reading
def _root_metadata(path: Path) -> dict[str, Any]:
    """The parsed root ``zarr.json``; IncompleteStoreError when missing, unreadable or unmarked."""
    meta_path = path / "zarr.json"
    if not path.exists() and _siblings(path, "old"):
        raise IncompleteStoreError(
            f"store {str(path)!r} is missing, but the previous complete store survives as "
            f"{str(_siblings(path, 'old')[-1])!r} (a writer crashed between its two renames); "
            "the next write restores it first, or run `python -m isostatic.workflow.stores "
            f"--recover {path!s}` to restore it now",
            path,
        )
    if not meta_path.is_file():
        raise _incomplete(path, "no zarr.json (missing, or written by a crashed job)")
    try:
        meta = json.loads(meta_path.read_text())
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise _incomplete(path, f"zarr.json is unreadable ({exc})") from exc
    attrs = meta.get("attributes") if isinstance(meta, dict) else None
    if not isinstance(attrs, dict) or attrs.get("complete") is not True:
        raise _incomplete(path, "no completion marker (written by a crashed or running job)")
    manifest = attrs.get("manifest")
    if not isinstance(manifest, dict) or not isinstance(manifest.get("arrays"), dict):
        raise _incomplete(
            path, "no manifest (its write did not finish, or an older version wrote it)"
        )
    if manifest.get("version") != MANIFEST_VERSION:
        raise _incomplete(
            path,
            f"manifest version {manifest.get('version')!r}; this package reads {MANIFEST_VERSION}",
        )
    return meta


def _array_summary(meta: Mapping[str, Any]) -> dict[str, Any]:
    """The parts of an array's zarr metadata that the manifest records."""
    grid = meta.get("chunk_grid", {}).get("configuration", {})
    return {
        "shape": list(meta.get("shape", [])),
        "dtype": meta.get("data_type"),
        "chunk_shape": list(grid.get("chunk_shape", [])),
        "attrs_sha256": _json_hash(meta.get("attributes", {})),
    }


def _check_layout(path: Path, meta: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Cheap checks against the manifest (no chunk is read); returns the manifest's arrays."""
    attrs = meta["attributes"]
    manifest = attrs["manifest"]
    hashed = {k: v for k, v in attrs.items() if k not in _UNHASHED_ATTRS}
    if _json_hash(hashed) != manifest.get("attrs_sha256"):
        raise _corrupt(path, None, "root attributes differ from the manifest's hash")
    entries: dict[str, dict[str, Any]] = manifest["arrays"]
    consolidated = (meta.get("consolidated_metadata") or {}).get("metadata") or {}
    listed = {k for k, v in consolidated.items() if v.get("node_type") == "array"}
    if consolidated and listed != set(entries):
        extra = sorted(listed ^ set(entries))
        raise _corrupt(path, extra[0], "consolidated metadata and manifest list different arrays")
    for name, entry in entries.items():
        array_meta = path / name / "zarr.json"
        try:
            own = json.loads(array_meta.read_text())
        except FileNotFoundError:
            raise _corrupt(path, name, "its zarr.json is missing") from None
        except (OSError, UnicodeDecodeError, ValueError) as exc:
            raise _corrupt(path, name, f"its zarr.json is unreadable ({exc})") from exc
        expected = {k: entry.get(k) for k in ("shape", "dtype", "chunk_shape", "attrs_sha256")}
        for source, array_meta_dict in (
            ("zarr.json", own),
            ("consolidated", consolidated.get(name)),
        ):
            if array_meta_dict is None:
                continue
            found = _array_summary(array_meta_dict)
            if found != expected:
                diff = sorted(k for k in expected if found[k] != expected[k])
                raise _corrupt(path, name, f"{source} metadata differs from the manifest in {diff}")
        count, size = _chunk_files(path / name)
        if count != entry.get("n_chunks"):
            raise _corrupt(
                path, name, f"{count} chunk files, the manifest lists {entry.get('n_chunks')}"
            )
        if size != entry.get("stored_bytes"):
            raise _corrupt(
                path, name, f"{size} stored bytes, the manifest lists {entry.get('stored_bytes')}"
            )
    return entries


class _Store:
    """An opened, layout-checked store: the zarr group, its manifest entries and its path."""

    def __init__(
        self,
        path: str | os.PathLike,
        schema: str | None,
        expect: Mapping[str, Any] | None = None,
    ):
        self.path = Path(path)
        meta = _root_metadata(self.path)
        self.entries = _check_layout(self.path, meta)
        try:
            self.group = zarr.open_group(str(self.path), mode="r", zarr_format=3)
        except (OSError, ValueError, KeyError, TypeError) as exc:
            raise _corrupt(self.path, None, f"zarr cannot open it ({exc})") from exc
        self.attrs = {k: v for k, v in meta["attributes"].items() if k != "manifest"}
        self.manifest = meta["attributes"]["manifest"]
        if schema is not None and self.attrs.get("schema") != schema:
            raise ValueError(
                f"{str(path)!r} has schema {self.attrs.get('schema')!r}, expected {schema!r}"
            )
        version = self.attrs.get("schema_version")
        if version != SCHEMA_VERSION:
            raise ValueError(
                f"{str(path)!r} has schema_version {version!r}; this package reads {SCHEMA_VERSION}"
            )
        self.identity = identity_from_attrs(self.attrs)
        check_identity(self.path, self.identity, expect)

    def names(self, prefix: str = "") -> list[str]:
        """Manifest array names directly under ``prefix`` (``""``: the root), sorted."""
        depth = prefix.count("/")
        return sorted(n for n in self.entries if n.startswith(prefix) and n.count("/") == depth)

    def array_attrs(self, name: str) -> dict[str, Any]:
        return dict(self.group[name].attrs)

    def read(self, name: str) -> np.ndarray:
        """The whole array ``name``, decoded (strings as ``str_``) and hash-checked."""
        if name not in self.entries:
            raise _corrupt(self.path, name, "not in the manifest")
        try:
            data = _decode(self.group[name][...])
        except (ValueError, RuntimeError, OSError, KeyError) as exc:
            # crc32c mismatch (ValueError), zstd failure (RuntimeError), unreadable file ...
            raise _corrupt(
                self.path, name, f"a chunk cannot be decoded ({type(exc).__name__}: {exc})"
            ) from exc
        if content_hash(data) != self.entries[name]["sha256"]:
            raise _corrupt(self.path, name, "decoded contents differ from the manifest's hash")
        return data


def _decode(data: np.ndarray) -> np.ndarray:
    """zarr returns strings as numpy ``StringDType``; hand out plain ``str_`` arrays."""
    if data.dtype.kind != "T":
        return data
    return np.array(data.tolist(), dtype=str) if data.size else np.zeros(data.shape, "<U1")


def verify_store(
    path: str | os.PathLike, *, data: bool = True, expect: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Check a store against its manifest; raise if it is incomplete or damaged.

    Parameters
    ----------
    path : path-like
        The store directory.
    data : bool
        Also decode every array (checking every chunk's CRC-32C) and compare its content hash
        (about 1 s for 1,000 packs of 1,000 beads). False: the layout only (metadata, chunk
        counts and stored bytes; milliseconds).
    expect : mapping, optional
        Identity fields the store must have (:func:`isostatic.workflow.identity.check_identity`),
        e.g. from :func:`expected_identity`.

    Returns
    -------
    dict
        The manifest.

    Raises
    ------
    IncompleteStoreError
        Missing store, no completion marker, no or unreadable manifest.
    CorruptStoreError
        Anything that differs from the manifest; the message names the store and the array.
    StoreIdentityError
        The store's identity differs from ``expect``.
    """
    store = _Store(path, None, expect)
    if data:
        for name in store.entries:
            store.read(name)
    return store.manifest


def is_complete(path: str | os.PathLike, *, data: bool = True) -> bool:
    """True when ``path`` is a complete store that passes :func:`verify_store`.

    A job that resumes by checking its output calls this: a damaged store counts as absent and is
    rebuilt. ``data=False`` checks the layout only.
    """
    try:
        verify_store(path, data=data)
    except (StoreError, ValueError):
        return False
    return True


def read_attrs(
    path: str | os.PathLike, *, expect: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """Root attributes of a complete store (layout checked; the ``manifest`` left out).

    ``expect``: identity fields the store must have (else :class:`StoreIdentityError`).
    """
    return dict(_Store(path, None, expect).attrs)


def read_identity(path: str | os.PathLike) -> dict[str, Any]:
    """The identity record of a complete store (fields drawn from older stores' attributes)."""
    return _Store(path, None).identity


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


def read_arrays(
    path: str | os.PathLike, *, expect: Mapping[str, Any] | None = None
) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a store written by :func:`write_arrays`: ``(arrays, attrs)`` (hash-checked).

    Ragged entries come back as lists of per-item arrays (their ``_offsets`` are consumed). The
    ``manifest`` is left out of ``attrs``. ``expect``: as for :func:`read_ensemble`.
    """
    store = _Store(path, None, expect)
    attrs = dict(store.attrs)
    out: dict[str, Any] = {name: store.read(name) for name in sorted(store.entries)}
    for name in attrs.get("ragged", []):
        out[name] = csr_split(out[name], out.pop(f"{name}_offsets"))
    return out, attrs


def read_group(
    path: str | os.PathLike, group: str = "", *, expect: Mapping[str, Any] | None = None
) -> tuple[dict[str, tuple[tuple[str, ...], np.ndarray, dict[str, Any]]], dict[str, Any]]:
    """The arrays of one group of a store, with their dimension names (hash-checked).

    Parameters
    ----------
    path : path-like
    group : str
        ``""`` for the root, else a subgroup (``"scalars"``, ``"failures"``, ...).
    expect : mapping, optional
        As for :func:`read_ensemble`.

    Returns
    -------
    arrays : dict name -> (dims, data, attrs)
        The group's arrays by their name within the group; ``dims`` from the stored
        ``dimension_names`` (stores written before them: :func:`array_layout`).
    attrs : dict
        The store's root attributes (``manifest`` left out).
    """
    store = _Store(path, None, expect)
    prefix = f"{group.strip('/')}/" if group.strip("/") else ""
    schema = str(store.attrs.get("schema", ARRAYS_SCHEMA))
    out = {}
    for full in store.names(prefix):
        data = store.read(full)
        dims = getattr(store.group[full].metadata, "dimension_names", None)
        if not dims or None in dims:
            dims = array_layout(schema, full, data.ndim)[0]
        out[full[len(prefix) :]] = (tuple(dims), data, store.array_attrs(full))
    return out, dict(store.attrs)


def group_names(path: str | os.PathLike) -> list[str]:
    """The subgroups of a store that hold arrays (``""``: the root, when it holds any)."""
    store = _Store(path, None)
    return sorted({name.rpartition("/")[0] for name in store.entries})


# ------------------------------------------------------------------------------------ command
def _stores_under(paths: Iterable[str]) -> list[Path]:
    found = []
    for p in map(Path, paths):
        if p.name.endswith(".zarr") or (p / "zarr.json").exists():
            found.append(p)
        elif p.is_dir():
            found.extend(
                q for q in sorted(p.rglob("*.zarr")) if q.is_dir() and not q.name.startswith(".")
            )
        else:
            found.append(p)
    return found


def expected_identity(path: str | os.PathLike, config: Mapping[str, Any]) -> dict[str, Any]:
    """What a store at ``path`` must record, by the sweep of a validated ``config``.

    The store's file stem names its sweep point and its folder the family (a folder may carry a
    suffix, e.g. ``responses/isotropic_floor/<point>.zarr``): such a store must record that
    point's id and parameters and the config's seed. A store that names no sweep point (e.g. the
    null-stress maps) must only record the seed.

    Returns
    -------
    dict
        ``expect`` for :func:`verify_store`.
    """
    from isostatic.workflow.config import sweep_points

    path = Path(path)
    stem = path.name.removesuffix(".zarr")
    folder = path.parent.name
    points = [p for p in sweep_points(config) if p.name == stem and folder.startswith(p.family)]
    expect: dict[str, Any] = {"config_seed": int(config["seed"])}
    if len(points) == 1:
        expect["point_id"] = points[0].id
        expect["parameters"] = dict(points[0].parameters)
    return expect


def _check_one(store: Path, args: argparse.Namespace, config: Mapping[str, Any] | None) -> str:
    """``""`` when the store passes, else the reason."""
    try:
        if args.recover and recover_store(store) is not None:
            print(f"restored {store} from the copy a crashed overwrite left")
        expect = None
        if config is not None:
            expect = expected_identity(store, config)
            if "config_seed" not in read_identity(store):
                expect.pop("config_seed")  # a store of no seeded job
        verify_store(store, data=not args.layout_only, expect=expect)
    except (StoreError, StoreIdentityError, ValueError) as exc:
        return str(exc)
    return ""


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isostatic.workflow.stores [--layout-only] [--config C] PATH...``: verify stores.

    Each PATH is a store or a folder searched for ``*.zarr`` stores. Prints one line per store
    (``ok`` or the error) and exits with 1 when any store is incomplete, damaged, or (with
    ``--config``) made for another sweep point or seed than the config gives for its path.
    """
    parser = argparse.ArgumentParser(
        prog="python -m isostatic.workflow.stores",
        description="Verify zarr stores against their manifests (docs/store_schema.md).",
    )
    parser.add_argument("paths", nargs="+", help="stores, or folders holding *.zarr stores")
    parser.add_argument(
        "--layout-only", action="store_true", help="check metadata and chunk files, not contents"
    )
    parser.add_argument(
        "--config", help="YAML config: check each store's identity against its sweep point"
    )
    parser.add_argument(
        "--recover",
        action="store_true",
        help="first restore stores that a crashed overwrite left as hidden .old-* folders",
    )
    args = parser.parse_args(argv)
    config = None
    if args.config:
        from isostatic.workflow.config import load_config

        config = load_config(args.config)
    bad = 0
    for store in _stores_under(args.paths):
        error = _check_one(store, args, config)
        if error:
            bad += 1
            print(f"BAD  {store}: {error}")
        else:
            print(f"ok   {store}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
