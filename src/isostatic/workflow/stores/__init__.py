"""Zarr v3 stores of the workflow: one group per sweep point, ragged data in CSR layout.

The layout of every store kind, its integrity guarantees (one writer under a lock, an atomic
rename, CRC-32C chunks, fill values that are not data, a manifest with content hashes, an
``identity`` record), how to open a store with zarr or xarray and how to repair one are described
once, in ``docs/store_schema.md`` (checked against real stores by ``tests/workflow``).
``python -m isostatic.workflow.stores [--config CONFIG] STORE...`` verifies stores from the
shell; the public, user-facing readers are in :mod:`isostatic.workflow.readers`.

Modules (import from this package; the ``_`` modules are its implementation): ``_layout``
(schemas, :data:`LAYOUTS`, chunking, codecs), ``_errors``, ``_encoding`` (attributes, hashes,
fill values, CSR), ``_write`` (lock, atomic rename, manifest), ``_read`` (manifest checks,
hash-checked reads), ``_ensemble`` (networks <-> ensemble stores), ``_responses`` (response
stores as the jobs use them), ``_cli`` (the checker).
"""

from __future__ import annotations

from isostatic.workflow.identity import StoreIdentityError
from isostatic.workflow.stores._cli import expected_identity, main
from isostatic.workflow.stores._encoding import content_hash, csr_concatenate, csr_split
from isostatic.workflow.stores._ensemble import read_ensemble, read_scalars, write_ensemble
from isostatic.workflow.stores._errors import (
    CorruptStoreError,
    IncompleteStoreError,
    StoreError,
    StoreLockedError,
)
from isostatic.workflow.stores._layout import (
    ARRAYS_SCHEMA,
    ENSEMBLE_SCHEMA,
    INT_FILL,
    LAYOUTS,
    NULL_STRESS_SCHEMA,
    RESPONSE_SCHEMA,
    SCHEMA_VERSION,
    STRING_FILL,
    array_layout,
)
from isostatic.workflow.stores._read import (
    group_names,
    is_complete,
    read_arrays,
    read_attrs,
    read_group,
    read_identity,
    store_fingerprint,
    verify_store,
)
from isostatic.workflow.stores._responses import (
    quiet_snakemake_marker,
    read_packs,
    read_responses,
    response_attrs,
    write_responses,
)
from isostatic.workflow.stores._write import recover_store, write_arrays

__all__ = [
    "ARRAYS_SCHEMA",
    "ENSEMBLE_SCHEMA",
    "INT_FILL",
    "LAYOUTS",
    "NULL_STRESS_SCHEMA",
    "RESPONSE_SCHEMA",
    "SCHEMA_VERSION",
    "STRING_FILL",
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
    "group_names",
    "is_complete",
    "main",
    "quiet_snakemake_marker",
    "read_arrays",
    "read_attrs",
    "read_ensemble",
    "read_group",
    "read_identity",
    "read_packs",
    "read_responses",
    "read_scalars",
    "recover_store",
    "response_attrs",
    "store_fingerprint",
    "verify_store",
    "write_arrays",
    "write_ensemble",
    "write_responses",
]
