"""Which code made a result (issue 28, items 2 and 3): the library's content hash and the
per-point stamp files that make Snakemake re-run when it, the seed or the pack count changes.

How params, stamps and the code hash decide what re-runs, and ``provenance.code`` pins the code
version, is described in ``docs/workflow.md`` ("What re-runs"). The Snakefile rewrites a stamp
(``results/.stamps/<point id>.json``) at parse time only when its content changes; a dry run
(``snakemake -n``) of an edited config rewrites the stamps it changes too, so that the plan it
prints is the plan of a real run.
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

__all__ = ["EXCLUDED", "code_hash", "code_version", "write_stamp"]

#: Sub-packages whose source cannot change a result (I/O adapters and drawing).
EXCLUDED = ("workflow", "plotting")
_PACKAGE = Path(__file__).resolve().parents[1]


def code_hash(root: str | os.PathLike | None = None) -> str:
    """SHA-256 (first 16 hex digits) of the library and experiments source.

    Files are hashed in sorted order of their path relative to the package, each as its path
    and its bytes, so a rename counts as a change and the order of ``os.walk`` does not.

    Parameters
    ----------
    root : path-like, optional
        The package folder to hash; default: this installed ``isostatic``.
    """
    return _hash_of(str(Path(root).resolve()) if root is not None else str(_PACKAGE))


@functools.lru_cache(maxsize=8)
def _hash_of(root: str) -> str:
    # Cached per process and folder: the source does not change while a job runs.
    base = Path(root)
    digest = hashlib.sha256()
    for path in sorted(base.rglob("*.py")):
        rel = path.relative_to(base)
        if rel.parts[0] in EXCLUDED:
            continue
        digest.update(rel.as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return digest.hexdigest()[:16]


code_hash.cache_clear = _hash_of.cache_clear  # type: ignore[attr-defined]


def code_version(config: Mapping[str, Any]) -> str:
    """The code version of a validated config: :func:`code_hash` for ``provenance.code: auto``,
    else the pinned string."""
    pinned = config["provenance"]["code"]
    return code_hash() if pinned == "auto" else str(pinned)


def write_stamp(path: str | Path, record: Mapping[str, Any]) -> bool:
    """Write ``record`` as JSON to ``path`` unless the file already holds exactly that.

    Returns True when the file was (re)written, i.e. when its mtime moved. The write is atomic
    (a temporary file and ``os.replace``), so a killed run never leaves a half stamp.
    """
    from isostatic.workflow.jsonfile import write_text_atomic

    path = Path(path)
    text = json.dumps(record, indent=1, sort_keys=True) + "\n"
    with contextlib.suppress(FileNotFoundError):
        if path.read_text() == text:
            return False
    write_text_atomic(path, text)
    return True
