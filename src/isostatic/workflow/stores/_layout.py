"""What a store holds: schema names, dimension names and units (LAYOUTS), chunking,
fill values and codecs (docs/store_schema.md describes the same).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from zarr.codecs import Crc32cCodec, ZstdCodec

ENSEMBLE_SCHEMA = "isostatic.workflow.jobs.build"
ARRAYS_SCHEMA = "isostatic.arrays"

#: Schema of response stores (written by ``jobs/respond.py`` through :func:`write_arrays`).
RESPONSE_SCHEMA = "isostatic.responses"

#: Schema of the null-stress map store (written by ``jobs/null_stress.py``).
NULL_STRESS_SCHEMA = "isostatic.null_stress_maps"

SCHEMA_VERSION = 1

#: Version of the ``manifest`` root attribute's layout.
MANIFEST_VERSION = 1

#: Rows per chunk along axis 0: a few MB per chunk keeps the file count small (design notes:
#: 1000 packs of 1000 beads in a few dozen files) while keeping partial reads cheap.
CHUNK_ROWS = 1 << 18

#: Fill value of signed integer arrays (what a missing chunk reads as in plain zarr): the most
#: negative int64, which no offset, index, count or seed word takes. The writer refuses it as
#: data. Unsigned arrays use their largest value in the same way.
INT_FILL = int(np.iinfo(np.int64).min)

#: Fill value of string arrays. A NUL never occurs in the stores' strings (statuses, reasons,
#: solver names, and JSON text, which escapes NUL as ``\u0000``); the writer refuses it as data.
#: It does not end in NUL because numpy's fixed-width strings drop trailing NULs.
STRING_FILL = "\x00<missing>"

UNITS = {
    "length": "mean bead diameter",
    "force": "unit applied force",
    "positions": "mean bead diameters",
    "radii": "mean bead diameters",
    "box": "mean bead diameters",
}

_LENGTH = {"units": "mean bead diameters"}
_NONE: dict[str, Any] = {}
_REALISATION = ("realisation",)
_BY_REALISATION = {"coordinates": "pack_index"}

#: Dimension names and default attributes (``units``; ``coordinates``: the non-index coordinate
#: arrays xarray attaches) of the arrays of each schema, by array name. ``"g/*"`` matches every
#: array of subgroup ``g``, ``"*/leaf"`` an array ``leaf`` in any subgroup. An array with more
#: axes than listed gets ``<leaf>_dim_<i>`` for the rest; arrays of no entry (generic stores)
#: get ``<leaf>_dim_<i>`` for every axis. docs/store_schema.md documents the same names.
LAYOUTS: dict[str, dict[str, tuple[tuple[str, ...], dict[str, Any]]]] = {
    ENSEMBLE_SCHEMA: {
        "pack": (("pack",), {"long_name": "index of the pack in the requested ensemble"}),
        "bead_offsets": (("pack_boundary",), _NONE),
        "contact_offsets": (("pack_boundary",), _NONE),
        "positions": (("bead", "xy"), _LENGTH),
        "radii": (("bead",), _LENGTH),
        "fixed": (("bead",), _NONE),
        "contacts": (("contact", "end"), _NONE),
        "end_active": (("contact", "end"), _NONE),
        "box": (("pack", "xy"), _LENGTH),
        "periodic": (("pack", "xy"), _NONE),
        "scalars/seed_entropy": (("pack", "entropy_word"), _NONE),
        "scalars/*": (("pack",), _NONE),
        "timings/*": (("pack",), {"units": "s"}),
    },
    RESPONSE_SCHEMA: {
        "profiles": (
            ("realisation", "bin_centres", "component"),
            {"units": "unit applied force per mean bead diameter", **_BY_REALISATION},
        ),
        "bin_centres": (("bin_centres",), _LENGTH),
        "bin_edges": (("bin_edges",), _LENGTH),
        "forcing_position": (("realisation", "xy"), {**_LENGTH, **_BY_REALISATION}),
        "max_abs_force": (_REALISATION, {"units": "unit applied force", **_BY_REALISATION}),
        "integral": (
            ("realisation", "component"),
            {"units": "unit applied force", **_BY_REALISATION},
        ),
        "depths": (("depths",), _LENGTH),
        "depth_profiles": (
            ("realisation", "depths", "bin_centres", "component"),
            {"units": "unit applied force per mean bead diameter", **_BY_REALISATION},
        ),
        "pack_index": (_REALISATION, _NONE),
        "failures/pack_index": (("failure",), _NONE),
        "failures/*": (("failure",), {"coordinates": "pack_index"}),
        "*": (_REALISATION, _BY_REALISATION),
    },
    NULL_STRESS_SCHEMA: {
        "*/x": (("x",), _LENGTH),
        "*/y": (("y",), _LENGTH),
        "*/sigma": (
            ("y", "x", "i", "j"),
            {"units": "force per length per unit applied force, compression positive"},
        ),
        "*/count": (("y", "x"), _NONE),
    },
}


def array_layout(schema: str, name: str, ndim: int) -> tuple[tuple[str, ...], dict[str, Any]]:
    """Dimension names and default attributes of array ``name`` of a store of ``schema``.

    Parameters
    ----------
    schema : str
        The store's schema (:data:`LAYOUTS`; other schemas get generic names).
    name : str
        Array path in the store (``"scalars/phi"``).
    ndim : int
        Number of axes of the stored array.

    Returns
    -------
    dims : tuple of str, length ``ndim``
    attrs : dict
        Default array attributes (``units``, ``coordinates``, ``long_name``); may be empty.
    """
    table = LAYOUTS.get(schema, {})
    group, _, leaf = name.rpartition("/")
    keys = [name, f"{group}/*", f"*/{leaf}"] if group else [name, "*"]
    dims: tuple[str, ...] = ()
    attrs: dict[str, Any] = {}
    for key in keys:
        if key in table:
            dims, attrs = table[key]
            break
    if len(dims) > ndim:
        raise ValueError(f"array {name!r} of a {schema!r} store must have {len(dims)} axes")
    return (*dims, *(f"{leaf}_dim_{i}" for i in range(len(dims), ndim))), dict(attrs)


_CORE_ARRAYS = (
    "bead_offsets",
    "contact_offsets",
    "positions",
    "radii",
    "fixed",
    "contacts",
    "end_active",
    "box",
    "periodic",
)

_REQUIRED_ENSEMBLE_ATTRS = ("family", "parameters", "config_seed")

_RESERVED_ATTRS = frozenset(
    {"schema", "schema_version", "created", "package_version", "ragged", "complete", "manifest"}
)

#: Root attributes from which a store's identity record is drawn when the writer gives none.
_IDENTITY_ATTRS = ("point_id", "parameters", "config_seed")

#: Root attributes not covered by the manifest's attribute hash: the manifest itself, and the
#: creation time (so that identical input gives an identical manifest).
_UNHASHED_ATTRS = ("manifest", "created")

#: zstd at zarr's default level (the bytes compressed as before), then a CRC-32C of the
#: compressed chunk, checked on read before the decompressor sees the bytes (it detects every
#: single-bit flip and burst up to 32 bits; the manifest's content hash covers the rest).
_COMPRESSORS = (ZstdCodec(level=0, checksum=False), Crc32cCodec())

#: Info entries that measure time: kept apart under ``timings/`` so that ``scalars/`` and the
#: core arrays are byte-identical between runs and worker counts.
_VOLATILE_SUFFIXES = ("_time_s", "_seconds", "_elapsed", "_wall_time")

_VOLATILE_NAMES = ("build_time", "elapsed", "seconds", "wall_time")


def _is_volatile(name: str) -> bool:
    return name.endswith(_VOLATILE_SUFFIXES) or name in _VOLATILE_NAMES
