"""Result JSON, CSV and text files, written atomically (a killed job never leaves one that looks
complete).

A result written with ``identity=`` carries it under the top-level key ``"identity"`` (see
:mod:`isostatic.workflow.identity`); :func:`read_json` with ``expect=`` checks it.
"""

from __future__ import annotations

import contextlib
import csv
import io
import json
import math
import os
import tempfile
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.workflow.identity import check_identity, identity_from_attrs

__all__ = [
    "atomic_path",
    "json_safe",
    "read_csv_rows",
    "read_json",
    "write_csv_atomic",
    "write_json_atomic",
    "write_text_atomic",
]


def json_safe(value: Any) -> Any:
    """JSON-safe copy: NaN/inf -> None, numpy scalars and arrays -> Python, tuples -> lists."""
    if isinstance(value, dict):
        return {str(k): json_safe(x) for k, x in value.items()}
    if isinstance(value, (list, tuple)):
        return [json_safe(x) for x in value]
    if isinstance(value, np.ndarray):
        return json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def write_json_atomic(
    path: str | os.PathLike,
    data: Any,
    *,
    safe: bool = False,
    indent: int = 2,
    allow_nan: bool = True,
    identity: Mapping[str, Any] | None = None,
) -> Path:
    """Write ``data`` as JSON to a temporary file beside ``path``, then rename it over ``path``.

    Parameters
    ----------
    path : path
        Target file; its folder is created.
    data : JSON-serialisable
    safe : bool
        Pass ``data`` through :func:`json_safe` first (non-finite floats become null).
    indent : int
    allow_nan : bool
        False: a NaN or infinity raises ValueError (and nothing is written).
    identity : mapping, optional
        Identity record (:func:`isostatic.workflow.identity.identity_record`) stored under the
        top-level key ``"identity"``; ``data`` must then be a mapping without that key.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    if identity is not None:
        if not isinstance(data, Mapping):
            raise TypeError(f"{str(path)!r}: an identity needs a JSON object, not {type(data)}")
        if "identity" in data:
            raise ValueError(f"{str(path)!r}: data already has an 'identity' key")
        data = {**data, "identity": dict(identity)}
    text = json.dumps(json_safe(data) if safe else data, indent=indent, allow_nan=allow_nan)
    return write_text_atomic(path, text + "\n")


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp") -> Iterator[str]:
    """A temporary file beside ``path`` (folder created) to write; renamed onto ``path`` when the
    block ends, removed when it raises. Every result file and figure is written through it."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


def write_text_atomic(path: str | os.PathLike, text: str) -> Path:
    """Write ``text`` to a temporary file beside ``path`` (folder created), then rename it."""
    with atomic_path(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(text)
    return Path(path)


def write_csv_atomic(
    path: str | os.PathLike, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]
) -> Path:
    """Write ``rows`` as CSV with the header ``columns``, atomically; NaN floats as empty cells."""
    buffer = io.StringIO(newline="")
    writer = csv.DictWriter(buffer, fieldnames=list(columns))
    writer.writeheader()
    for row in rows:
        writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v)
                         for k, v in row.items()})  # fmt: skip
    return write_text_atomic(path, buffer.getvalue())


def read_csv_rows(path: str | os.PathLike, *, delimiter: str = ",") -> list[dict[str, str]] | None:
    """The rows of a CSV (or, with ``delimiter="\\t"``, TSV) file as dicts; None without it."""
    path = Path(path)
    if not path.exists():
        return None
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh, delimiter=delimiter))


def read_json(path: str | os.PathLike, *, expect: Mapping[str, Any] | None = None) -> Any:
    """Read a JSON result; with ``expect``, check its identity first.

    Parameters
    ----------
    path : path
    expect : mapping, optional
        Identity fields the result must have (e.g. ``{"point_id": ..., "config_seed": 2012}``);
        a result without an ``"identity"`` key is checked against its top-level keys of the same
        names.

    Returns
    -------
    object
        The parsed JSON (NaN tokens as float NaN).

    Raises
    ------
    isostatic.workflow.identity.StoreIdentityError
        A field differs; the message names the file, the field and both values.
    """
    data = json.loads(Path(path).read_text())
    if expect:
        stored = identity_from_attrs(data) if isinstance(data, Mapping) else {}
        check_identity(path, stored, expect)
    return data
