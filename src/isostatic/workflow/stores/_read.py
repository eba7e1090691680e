"""Reading: the layout checks against the manifest, hash-checked decoding, identity checks."""

from __future__ import annotations

import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from isostatic.workflow.identity import check_identity, identity_from_attrs
from isostatic.workflow.stores._encoding import _chunk_files, _json_hash, content_hash, csr_split
from isostatic.workflow.stores._errors import (
    IncompleteStoreError,
    StoreError,
    _corrupt,
    _incomplete,
)
from isostatic.workflow.stores._layout import (
    _UNHASHED_ATTRS,
    ARRAYS_SCHEMA,
    MANIFEST_VERSION,
    SCHEMA_VERSION,
    array_layout,
)
from isostatic.workflow.stores._write import _siblings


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


def store_fingerprint(path: str | os.PathLike) -> str:
    """SHA-256 of a complete store's manifest (the hashes of its root attributes and of every
    array's contents): a file computed from the store records it, and its reader compares it
    with the store's as it is now (layout checked, no chunk read)."""
    return _json_hash(_Store(path, None).manifest)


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
