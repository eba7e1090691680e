"""Workflow configuration: validation against the YAML schema and the sweep points it expands to.

``workflow/schemas/config.schema.yaml`` (JSON Schema draft 2020-12, hand-written and commented)
is the single source of every key, its description and its default. :func:`validate_config`
first looks for errors with a plain jsonschema validator, so that the message names the key path
and value (e.g. ``sweep.sequential.bidisperse_alpha[2] = 0.5: must be >= 1``; Snakemake's own
message is jsonschema's "best match" without the path), then applies
``snakemake.utils.validate(config, schema, set_default=True)``, which fills the defaults. The
checks a schema cannot express (two keys against each other, the builders' limits, the points a
study names) are :mod:`isostatic.workflow.config_checks`. Config files are parsed strictly first
(:mod:`isostatic.workflow.yaml_strict`, used by :func:`load_config` and the Snakefile).

Sweep points
------------
:func:`sweep_points` expands the sweep into :class:`SweepPoint` items, one ensemble store each.
Their ids (``family/point``) are built from the parameter values alone, so they are stable
across runs and any value works (``alpha = 1.75`` gives ``sequential/bidisperse_alpha1.75_N512``).
A lattice point's id carries the number of free beads the builder makes of the requested size
(``n_beads: [2340]`` gives ``lattice/diagonal_beta0.2_N2346``); its parameters keep the request.

Sequential width: ``width: null`` stays ``None`` in the point's parameters and the ensemble runner
uses ``max(sqrt(n_beads), minimum_width(alpha))`` mean diameters. A null width is not part of the
id, an explicit one is (``..._N512_W30.0``); so are a non-default placement or floor.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Mapping
from pathlib import Path
from types import MappingProxyType
from typing import Any

from isostatic.errors import ConfigError

__all__ = [
    "CONFIG_SCHEMA",
    "DISPERSITIES",
    "FAMILIES",
    "LATTICE_KINDS",
    "SCHEMA_PATH",
    "SweepPoint",
    "default_config",
    "format_value",
    "load_config",
    "point_by_id",
    "sweep_points",
    "validate_config",
]

FAMILIES = ("sequential", "lattice", "isotropic")
LATTICE_KINDS = ("diagonal", "kagome_horizontal", "kagome_vertical", "kagome_horizontal_open")
DISPERSITIES = {"bidisperse_alpha": "bidisperse", "polydisperse_alpha": "polydisperse"}

#: The schema file (the repository's ``workflow/schemas``; the package is installed editable).
SCHEMA_PATH = Path(__file__).resolve().parents[3] / "workflow" / "schemas" / "config.schema.yaml"


@functools.cache
def _schema() -> dict[str, Any]:
    import yaml

    if not SCHEMA_PATH.is_file():
        raise ConfigError(
            f"config schema {SCHEMA_PATH} not found (install the repository editable)"
        )
    return yaml.load(SCHEMA_PATH.read_text(), Loader=getattr(yaml, "CSafeLoader", yaml.SafeLoader))


#: The parsed schema (read-only by convention: validation never modifies it).
CONFIG_SCHEMA: dict[str, Any] = _schema()

_SEQ = CONFIG_SCHEMA["properties"]["sweep"]["properties"]["sequential"]["properties"]
#: The schema's sequential placement and floor defaults: other values are part of the id.
SEQUENTIAL_DEFAULTS = {key: _SEQ[key]["default"] for key in ("placement", "floor")}


# ------------------------------------------------------------------------------ validation
def validate_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """Check a configuration and return a copy with the schema's defaults filled in.

    Parameters
    ----------
    config : mapping
        Parsed YAML/JSON (e.g. Snakemake's ``config``); not modified.

    Returns
    -------
    dict
        The validated config with defaults; integers where the schema says integer.

    Raises
    ------
    ConfigError
        On the first problem (in key order), naming the key path and its value.
    """
    from snakemake.utils import validate

    from isostatic.workflow.config_checks import (
        check_config,
        check_studies,
        describe_error,
        plain_json,
        schema_validator,
    )

    if not isinstance(config, Mapping):
        raise ConfigError(f"<config> = {config!r}: must be a mapping")
    instance = plain_json(config)
    # Errors first, without defaults (they are valid by construction), all of them in key order.
    errors = schema_validator(CONFIG_SCHEMA).iter_errors(instance)
    errors = sorted(errors, key=lambda e: [str(p) for p in e.absolute_path])
    if errors:
        raise ConfigError(describe_error(errors[0]))
    validate(instance, str(SCHEMA_PATH), set_default=True)  # fills the defaults in place
    check_config(instance)
    check_studies(instance, _expand(instance))
    return instance


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML config file strictly (:func:`~isostatic.workflow.yaml_strict.load_strict`)
    and validate it."""
    from isostatic.workflow.yaml_strict import load_strict

    data = load_strict(path)
    return validate_config(data if data is not None else {})


def default_config() -> dict[str, Any]:
    """The schema's defaults with the paper's default sweep (as in ``config.yaml``, no studies)."""
    return validate_config(
        {
            "seed": 2012,
            "sweep": {
                "sequential": {
                    "bidisperse_alpha": [1.4, 2.0, 2.5, 3.0, 3.5],
                    "polydisperse_alpha": [1.1, 2.0, 3.0, 6.0],
                },
                "lattice": {},
                "isotropic": {"n_beads": [64, 128, 256, 512]},
            },
        }
    )


# ---------------------------------------------------------------------------- sweep points
def format_value(value: Any) -> str:
    """A parameter value as it appears in ids: ints plainly, floats by their shortest repr.

    ``2`` and ``2.0`` both give ``"2.0"`` for float parameters because the config normalises
    float parameters to float before formatting.
    """
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value).replace("+", "")
    return str(value)


