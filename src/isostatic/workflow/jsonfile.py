"""Result JSON files, written atomically (a killed job never leaves one that looks complete)."""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["json_safe", "write_json_atomic"]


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
) -> None:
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
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(json_safe(data) if safe else data, indent=indent, allow_nan=allow_nan)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text + "\n")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
