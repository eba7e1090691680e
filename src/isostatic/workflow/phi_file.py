"""The phi-estimates file of a sweep point: every light-cone estimator, computed once.

``results/fits/phi_estimates/<family>/<point>.json`` holds the point's
:class:`~isostatic.experiments.phi_estimators.PhiEstimates` (key ``"phi"``, bootstrap samples
included, :func:`~isostatic.experiments.phi_estimators.phi_estimates_record`), the response
store it was computed from with that store's fingerprint (key ``"responses"``) and an identity
record. The light-cone job writes it; the angle table and the relation study read it instead of
running the pack bootstrap again, and refuse a file made for another point, seed, resample count
or response store (:class:`~isostatic.workflow.identity.StoreIdentityError`).
"""

from __future__ import annotations

import os
from typing import Any

from isostatic.experiments.angle_table import HEADLINE_RESAMPLES
from isostatic.experiments.phi_estimators import PhiEstimates, phi_estimates_record
from isostatic.workflow.identity import identity_record, point_expectation
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.readers import open_phi_estimates
from isostatic.workflow.stores import store_fingerprint

__all__ = ["read_phi_estimates", "write_phi_estimates"]

Path = str | os.PathLike


def _config() -> dict[str, Any]:
    return {"headline_resamples": HEADLINE_RESAMPLES}


def write_phi_estimates(
    path: Path, estimates: PhiEstimates | None, point: Any, responses_path: Path, seed: int
) -> None:
    """Write the phi-estimates file of ``point`` (a SweepPoint), computed from the response
    store ``responses_path`` with the config seed ``seed`` (atomic; NaN tokens kept, so the
    estimates read back to the bit)."""
    identity = identity_record(point_id=point.id, parameters=point.parameters,
                               config=_config(), config_seed=seed)  # fmt: skip
    record = {
        "phi": phi_estimates_record(estimates),
        "responses": {"path": str(responses_path), "sha256": store_fingerprint(responses_path)},
    }
    write_json_atomic(path, record, identity=identity)


def read_phi_estimates(
    path: Path, point: Any, responses_path: Path, seed: int
) -> PhiEstimates | None:
    """The estimates of a phi-estimates file (None: the point has none, e.g. a single pack), by
    :func:`isostatic.workflow.readers.open_phi_estimates` with the checks a job needs.

    Raises
    ------
    StoreIdentityError
        The file was made for another point, parameters, seed or resample count, or from
        another response store than ``responses_path`` as it is now (its fingerprint differs).
    """
    expect = {**point_expectation(point, seed), "config": _config()}
    return open_phi_estimates(path, expect=expect, responses=responses_path)
