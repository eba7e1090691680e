"""The config checks a JSON schema cannot express, and the wording of schema errors.

:func:`check_config` relates keys to each other and to the pack builders' limits (what a job
would reject, or what would give empty or memory-exhausting profiles, issue 13);
:func:`check_studies` checks that every study in ``studies`` names its points and that each
named point is a sweep point of the right family. Both raise
:class:`~isostatic.errors.ConfigError` naming the key path and value, before any job runs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from isostatic.errors import ConfigError

__all__ = [
    "MIN_PROFILE_LENGTH",
    "MIN_STRIP_HEIGHT",
    "STUDY_POINTS",
    "check_config",
    "check_studies",
    "describe_error",
    "key_path",
    "plain_json",
    "schema_validator",
]

#: Profile bins and strips must hold contacts: a strip thinner than this (mean diameters) holds
#: almost none (contact points are ~0.5 d apart), and bins narrower than it exhaust memory for
#: no resolution (the cone positions are set by bead-scale structure).
MIN_PROFILE_LENGTH = 0.05
MIN_STRIP_HEIGHT = 0.25
#: The jammed builder's smallest pack.
MIN_ISOTROPIC_BEADS = 16

#: The points each study reads: (section, key, family, required). A list-valued key names
#: several points; required lists must not be empty.
STUDY_POINTS: dict[str, tuple[tuple[str, str, str, bool], ...]] = {
    "null_stress": (
        ("null_stress", "sequential_point", "sequential", True),
        ("null_stress", "isotropic_point", "isotropic", False),
    ),
    "contact_swaps": (
        ("contact_swaps", "sequential_point", "sequential", True),
        ("contact_swaps", "isotropic_point", "isotropic", False),
    ),
    "contact_angles": (
        ("contact_angles", "sequential_point", "sequential", True),
        ("contact_angles", "isotropic_point", "isotropic", False),
        ("contact_angles", "bidisperse_point", "sequential", False),
        ("contact_angles", "kagome_points", "lattice", False),
    ),
    "cluster_pull": (("cluster_pull", "point", "isotropic", True),),
    "density_of_states": (("spectrum", "point", "isotropic", True),),
    "annealing": (("annealing", "points", "isotropic", True),),
    "relation": (
        ("relation", "sequential_points", "sequential", False),
        ("relation", "lattice_points", "lattice", False),
        ("relation", "swap_base", "sequential", False),
    ),
}
#: Studies that read every point of some families (they need at least one).
STUDY_FAMILIES = {
    "null_space": ("isotropic",),
    "ensemble_size": ("sequential", "lattice"),
}


# ------------------------------------------------------------------------------ messages
def key_path(parts: Sequence[Any]) -> str:
    """``("sweep", "lattice", "beta", 1)`` as ``sweep.lattice.beta[1]``."""
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<config>"


def describe_error(error) -> str:
    """A jsonschema ``ValidationError`` as ``key.path = value: what is wrong``."""
    path = key_path(error.absolute_path)
    value, kind, limit = error.instance, error.validator, error.validator_value
    if kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(k for k in value if k not in allowed)
        where = f"{path}." if error.absolute_path else ""
        return f"{where}{extra[0]}: unknown key (allowed at {path}: {', '.join(allowed)})"
    simple = {
        "minimum": ">=",
        "maximum": "<=",
        "exclusiveMinimum": ">",
        "exclusiveMaximum": "<",
    }
    if kind in simple:
        return f"{path} = {value!r}: must be {simple[kind]} {limit}"
    if kind == "enum":
        return f"{path} = {value!r}: must be one of {', '.join(map(str, limit))}"
    if kind == "type":
        types = limit if isinstance(limit, list) else [limit]
        return f"{path} = {value!r}: must be of type {' or '.join(types)}"
    if kind == "required":
        return f"{path}: {error.message}"
    if kind == "uniqueItems":
        return f"{path} = {value!r}: values must be distinct (each gives one sweep point)"
    if kind == "maxItems":
        return f"{path}: {len(value)} entries, at most {limit} accepted"
    if kind == "pattern":
        return f"{path} = {value!r}: must look like scheme://address (e.g. tcp://host:8786)"
    return f"{path} = {value!r}: {error.message}"


# ------------------------------------------------------------------------------ validation
_VALIDATORS: dict[int, tuple] = {}


def schema_validator(schema: Mapping[str, Any]):
    """A plain (non-filling) draft 2020-12 validator of a schema, built once per schema object."""
    cached = _VALIDATORS.get(id(schema))
    if cached is not None and cached[0] is schema:
        return cached[1]
    from jsonschema import Draft202012Validator

    validator = Draft202012Validator(schema)
    _VALIDATORS[id(schema)] = (schema, validator)  # the schema is kept: its id cannot be reused
    return validator


def plain_json(value: Any, path: tuple = ()) -> Any:
    """A copy of ``value`` with mappings and sequences as plain dict/list (JSON types); refuses
    NaN and infinities, naming the key."""

    if isinstance(value, Mapping):
        return {k: plain_json(v, (*path, k)) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain_json(v, (*path, i)) for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{key_path(path)} = {value!r}: must be finite")
    return value


# ------------------------------------------------------------------------------ checks
def check_config(config: dict[str, Any]) -> None:
    """Checks between keys and against the builders; also turns integral floats into ints.

    ``config`` has its defaults filled; it is modified in place (ints).
    """
    sweep = config["sweep"]
    for entry in sweep.values():
        entry["n_beads"] = [int(v) for v in entry.get("n_beads", [])]
    for key in ("packs", "forcings_per_pack"):
        block = config["ensemble"][key]
        for family in block:
            block[family] = int(block[family])
    config["seed"] = int(config["seed"])
    _sequential_checks(sweep.get("sequential"))
    _isotropic_checks(sweep.get("isotropic"))
    _lattice_checks(sweep.get("lattice"))
    _response_checks(config["response"])
    _annealing_checks(config["annealing"])


def _sequential_checks(entry: Mapping[str, Any] | None) -> None:
    if entry is None or entry["width"] is None:
        return
    from isostatic.packs.sequential import minimum_width

    width = entry["width"]
    for i, n in enumerate(entry["n_beads"]):
        if width > n:
            raise ConfigError(
                f"sweep.sequential.width = {width!r}: must not exceed n_beads ({n} at "
                f"sweep.sequential.n_beads[{i}]): a pack needs at least one bead per unit width"
            )
    for key in ("bidisperse_alpha", "polydisperse_alpha"):
        for i, alpha in enumerate(entry[key]):
            if width < minimum_width(alpha):
                raise ConfigError(
                    f"sweep.sequential.width = {width!r}: below the builder's minimum width "
                    f"{minimum_width(alpha):.3f} for alpha {alpha!r} "
                    f"(sweep.sequential.{key}[{i}]); "
                    "use null or a larger width"
                )


def _isotropic_checks(entry: Mapping[str, Any] | None) -> None:
    for i, n in enumerate([] if entry is None else entry["n_beads"]):
        if n < MIN_ISOTROPIC_BEADS:
            raise ConfigError(
                f"sweep.isotropic.n_beads[{i}] = {n!r}: the jammed builder needs at least "
                f"{MIN_ISOTROPIC_BEADS} beads"
            )


def _lattice_checks(entry: Mapping[str, Any] | None) -> None:
    if entry is None:
        return
    from isostatic.packs.lattices import lattice_shape

    for kind in entry["kind"]:
        for i, n in enumerate(entry["n_beads"]):
            try:
                lattice_shape(kind, n)
            except ValueError as exc:
                raise ConfigError(
                    f"sweep.lattice.n_beads[{i}] = {n!r} for kind {kind!r}: {exc}"
                ) from None


def _response_checks(response: Mapping[str, Any]) -> None:
    """Profile geometry that would give empty strips or exhaust memory."""
    depth = response["depth"]
    for key in ("depth", "bin_width"):
        if response[key] < MIN_PROFILE_LENGTH:
            raise ConfigError(
                f"response.{key} = {response[key]!r}: must be at least {MIN_PROFILE_LENGTH} mean "
                "diameters"
            )
    if response["bin_width"] > depth:
        raise ConfigError(
            f"response.bin_width = {response['bin_width']!r}: must not exceed response.depth "
            f"({depth!r}); a cone at depth y sits about y from the forcing point"
        )
    strip = response["strip_height"]
    if not MIN_STRIP_HEIGHT <= strip <= 2 * depth:
        raise ConfigError(
            f"response.strip_height = {strip!r}: must be in [{MIN_STRIP_HEIGHT}, 2 * "
            f"response.depth = {2 * depth!r}] (a thinner strip holds almost no contact; a "
            "taller one reaches above the forcing point)"
        )
    for i, d in enumerate(response["depths"]):
        if d < MIN_PROFILE_LENGTH or d < strip / 2:
            raise ConfigError(
                f"response.depths[{i}] = {d!r}: must be at least strip_height / 2 = {strip / 2!r}"
            )


def _annealing_checks(annealing: Mapping[str, Any]) -> None:
    if annealing["energy"] == "structural":
        # The structural count has no bands and no null vectors to aim at.
        for key, off in (("local_detours", False), ("aim", 0.0)):
            if annealing[key] != off:
                raise ConfigError(
                    f"annealing.{key} = {annealing[key]!r}: needs annealing.energy = 'exact' "
                    "(the structural count has no bands or null vectors)"
                )


def check_studies(config: Mapping[str, Any], points: Sequence[Any]) -> None:
    """Every study of ``studies`` names sweep points of the right family (issue 25).

    Parameters
    ----------
    config : mapping
        The validated config (defaults filled).
    points : sequence of SweepPoint
        Its sweep points.
    """
    if not points:
        raise ConfigError(
            f"sweep = {config['sweep']!r}: no sweep point (every parameter list is empty)"
        )
    by_id = {p.id: p for p in points}
    for study in config["studies"]:
        for section, key, family, required in STUDY_POINTS.get(study, ()):
            value = config[section][key]
            names = value if isinstance(value, list) else ([] if value is None else [value])
            where = f"{section}.{key}"
            known = [p.id for p in points if p.family == family]
            if required and not names:
                raise ConfigError(
                    f"{where} = {value!r}: study {study!r} is in studies and needs a {family} "
                    f"point here (sweep points: {', '.join(known) or 'none'}); or remove "
                    f"{study!r} from studies"
                )
            for i, name in enumerate(names):
                at = f"{where}[{i}]" if isinstance(value, list) else where
                if name not in by_id:
                    raise ConfigError(
                        f"{at} = {name!r}: not a sweep point of this config (study {study!r}); "
                        f"{family} points: {', '.join(known) or 'none'}"
                    )
                if by_id[name].family != family:
                    raise ConfigError(f"{at} = {name!r}: not a {family} point (study {study!r})")
        if study == "density_of_states":
            _dense_limit(by_id[config["spectrum"]["point"]])
        if study == "relation":
            _relation_checks(config["relation"], config["response"]["depths"])
        for family in STUDY_FAMILIES.get(study, ()):
            if any(p.family == family for p in points):
                break
        else:
            if study in STUDY_FAMILIES:
                raise ConfigError(
                    f"studies: {study!r} needs a {' or '.join(STUDY_FAMILIES[study])} point in the "
                    f"sweep; remove it from studies"
                )


def _relation_checks(relation: Mapping[str, Any], depths: Sequence[float]) -> None:
    """The swapped rows need the packs they swap; the rows need a depth fit and three rows."""
    if len(depths) < 3:
        raise ConfigError(
            f"response.depths = {list(depths)!r}: the relation study fits the cone against depth "
            "and needs at least 3 depths; add depths or remove 'relation' from studies"
        )
    if relation["swap_targets"] and relation["swap_base"] is None:
        raise ConfigError(
            f"relation.swap_targets = {relation['swap_targets']!r}: swapped rows need "
            "relation.swap_base (a sequential point); set it or make swap_targets []"
        )
    if (
        relation["swap_base"] is not None
        and relation["swap_base"] not in relation["sequential_points"]
    ):
        raise ConfigError(
            f"relation.swap_base = {relation['swap_base']!r}: must also be one of "
            f"relation.sequential_points {relation['sequential_points']!r} (its ensemble is read)"
        )
    rows = (
        len(relation["bond_angles"])
        + len(relation["swap_targets"])
        + len(relation["sequential_points"])
        + len(relation["lattice_points"])
    )
    if rows < 3:
        raise ConfigError(
            f"relation: {rows} rows (bond_angles, swap_targets, sequential_points, "
            "lattice_points): a line through "
            "fewer than 3 rows has no error; add rows or remove 'relation' from studies"
        )


def _dense_limit(point) -> None:
    from isostatic.observables.spectrum import MAX_DENSE_ROWS

    if 2 * point.parameters["n_beads"] > MAX_DENSE_ROWS:
        raise ConfigError(
            f"spectrum.point = {point.id!r}: 2N = {2 * point.parameters['n_beads']} rows exceed "
            f"the dense SVD limit of {MAX_DENSE_ROWS} (isostatic.observables.spectrum)"
        )
