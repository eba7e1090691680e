"""Identity records: what made a store or a JSON result, and checks of it against expectations.

Every store (root attribute ``identity``) and every JSON result written with an identity
carries one record of the fields :data:`IDENTITY_FIELDS` (described in ``docs/store_schema.md``,
"Identity"). A reader given ``expect`` (some of these fields) compares them with what is stored
(:func:`identity_mismatches`) and refuses a mismatch with :class:`StoreIdentityError`, which
names the file, the field, the stored and the expected value. Stores written before identity
records existed are read through :func:`identity_from_attrs`.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any

from isostatic.errors import IsostaticError
from isostatic.workflow.provenance import code_hash

__all__ = [
    "IDENTITY_FIELDS",
    "StoreIdentityError",
    "check_identity",
    "identity_from_attrs",
    "identity_mismatches",
    "identity_record",
    "package_version",
    "point_expectation",
]

#: The fields of an identity record, in the order they are written.
IDENTITY_FIELDS = (
    "point_id",
    "parameters",
    "config",
    "config_seed",
    "package_version",
    "code_hash",
)

#: Stands for a field the stored record lacks (in messages and in mismatches).
ABSENT = "<absent>"


class StoreIdentityError(IsostaticError):
    """A store or JSON result was made for something else than its reader expects.

    Attributes
    ----------
    path : str
        The store or file.
    field : str
        The first differing field (dotted for nested entries, e.g. ``"parameters.alpha"``).
    stored, expected : object
        The stored value (:data:`ABSENT` when the record lacks it) and the expected one.
    """

    def __init__(self, path: str | os.PathLike, field: str, stored: Any, expected: Any):
        super().__init__(
            f"{str(path)!r} was made for {field} = {stored!r}, but its reader expects "
            f"{expected!r}: it is the output of another sweep point, config or code version "
            "(a moved or stale file); re-run the job that writes it"
        )
        self.path = str(path)
        self.field = field
        self.stored = stored
        self.expected = expected


def package_version() -> str:
    """The installed ``isostatic`` distribution's version (``"unknown"`` without one)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("isostatic")
    except PackageNotFoundError:  # pragma: no cover - only without an installed distribution
        return "unknown"


def identity_record(
    *,
    point_id: str | None = None,
    parameters: Mapping[str, Any] | None = None,
    config: Mapping[str, Any] | None = None,
    config_seed: int | None = None,
) -> dict[str, Any]:
    """The identity record of an output (fields given as None are left out).

    Parameters
    ----------
    point_id : str, optional
        Sweep point id, ``family/point``.
    parameters : mapping, optional
        The point's builder parameters.
    config : mapping, optional
        The config values that shaped the output (e.g. ``{"response.depth": 3.0}`` or nested).
    config_seed : int, optional

    Returns
    -------
    dict
        JSON-serialisable; always holds ``package_version`` and ``code_hash`` (of the running
        code: :func:`isostatic.workflow.provenance.code_hash`).
    """
    record: dict[str, Any] = {
        "point_id": point_id,
        "parameters": None if parameters is None else dict(parameters),
        "config": None if config is None else dict(config),
        "config_seed": None if config_seed is None else int(config_seed),
    }
    record = {k: v for k, v in record.items() if v is not None}
    record["package_version"] = package_version()
    record["code_hash"] = code_hash()
    return record


def identity_from_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The identity of a store from its root attributes.

    The ``identity`` attribute when present; for older stores, the fields found among the root
    attributes (``point_id``, ``parameters``, ``config_seed``, ``package_version``).
    """
    stored = attrs.get("identity")
    if isinstance(stored, Mapping):
        return dict(stored)
    return {k: attrs[k] for k in IDENTITY_FIELDS if k in attrs}


def identity_mismatches(
    stored: Mapping[str, Any], expect: Mapping[str, Any], prefix: str = ""
) -> list[tuple[str, Any, Any]]:
    """``(field, stored, expected)`` for every expected field that differs from the stored one.

    A mapping in ``expect`` is compared key by key (only its keys: a config excerpt matches the
    stored config if every value it names agrees); other values compare with ``==`` (so
    ``1 == 1.0``; tuples are compared as lists, as JSON stores them).
    """
    out: list[tuple[str, Any, Any]] = []
    for key, want in expect.items():
        field = f"{prefix}{key}"
        if key not in stored:
            out.append((field, ABSENT, want))
            continue
        have = stored[key]
        if isinstance(want, Mapping) and isinstance(have, Mapping):
            out.extend(identity_mismatches(have, want, f"{field}."))
        elif _plain(have) != _plain(want):
            out.append((field, have, want))
    return out


def _plain(value: Any) -> Any:
    if isinstance(value, (tuple, list)):
        return [_plain(v) for v in value]
    if isinstance(value, Mapping):
        return {k: _plain(v) for k, v in value.items()}
    return value


def check_identity(
    path: str | os.PathLike, stored: Mapping[str, Any], expect: Mapping[str, Any] | None
) -> None:
    """Raise :class:`StoreIdentityError` for the first field of ``expect`` that ``stored`` fails.

    ``expect=None`` checks nothing.
    """
    if not expect:
        return
    bad = identity_mismatches(stored, expect)
    if bad:
        field, have, want = bad[0]
        raise StoreIdentityError(path, field, have, want)


def point_expectation(point: Any, seed: int | None = None) -> dict[str, Any]:
    """What a job expects of the ensemble store of ``point`` (a SweepPoint): its id, its
    parameters and, when given, the config seed. The code hash is not compared: a pinned
    ``provenance.code`` keeps results of an older code on purpose, and the stamps re-run what a
    library edit affects."""
    expect: dict[str, Any] = {"point_id": point.id, "parameters": dict(point.parameters)}
    if seed is not None:
        expect["config_seed"] = int(seed)
    return expect
