"""The errors of the stores: incomplete, damaged and locked stores."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from isostatic.errors import IsostaticError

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
