"""Response stores and ensembles as the jobs read and write them (layout:
``docs/store_schema.md``; arrays: :func:`isostatic.experiments.responses.response_arrays`)."""

from __future__ import annotations

import contextlib
import os
import warnings
from collections.abc import Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.experiments.responses import response_arrays
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import PackResponses
from isostatic.workflow.stores._ensemble import read_ensemble, read_scalars
from isostatic.workflow.stores._layout import RESPONSE_SCHEMA
from isostatic.workflow.stores._read import read_arrays
from isostatic.workflow.stores._write import write_arrays


@contextlib.contextmanager
def quiet_snakemake_marker() -> Iterator[None]:
    """Snakemake leaves ``.snakemake_timestamp`` in directory outputs; zarr warns about it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
        yield


def response_attrs(
    point, experiment: str, settings: ResponseSettings, seed: int, max_failure_rate: float, *,
    point_id: str | None = None, skipped: str = "", mean_coordination: float | None = None,
    **extra: Any,
) -> dict[str, Any]:  # fmt: skip
    """Root attributes of a response store before the counts of :func:`write_responses`.

    ``point`` is the sweep point (``family``, ``parameters``); a ``point_id`` other than its id
    names the store and records ``source_point``. ``mean_coordination``: Z = 2n/N of the
    prepared networks, mean over packs; ``extra`` entries come last.
    """
    ids = {"point_id": point.id} if point_id is None else {"point_id": point_id,
                                                           "source_point": point.id}  # fmt: skip
    return {
        "family": point.family, "experiment": experiment, **ids,
        "parameters": dict(point.parameters), "config_seed": int(seed), "depth": settings.depth,
        "requested_bin_width": settings.bin_width, "strip_height": settings.strip_height,
        "forcings_per_pack": settings.forcings, "forcing_rule": settings.describe(),
        "max_failure_rate": float(max_failure_rate), "skipped": skipped,
        "mean_coordination": mean_coordination, **extra,
    }  # fmt: skip


def write_responses(
    path: str | os.PathLike, results: Sequence[PackResponses], attrs: Mapping[str, Any]
) -> Path:
    """Write the realisations of a sweep point atomically; ``attrs`` plus the counts.

    Returns
    -------
    Path
        ``path``.
    """
    arrays = response_arrays(results)  # raises ValueError for no results
    n_ok = int(arrays["profiles"].shape[0])
    n_bad = int(arrays["failures/status"].shape[0])
    n_att = n_ok + n_bad
    meta = {
        **dict(attrs),
        "bin_width": float(results[0].bin_width),
        "n_packs": len(results),
        "n_attempted": n_att,
        "n_realisations": n_ok,
        "n_failed": n_bad,
        "failure_rate": n_bad / n_att if n_att else 0.0,
        "units": {"length": "mean bead diameter", "G": "per unit applied force"},
    }
    return write_arrays(path, arrays, meta, overwrite=True, schema=RESPONSE_SCHEMA)


def read_responses(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of a response store; string arrays as numpy ``str_``."""
    with quiet_snakemake_marker():
        arrays, attrs = read_arrays(path)
    if attrs.get("schema") != RESPONSE_SCHEMA:
        raise ValueError(f"{str(path)!r} has schema {attrs.get('schema')!r}, not a response store")
    return arrays, attrs


def read_packs(
    path: str | os.PathLike, expect: Mapping[str, Any] | None = None, packs: int | None = None,
    *, require: bool = False,
) -> tuple[list[ContactNetwork], np.ndarray]:  # fmt: skip
    """The networks and pack indices of an ensemble store.

    Parameters
    ----------
    path : path-like
    expect : mapping, optional
        Identity fields (e.g. :func:`~isostatic.workflow.identity.point_expectation`): a store
        of another point is refused.
    packs : int, optional
        Keep the first ``packs`` only.
    require : bool
        Raise :class:`~isostatic.errors.IsostaticError` for a store without packs.
    """
    with quiet_snakemake_marker():
        networks = read_ensemble(path, expect=expect)
        scalars = read_scalars(path)
    if require and not networks:
        raise IsostaticError(f"{path}: the ensemble store holds no pack")
    idx = np.asarray(scalars.get("pack_index", np.arange(len(networks))), dtype=np.int64)
    return networks[:packs], idx[:packs]
