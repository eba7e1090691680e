"""Ensemble and response stores: one zarr v3 group per sweep point, ragged data in CSR layout.

A store is a directory that plain ``zarr`` (>= 3) reads without this package. It is written
once, by one writer, atomically: everything goes to a hidden temporary sibling
(``.<name>.partial-<hex>``), the manifest and the completion marker ``complete = true`` are
written last, and the directory is then renamed to its final name. A store therefore exists
under its final name only when it is complete; a crash leaves at most a ``.partial`` sibling,
removed by the next write.

Integrity
---------
A store cannot pass a missing or damaged chunk off as data:

* every chunk is written (also chunks equal to the fill value) and ends in a CRC-32C checksum
  (zarr's ``crc32c`` codec after ``zstd``), which zarr checks before decompressing;
* fill values are what a missing chunk reads as in plain zarr: NaN for floats,
  :data:`INT_FILL` (the most negative value) for signed and the largest value for unsigned
  integers, :data:`STRING_FILL` for strings; the writer refuses integer or string data equal to
  its fill value. NaN can be data (e.g. ``box`` of a pack without a box) and booleans have no
  spare value, so for those only the manifest tells;
* the root attribute ``manifest`` (written last, with ``complete``) lists every array with its
  shape, data type, chunk shape, chunk count, stored bytes, a SHA-256 of its attributes and a
  SHA-256 of its decoded contents (:func:`content_hash`), plus a SHA-256 of the other root
  attributes (except ``created``).

Every reader checks the layout first (manifest present; each array's metadata, chunk files and
stored bytes as listed: cheap, no data read) and hashes every array it decodes against the
manifest (about 0.1 s per 60 MB). A damaged store raises :class:`CorruptStoreError`, a missing,
unfinished or manifest-less one :class:`IncompleteStoreError`, both naming the store and (where
it applies) the array. :func:`verify_store` checks everything; :func:`is_complete` is False for
a store that fails it, so a job that resumes by checking its output (the build job) rebuilds it.

The root group carries zarr's consolidated metadata: zarr then never lists the directory, so the
``.snakemake_timestamp`` file Snakemake leaves in every ``directory()`` output is ignored
without a warning, by this package and by plain zarr.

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
entry; their value is NaN, False or ""). Non-scalar info entries that fit in JSON go to
``scalars/info_json`` (one JSON object per pack, source "info_json").

Root attributes: ``schema``, ``schema_version``, ``complete`` (true), ``manifest``, ``created``
(ISO 8601, UTC), ``package_version``, ``n_packs``, ``units``, ``family``, ``parameters``,
``config_seed``, plus whatever the writer adds (e.g. ``n_requested``, ``n_failed``,
``failure_rate``, ``failures``).

Generic array stores (``schema = "isostatic.arrays"`` unless the writer names its own, e.g.
``"isostatic.responses"``)
------------------------------------------------------
:func:`write_arrays` stores named arrays (``"a/b"`` names make subgroups). A list of per-item
arrays is stored ragged: the concatenation along axis 0 as ``<name>`` and ``<name>_offsets``
(P+1,) int64; the root attribute ``ragged`` lists such names.

The full description, with an example reading a store with plain zarr and how to rebuild a
damaged store, is in ``docs/store_schema.md``. ``python -m isostatic.workflow.stores STORE...``
verifies stores from the shell.

Why one long module: the writer, the readers and the manifest verification implement one on-disk
format and must change together (a split would let a writer and its verifier drift apart).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import hashlib
import json
import math
import os
import shutil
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

__all__ = [
    "ARRAYS_SCHEMA",
    "CHUNK_ROWS",
    "ENSEMBLE_SCHEMA",
    "INT_FILL",
    "MANIFEST_VERSION",
    "SCHEMA_VERSION",
    "STRING_FILL",
    "UNITS",
    "CorruptStoreError",
    "IncompleteStoreError",
    "StoreError",
    "content_hash",
    "csr_concatenate",
    "csr_split",
    "fill_value_for",
    "is_complete",
    "read_arrays",
    "read_attrs",
    "read_ensemble",
    "read_scalars",
    "verify_store",
    "write_arrays",
    "write_ensemble",
]


ENSEMBLE_SCHEMA = "isostatic.workflow.jobs.build"


ARRAYS_SCHEMA = "isostatic.arrays"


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
    try:
        from importlib.metadata import PackageNotFoundError, version

        return version("isostatic")
    except PackageNotFoundError:  # pragma: no cover - only without an installed distribution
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
def _partial_siblings(path: Path) -> list[Path]:
    return sorted(path.parent.glob(f".{path.name}.partial-*"))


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


def _write_one(group: zarr.Group, name: str, data: np.ndarray, attrs: Mapping[str, Any]) -> None:
    """Write one prepared array (:func:`_prepare`) as a few large chunks, every chunk stored."""
    arr = group.create_array(
        name,
        shape=data.shape,
        dtype=str if data.dtype.kind == "U" else data.dtype,
        chunks=_chunk_shape(data.shape),
        fill_value=fill_value_for(data.dtype),
        compressors=_COMPRESSORS,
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


def write_arrays(
    path: str | os.PathLike,
    arrays: Mapping[str, np.ndarray | Sequence[np.ndarray]],
    attrs: Mapping[str, Any],
    *,
    array_attrs: Mapping[str, Mapping[str, Any]] | None = None,
    overwrite: bool = False,
    schema: str = ARRAYS_SCHEMA,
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
        be given).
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
    clash = _RESERVED_ATTRS & set(attrs)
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
            prepared[name] = _prepare(name, data)
            prepared[f"{name}_offsets"] = _prepare(f"{name}_offsets", offsets)
            ragged.append(name)
        else:
            prepared[name] = _prepare(name, np.asarray(value))
    unknown = set(array_attrs) - set(prepared)
    if unknown:
        raise ValueError(f"array_attrs names arrays that are not written: {sorted(unknown)}")
    if path.exists() and not overwrite:
        raise FileExistsError(f"store {str(path)!r} exists; pass overwrite=True to replace it")
    entries = {
        name: _manifest_entry(data, array_attrs.get(name, {})) for name, data in prepared.items()
    }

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
def _root_metadata(path: Path) -> dict[str, Any]:
    """The parsed root ``zarr.json``; IncompleteStoreError when missing, unreadable or unmarked."""
    meta_path = path / "zarr.json"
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

    def __init__(self, path: str | os.PathLike, schema: str | None):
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


def verify_store(path: str | os.PathLike, *, data: bool = True) -> dict[str, Any]:
    """Check a store against its manifest; raise if it is incomplete or damaged.

    Parameters
    ----------
    path : path-like
        The store directory.
    data : bool
        Also decode every array (checking every chunk's CRC-32C) and compare its content hash
        (about 1 s for 1,000 packs of 1,000 beads). False: the layout only (metadata, chunk
        counts and stored bytes; milliseconds).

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
    """
    store = _Store(path, None)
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


def read_attrs(path: str | os.PathLike) -> dict[str, Any]:
    """Root attributes of a complete store (layout checked; the ``manifest`` left out)."""
    return dict(_Store(path, None).attrs)


def read_scalars(path: str | os.PathLike) -> dict[str, np.ndarray]:
    """Per-pack arrays under ``scalars/`` of a complete ensemble store (hash-checked).

    String arrays are returned as numpy ``str_`` arrays; ``info_json`` is left encoded. Timing
    entries (under ``timings/``) are included under their names.
    """
    store = _Store(path, ENSEMBLE_SCHEMA)
    out = {}
    for group_name in ("scalars", "timings"):
        for name in store.names(f"{group_name}/"):
            out[name.split("/", 1)[1]] = store.read(name)
    return out


def read_ensemble(path: str | os.PathLike) -> list[ContactNetwork]:
    """Rebuild the networks of a complete ensemble store, in pack order (hash-checked).

    ``info`` of each network holds its scalar info entries and its ``info_json`` entries (JSON
    types: tuples come back as lists), exactly as written.
    """
    store = _Store(path, ENSEMBLE_SCHEMA)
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


def read_arrays(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """Read a store written by :func:`write_arrays`: ``(arrays, attrs)`` (hash-checked).

    Ragged entries come back as lists of per-item arrays (their ``_offsets`` are consumed). The
    ``manifest`` is left out of ``attrs``.
    """
    store = _Store(path, None)
    attrs = dict(store.attrs)
    out: dict[str, Any] = {name: store.read(name) for name in sorted(store.entries)}
    for name in attrs.get("ragged", []):
        out[name] = csr_split(out[name], out.pop(f"{name}_offsets"))
    return out, attrs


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


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m isostatic.workflow.stores [--layout-only] PATH...``: verify stores.

    Each PATH is a store or a folder searched for ``*.zarr`` stores. Prints one line per store
    (``ok`` or the error) and exits with 1 when any store is incomplete or damaged.
    """
    parser = argparse.ArgumentParser(
        prog="python -m isostatic.workflow.stores",
        description="Verify zarr stores against their manifests (docs/store_schema.md).",
    )
    parser.add_argument("paths", nargs="+", help="stores, or folders holding *.zarr stores")
    parser.add_argument(
        "--layout-only", action="store_true", help="check metadata and chunk files, not contents"
    )
    args = parser.parse_args(argv)
    bad = 0
    for store in _stores_under(args.paths):
        try:
            verify_store(store, data=not args.layout_only)
        except (StoreError, ValueError) as exc:
            bad += 1
            print(f"BAD  {store}: {exc}")
        else:
            print(f"ok   {store}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
