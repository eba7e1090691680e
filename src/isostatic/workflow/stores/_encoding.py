"""How arrays and attributes are encoded: JSON attributes, content hashes, fill values,
chunk bookkeeping and the CSR layout of ragged data.
"""

from __future__ import annotations

import hashlib
import json
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.workflow.stores._layout import CHUNK_ROWS, STRING_FILL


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