@dataclasses.dataclass(frozen=True)
class SweepPoint:
    """One ensemble to build: a pack family and its parameters.

    Attributes
    ----------
    family : str
        One of :data:`FAMILIES`.
    parameters : mapping
        Builder parameters (read-only), e.g. ``{"dispersity": "bidisperse", "alpha": 1.4,
        "n_beads": 512, "width": None}``.
    id : str
        ``family/point``, stable and safe in file names (``sequential/bidisperse_alpha1.4_N512``).
    """

    family: str
    parameters: Mapping[str, Any]
    id: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", MappingProxyType(dict(self.parameters)))

    @property
    def name(self) -> str:
        """The point part of the id (the file stem under the family directory)."""
        return self.id.split("/", 1)[1]

    def to_dict(self) -> dict[str, Any]:
        """Plain dict (for store attributes and Snakemake params)."""
        return {"family": self.family, "parameters": dict(self.parameters), "id": self.id}

    def __hash__(self) -> int:
        return hash(self.id)

    def __reduce__(self):
        return (SweepPoint, (self.family, dict(self.parameters), self.id))


@functools.cache
def lattice_n_beads(kind: str, n_beads: int) -> int:
    """Free beads of the lattice the builder makes for a requested ``n_beads`` (issue 28.9).

    Raises ``ValueError`` (from :mod:`isostatic.packs.lattices`) for an impossible request.
    """
    from isostatic.packs.lattices import lattice

    # An unperturbed build of the same shape: milliseconds at N = 2,340, 0.3 s at 65,536.
    return len(lattice(kind=kind, n_beads=n_beads, beta=0.0, seed=0).free_beads())


def _sequential_points(entry: Mapping[str, Any]) -> list[SweepPoint]:
    points = []
    w = None if entry["width"] is None else float(entry["width"])
    placement, floor = entry["placement"], entry["floor"]
    for key, dispersity in DISPERSITIES.items():
        for alpha in entry[key]:
            for n in entry["n_beads"]:
                name = f"{dispersity}_alpha{format_value(float(alpha))}_N{n}"
                name += "" if w is None else f"_W{format_value(w)}"
                name += "" if placement == SEQUENTIAL_DEFAULTS["placement"] else f"_{placement}"
                name += "" if floor == SEQUENTIAL_DEFAULTS["floor"] else f"_floor{floor}"
                params = {"dispersity": dispersity, "alpha": float(alpha), "n_beads": int(n)}
                params.update(width=w, placement=placement, floor=floor)
                points.append(SweepPoint("sequential", params, f"sequential/{name}"))
    return points


def _expand(config: Mapping[str, Any]) -> list[SweepPoint]:
    """The sweep points of a config whose defaults are filled (config order)."""
    sweep, points = config["sweep"], []
    if "sequential" in sweep:
        points += _sequential_points(sweep["sequential"])
    for kind in sweep.get("lattice", {}).get("kind", []):
        for beta in sweep["lattice"]["beta"]:
            for n in sweep["lattice"]["n_beads"]:
                # The id names the built size; the parameters keep the request, which is what the
                # builder is called with (and what seeds the packs): building a lattice of the
                # built size would not always give the same lattice (100 -> 105 -> 108 beads).
                params = {"kind": kind, "beta": float(beta), "n_beads": int(n)}
                name = f"{kind}_beta{format_value(float(beta))}_N{lattice_n_beads(kind, int(n))}"
                points.append(SweepPoint("lattice", params, f"lattice/{name}"))
    for alpha in sweep.get("isotropic", {}).get("alpha", []):
        for n in sweep["isotropic"]["n_beads"]:
            params = {"alpha": float(alpha), "n_beads": int(n)}
            name = f"alpha{format_value(float(alpha))}_N{n}"
            points.append(SweepPoint("isotropic", params, f"isotropic/{name}"))
    ids = [p.id for p in points]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ConfigError(
            f"sweep gives duplicate sweep points {dup} (repeated values, or lattice sizes the "
            "builder rounds to the same number of beads?)"
        )
    return points


def sweep_points(config: Mapping[str, Any]) -> list[SweepPoint]:
    """All sweep points of a config, in config order (family, list order); ids are unique.

    The config is validated first, so a raw parsed YAML mapping is accepted.
    """
    return _expand(validate_config(config))


def point_by_id(config: Mapping[str, Any], point_id: str) -> SweepPoint:
    """The sweep point with id ``point_id`` (``family/point``)."""
    for point in sweep_points(config):
        if point.id == point_id:
            return point
    raise ConfigError(f"sweep point {point_id!r} is not in the config's sweep")
