"""Workflow configuration: JSON schema, semantic checks and the sweep points it expands to.

:data:`CONFIG_SCHEMA` (JSON Schema draft 2020-12) is the single source of truth; the copy in
``workflow/schemas/config.schema.json`` is written from it (``python -m
isostatic.workflow.config``) and a
test keeps the two equal. Every object forbids unknown keys. :func:`validate_config` fills
defaults, checks types and ranges, and raises :class:`~isostatic.errors.ConfigError` naming the
offending key path and value, e.g. ``sweep.sequential.bidisperse_alpha[2] = 0.5: must be >= 1``.

Sweep points
------------
:func:`sweep_points` expands the sweep into :class:`SweepPoint` items, one ensemble store each.
Their ids (``family/point``) are built from the parameter values alone, so they are stable
across runs and any value works (``alpha = 1.75`` gives ``sequential/bidisperse_alpha1.75_N512``).

Sequential width: ``width: null`` stays ``None`` in the point's parameters and the ensemble runner
uses ``max(sqrt(n_beads), minimum_width(alpha))`` mean diameters: a roughly square pack (beads
per unit area is close to 1 at these packing fractions), widened where the builder needs it
(large alpha, small N). A null width is not part of the id, an explicit one is
(``..._N512_W30.0``).

Why one long module: :data:`CONFIG_SCHEMA` (about 700 lines) is the single source of truth of
every config key, its default and its description; the checks and the sweep expansion read it
directly.
"""

from __future__ import annotations

import copy
import dataclasses
import json
import math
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
    "SweepPoint",
    "default_config",
    "format_value",
    "load_config",
    "point_by_id",
    "schema_json",
    "sweep_points",
    "validate_config",
]


FAMILIES = ("sequential", "lattice", "isotropic")


LATTICE_KINDS = ("diagonal", "kagome_horizontal", "kagome_vertical", "kagome_horizontal_open")


DISPERSITIES = {"bidisperse_alpha": "bidisperse", "polydisperse_alpha": "polydisperse"}


#: Sequential-pack variants (``isostatic.packs.sequential``): where a bead may go and the floor.
#: The sweep's defaults: placement "anywhere", the paper's text (Sec. III: "the lowest point in
#: the system where they will have exactly two contacts"); floor "drawn" (beads from the pack's
#: own size distribution), an "irregular floor" that does not template order the way a floor of
#: unit beads does in near-monodisperse packs (README, issue 11). A non-default value is part of
#: the point id (``..._N512_from_above``, ``..._N512_floorbumpy``).
SEQUENTIAL_PLACEMENTS = ("anywhere", "from_above")
SEQUENTIAL_FLOORS = ("drawn", "bumpy", "flat")
SEQUENTIAL_DEFAULTS = {"placement": "anywhere", "floor": "drawn"}


def _list(item: dict, description: str, default: list) -> dict:
    return {
        "type": "array",
        "items": item,
        "uniqueItems": True,
        "default": default,
        "description": description,
    }


_ALPHA = {"type": "number", "minimum": 1, "description": "radius ratio large : small (>= 1)"}


_N_BEADS = {"type": "integer", "minimum": 1, "description": "number of beads"}


def _per_family(kind: dict, description: str, defaults: dict) -> dict:
    return {
        "type": "object",
        "description": description,
        "additionalProperties": False,
        "properties": {
            f: {**kind, "default": defaults[f], "description": f"{description}: {f} packs"}
            for f in FAMILIES
        },
        "default": defaults,
    }


CONFIG_SCHEMA: dict[str, Any] = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": "https://isostatic.invalid/config.schema.json",
    "title": "isostatic workflow configuration",
    "type": "object",
    "additionalProperties": False,
    "required": ["seed", "sweep"],
    "properties": {
        "seed": {
            "type": "integer",
            "minimum": 0,
            "maximum": 2**63 - 1,
            "description": "config seed: every pack's generator derives from it",
        },
        "sweep": {
            "type": "object",
            "description": "pack families and the parameter values to sweep (one store each)",
            "additionalProperties": False,
            "properties": {
                "sequential": {
                    "type": "object",
                    "description": "sequential (deposition) packs, paper Sec. III",
                    "additionalProperties": False,
                    "properties": {
                        "bidisperse_alpha": _list(_ALPHA, "bidisperse radius ratios", []),
                        "polydisperse_alpha": _list(
                            _ALPHA, "polydisperse: radii uniform in [R, alpha R]", []
                        ),
                        "n_beads": _list(_N_BEADS, "pack sizes", [512]),
                        "width": {
                            "type": ["number", "null"],
                            "exclusiveMinimum": 0,
                            "default": None,
                            "description": "pack width in mean diameters; null: "
                            "max(sqrt(n_beads), the builder's minimum width for alpha)",
                        },
                        "placement": {
                            "enum": list(SEQUENTIAL_PLACEMENTS),
                            "default": SEQUENTIAL_DEFAULTS["placement"],
                            "description": "where a bead may go: 'anywhere' (the lowest stable "
                            "two-contact position in the pack, the paper's wording) or "
                            "'from_above' (only positions reachable by a vertical drop)",
                        },
                        "floor": {
                            "enum": list(SEQUENTIAL_FLOORS),
                            "default": SEQUENTIAL_DEFAULTS["floor"],
                            "description": "floor beads: 'drawn' (radii from the pack's own size "
                            "distribution), 'bumpy' (diameter 1, jittered heights) or 'flat'",
                        },
                    },
                },
                "lattice": {
                    "type": "object",
                    "description": "perturbed isostatic lattices, paper Sec. VI",
                    "additionalProperties": False,
                    "properties": {
                        "kind": _list(
                            {"enum": list(LATTICE_KINDS)}, "lattice kinds", list(LATTICE_KINDS)
                        ),
                        "beta": _list(
                            {"type": "number", "minimum": 0},
                            "position noise, in bead radii (>= 0)",
                            [0.2],
                        ),
                        "n_beads": _list(_N_BEADS, "pack sizes", [2340]),
                    },
                },
                "isotropic": {
                    "type": "object",
                    "description": "jammed periodic (isotropic) packs, paper Sec. IV",
                    "additionalProperties": False,
                    "properties": {
                        "alpha": _list(_ALPHA, "bidisperse radius ratios", [1.4]),
                        "n_beads": _list(_N_BEADS, "pack sizes", [256]),
                    },
                },
            },
        },
        "ensemble": {
            "type": "object",
            "description": "ensemble sizes",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "packs": _per_family(
                    {"type": "integer", "minimum": 1},
                    "packs per sweep point (>= 1)",
                    {"sequential": 20, "lattice": 10, "isotropic": 20},
                ),
                "forcings_per_pack": _per_family(
                    {"type": "integer", "minimum": 1},
                    "point forcings per pack (>= 1)",
                    {"sequential": 10, "lattice": 20, "isotropic": 5},
                ),
                "max_failure_rate": {
                    "type": "number",
                    "minimum": 0,
                    "maximum": 1,
                    "default": 0.5,
                    "description": "largest tolerated fraction of failed packs per sweep point",
                },
            },
        },
        "response": {
            "type": "object",
            "description": "response measurement (lengths in mean bead diameters)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "depth": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 5.0,
                    "description": "depth below the forcing point of the response line",
                },
                "depths": _list(
                    {"type": "number", "exclusiveMinimum": 0},
                    "depths of the extra response lines whose light-cone peaks are fitted "
                    "against depth (sequential and lattice packs); [] for none",
                    [3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0],
                ),
                "bin_width": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 0.5,
                    "description": "horizontal bin width of response profiles",
                },
                "strip_height": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 1.0,
                    "description": "height of the strip that contacts are collected from",
                },
                "surface_band": {
                    "type": "number",
                    "minimum": 0,
                    "default": 2.0,
                    "description": "sequential and lattice packs: forcing beads lie within this "
                    "distance below the local top surface",
                },
                "floor_margin": {
                    "type": "number",
                    "minimum": 0,
                    "default": 1.0,
                    "description": "sequential and lattice packs: forcing beads lie at least "
                    "depth + floor_margin above the floor",
                },
                "isotropic_floor_margin": {
                    "type": "number",
                    "minimum": 0,
                    "default": 2.0,
                    "description": "isotropic packs: forcing beads lie at least depth + "
                    "isotropic_floor_margin above the floor (and in the upper half of the pack)",
                },
                "cluster_max_beads": {
                    "type": ["integer", "null"],
                    "minimum": 1,
                    "default": None,
                    "description": "isotropic packs: largest cluster a point force may be spread "
                    "over (cluster_force); null: the paper's ceil((k + 2) / 2) beads (k + 2 force "
                    "components, k = dim null M^T)",
                },
                "solver": {
                    "enum": ["auto", "lu"],
                    "default": "auto",
                    "description": "force solver of the sequential and lattice response jobs: "
                    "auto (the package's rank rule: loads along singular values below 1e-10 "
                    "s_max are refused) or lu (the unique forces of the square, invertible M, "
                    "accepted on their backward error; tall sequential packs beyond N ~ 6,000, "
                    "BENCHMARKS.md). Isotropic packs always use auto (their M is not square)",
                },
                "isotropic_n_splits": {
                    "type": "integer",
                    "minimum": 2,
                    "default": 25,
                    "description": "random splits per N_R for the noise function c(N_R) and its "
                    "error bars",
                },
            },
        },
        "moduli": {
            "type": "object",
            "description": "effective moduli of isotropic packs (paper Sec. V.A)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "bootstrap": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 1000,
                    "description": "bootstrap resamples over packs for the power-law fit errors",
                },
                "margin": {
                    "type": "number",
                    "minimum": 0,
                    "exclusiveMaximum": 0.5,
                    "default": 0.1,
                    "description": "fraction of the width L excluded at each side of the stress "
                    "averaging region (paper: L/10)",
                },
            },
        },
        "null_space": {
            "type": "object",
            "description": "null-space statistics of straight floors (paper Figs. "
            "HyperstaticNullVectors, NumberNullVectors; Appendix B)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "spacing": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 2.0,
                    "description": "distance between floor heights in mean diameters (paper: 2)",
                },
                "max_packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 30,
                    "description": "at most this many packs per size (the statistics converge "
                    "long before the paper's ensemble sizes)",
                },
            },
        },
        "cluster_pull": {
            "type": "object",
            "description": "one cluster pull drawn like the paper's Fig. ClusterPull, and the "
            "cluster sizes and point projections of every isotropic floor response store "
            "(paper Sec. IV.B)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "n_beads": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 512,
                    "description": "the drawn pack comes from the isotropic sweep point whose "
                    "n_beads is nearest this",
                },
                "null_space": {
                    "type": "integer",
                    "minimum": 0,
                    "default": 16,
                    "description": "wanted k = dim null M^T of the drawn floor cut (free top; "
                    "paper: 16); the scanned cut with k nearest this is drawn",
                },
                "packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 10,
                    "description": "packs scanned for that k (store order), each cut at every "
                    "height_step",
                },
                "height_step": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 2.0,
                    "description": "floor heights scanned: 0, height_step, 2 height_step, ... "
                    "below L_y (mean diameters)",
                },
                "require_cluster": {
                    "type": "boolean",
                    "default": True,
                    "description": "force the candidate bead nearest the middle of the forcing "
                    "band whose point force is not balanceable alone (a real cluster, as in the "
                    "figure); false: the nearest candidate whatever it needs",
                },
            },
        },
        "spectrum": {
            "type": "object",
            "description": "density of states (paper Figs. HardTopDoS, CompareDensityOfStates)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 10,
                    "description": "packs of the largest isotropic point that fits the dense "
                    "limit whose spectra are computed (dense SVD each)",
                },
            },
        },
        "speed_accuracy": {
            "type": "object",
            "description": "speed against accuracy studies (solvers, ensemble size, pack building)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "n_loads": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 10,
                    "description": "solver study: point loads per network",
                },
                "sizes": _list(
                    {"type": "integer", "minimum": 16},
                    "solver study: network sizes (beads) per family",
                    [250, 1000, 2000],
                ),
                "ensemble_draws": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 6,
                    "description": "ensemble-size study: random subsets per size",
                },
                "ensemble_bootstrap": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 100,
                    "description": "ensemble-size study: bootstrap resamples per subset",
                },
                "ensemble_targets": _list(
                    {"type": "number", "exclusiveMinimum": 0},
                    "ensemble-size study: light-cone errors (degrees) to extrapolate to",
                    [0.5, 1.0, 2.0, 5.0],
                ),
                "pack_building_sizes": _list(
                    {"type": "integer", "minimum": 16},
                    "pack-building study: jammed pack sizes",
                    [64, 128],
                ),
                "pack_building_packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 12,
                    "description": "pack-building study: packs per size and setting",
                },
                "pack_building_alpha": {
                    "type": "number",
                    "minimum": 1,
                    "default": 1.4,
                    "description": "pack-building study: bidisperse radius ratio",
                },
                "force_tols": _list(
                    {"type": "number", "exclusiveMinimum": 0},
                    "pack-building study: FIRE force tolerances scanned",
                    [1e-8, 1e-10, 1e-12, 1e-13, 1e-14],
                ),
                "dphi_mins": _list(
                    {"type": "number", "exclusiveMinimum": 0},
                    "pack-building study: smallest packing-fraction steps scanned",
                    [1e-4, 1e-6, 1e-8, 1e-10, 1e-12],
                ),
            },
        },
        "contact_swaps": {
            "type": "object",
            "description": "contact-swap experiments (paper Sec. VI, Fig. FixContactAngles; "
            "isostatic.workflow.jobs.contact_swaps)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "enabled": {
                    "type": "boolean",
                    "default": True,
                    "description": "run the experiments (they need a sequential point; the "
                    "isotropic ones also an isotropic point)",
                },
                "sequential_point": {
                    "type": ["string", "null"],
                    "default": None,
                    "description": "id of the sequential point to swap; null: bidisperse alpha "
                    "1.4 (else the first sequential point)",
                },
                "isotropic_point": {
                    "type": ["string", "null"],
                    "default": None,
                    "description": "id of the isotropic point to swap; null: the one with the "
                    "most beads",
                },
                "packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 6,
                    "description": "packs per experiment (the first ones of each ensemble)",
                },
                "forcings_per_pack": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 20,
                    "description": "point forcings per pack (the same beads in every variant)",
                },
                "bins": {
                    "type": "integer",
                    "minimum": 2,
                    "default": 45,
                    "description": "bins of the folded P(theta) on [0, pi/2] (45: 2 degrees)",
                },
                "target": {
                    "type": ["array", "null"],
                    "items": {"type": "number", "minimum": 0},
                    "minItems": 2,
                    "default": None,
                    "description": "first-stage target of the sequential packs: a histogram "
                    "on equal bins of [0, pi/2] (any scale; its length sets the bins); null: flat",
                },
                "neighbour_factor": {
                    "type": "number",
                    "minimum": 1,
                    "default": 1.4,
                    "description": "candidate pairs: centre distance < factor (r_i + r_j)",
                },
                "hyperstatic_factor": {
                    "type": "number",
                    "minimum": 1,
                    "default": 1.4,
                    "description": "hyperstatic packs: contacts between all pairs closer than "
                    "factor (r_i + r_j)",
                },
                "hyperstatic_neighbour_factor": {
                    "type": "number",
                    "minimum": 1,
                    "default": 1.8,
                    "description": "candidate pairs of the hyperstatic packs' swaps (above "
                    "hyperstatic_factor, else no pair is free)",
                },
                "stop_rate": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "maximum": 1,
                    "default": 0.01,
                    "description": "stop when fewer than this fraction of the last window "
                    "attempts was accepted (paper: 1 %)",
                },
                "window": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 1000,
                    "description": "attempts over which the acceptance rate is measured",
                },
                "max_attempts": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 200000,
                    "description": "hard cap on attempted moves per swap run",
                },
            },
        },
        "annealing": {
            "type": "object",
            "description": "annealed floors of the isotropic packs (paper Sec. IV.C, App. B; "
            "rule annealed_floors)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "packs": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 3,
                    "description": "packs per isotropic size (the first ones of the store)",
                },
                "max_n_beads": {
                    "type": ["integer", "null"],
                    "minimum": 1,
                    "default": None,
                    "description": "skip isotropic sizes above this (null: every size)",
                },
                "steps": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 400,
                    "description": "annealing steps per start (paper: of order 10^3; with the "
                    "structural energy most zero floors come within 400, issue 12)",
                },
                "energy": {
                    "enum": ["structural", "exact"],
                    "default": "structural",
                    "description": "annealing energy: structural = n - structural rank of M (a "
                    "matching; equal to dim null M on every floor measured, 10-20x cheaper, no "
                    "tolerance); exact = dim null M by the rank rule (ambiguous floors counted "
                    "high)",
                },
                "repeats": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 2,
                    "description": "independent runs (own seeds) from every start height",
                },
                "start_spacing": {
                    "type": ["number", "null"],
                    "exclusiveMinimum": 0,
                    "default": 2.0,
                    "description": "start heights every start_spacing mean diameters up the box; "
                    "null: height_fractions",
                },
                "max_starts": {
                    "type": ["integer", "null"],
                    "minimum": 1,
                    "default": None,
                    "description": "at most this many starts per pack, evenly spread (null: all)",
                },
                "height_fractions": _list(
                    {"type": "number", "minimum": 0, "exclusiveMaximum": 1},
                    "start heights as fractions of L_y (when start_spacing is null)",
                    [0.0, 0.25, 0.5, 0.75],
                ),
                "n_reference": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 3,
                    "description": "sequential reference packs per size for the eigenvalue "
                    "criterion of the chosen floor",
                },
                "band_half_width": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 2.5,
                    "description": "half width (mean diameters) of the null-count band that "
                    "follows a floor",
                },
                "max_span": {
                    "type": "integer",
                    "minimum": 2,
                    "default": 8,
                    "description": "a move rewires at most this many floor steps",
                },
                "jitter": {
                    "type": "number",
                    "minimum": 0,
                    "default": 0.2,
                    "description": "random-metric jitter of the detours (0: shortest detour, "
                    "the paper; 0.2 measured in issue 12)",
                },
                "temperature": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 1.0,
                    "description": "T0 of the schedule (null vectors)",
                },
                "schedule": {
                    "enum": ["log", "constant"],
                    "default": "log",
                    "description": "log: T0 / ln(t + 1) (the paper); constant: T0",
                },
                "restart_after": {
                    "type": ["integer", "null"],
                    "minimum": 1,
                    "default": 150,
                    "description": "return to the best floor and restart the schedule after "
                    "this many steps without improvement (null: never)",
                },
                "local_detours": {
                    "type": "boolean",
                    "default": False,
                    "description": "search detours in the band of the current floor first",
                },
                "aim": {
                    "type": "number",
                    "minimum": 0,
                    "maximum": 1,
                    "default": 0.0,
                    "description": "probability that a move is centred where the floor's null "
                    "vectors live (0: uniform, the paper)",
                },
                "stop_after_zero": {
                    "type": ["integer", "null"],
                    "minimum": 0,
                    "default": 100,
                    "description": "end a start this many steps after its first zero-null floor "
                    "(null: run every step, the paper)",
                },
                "forcings_per_floor": {
                    "type": "integer",
                    "minimum": 0,
                    "default": 10,
                    "description": "point (cluster) forces on each chosen annealed floor and on "
                    "the straight floor of the same pack (0: no responses)",
                },
            },
        },
        "null_stress": {
            "type": "object",
            "description": "the null-stress test (issue 14; paper Sec. III Fig. PullAtAngle, "
            "Sec. V Figs. HardTopContours and NullStress, the uniform load of Head et al.; rules "
            "null_stress and pull_at_angle)",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "enabled": {
                    "type": "boolean",
                    "default": True,
                    "description": "run the experiments (they need a sequential and an "
                    "isotropic point)",
                },
                "sequential_point": {
                    "type": ["string", "null"],
                    "default": None,
                    "description": "id of the sequential point; null: bidisperse alpha 1.4 "
                    "(else the first sequential point)",
                },
                "isotropic_point": {
                    "type": ["string", "null"],
                    "default": None,
                    "description": "id of the isotropic point; null: the one with n_beads "
                    "nearest 500 (the paper's N = 500)",
                },
                "packs": {
                    "type": ["integer", "null"],
                    "minimum": 1,
                    "default": None,
                    "description": "packs used per point (the first ones of each store); null: all",
                },
                "forcings_per_pack": {
                    "type": "integer",
                    "minimum": 1,
                    "default": 10,
                    "description": "point forcings per pack and experiment (realisations per "
                    "point = packs x forcings_per_pack)",
                },
                "angles": _list(
                    {"type": "number", "minimum": -90, "maximum": 90},
                    "force directions in degrees from -y toward +x (pull at angle and uniform "
                    "load)",
                    [0.0, 15.0, 30.0, 45.0, 60.0],
                ),
                "w_map": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 1.0,
                    "description": "coarse-graining radius w of the stress maps (mean diameters)",
                },
                "w_ratio": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 4.0,
                    "description": "coarse-graining radius w of the stress ratios (paper: 4 d)",
                },
                "n_locations": {
                    "type": "integer",
                    "minimum": 3,
                    "default": 300,
                    "description": "random locations of the stress-ratio scatter per system",
                },
                "grid_spacing": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 0.5,
                    "description": "spacing of the stress-map grid (mean diameters)",
                },
                "forcing_band": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 1.0,
                    "description": "packs with a ceiling are forced at free beads within this "
                    "of mid-height between floor and ceiling (the source in the centre)",
                },
                "load_width": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 0.5,
                    "description": "elastic strip: standard deviation of the Gaussian line load "
                    "(a bead radius)",
                },
                "min_sigma_yy_fraction": {
                    "type": "number",
                    "minimum": 0,
                    "exclusiveMaximum": 1,
                    "default": 0.01,
                    "description": "scatter: drop locations with |sigma_yy| below this fraction "
                    "of the largest (the paper drops them from its figure)",
                },
                "branch_min_sigma_yy_fraction": {
                    "type": "number",
                    "minimum": 0,
                    "exclusiveMaximum": 1,
                    "default": 0.001,
                    "description": "zero-shear branches: the same threshold for the branch "
                    "count (the ~10 branch lives where sigma_yy is small)",
                },
                "zero_shear_tol": {
                    "type": "number",
                    "exclusiveMinimum": 0,
                    "default": 0.05,
                    "description": "zero-shear window on |sigma_xy / sigma_yy| for the branches",
                },
                "uniform_margin": {
                    "type": "number",
                    "minimum": 0,
                    "default": 4.0,
                    "description": "uniform load: the bulk region keeps this distance from the "
                    "floor and top lines",
                },
                "bootstrap": {
                    "type": "integer",
                    "minimum": 2,
                    "default": 200,
                    "description": "bootstrap resamples over packs (peak positions, eta)",
                },
                "min_sigma_yy_z": {
                    "type": "number",
                    "minimum": 0,
                    "default": 3.0,
                    "description": "pack scatters: also drop locations where |sigma_yy| is below "
                    "this many standard errors (bootstrap over packs): there the ratios are noise",
                },
                "peak_smoothing": {
                    "type": "number",
                    "minimum": 0,
                    "default": 1.0,
                    "description": "pull at angle: Gaussian smoothing (standard deviation, mean "
                    "diameters) of the mean G_y before the cone maxima are located; 0: none",
                },
                "peak_window": {
                    "type": "number",
                    "minimum": 0,
                    "default": 1.0,
                    "description": "pull at angle: cone maxima are looked for at |x| > "
                    "peak_window (mean diameters) from the forcing bead",
                },
            },
        },
        "dask": {
            "type": "object",
            "description": "parallel execution inside a job",
            "additionalProperties": False,
            "default": {},
            "properties": {
                "scheduler": {
                    "type": ["string", "null"],
                    "pattern": "^[a-z][a-z0-9+]*://\\S+$",
                    "default": None,
                    "description": "address of an existing Dask scheduler (e.g. "
                    "tcp://host:8786); null: a local cluster sized from the rule's threads",
                },
            },
        },
    },
}


# ------------------------------------------------------------------------------ validation
def _key_path(parts) -> str:
    out = ""
    for part in parts:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out or "<config>"


def _fill_defaults(schema: Mapping[str, Any], instance: Any) -> Any:
    """Recursively add the schema's defaults for absent object keys."""
    if not isinstance(instance, dict) or "properties" not in schema:
        return instance
    for key, sub in schema["properties"].items():
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if key in instance:
            instance[key] = _fill_defaults(sub, instance[key])
    return instance


def _describe(error) -> str:
    path = _key_path(error.absolute_path)
    value = error.instance
    kind = error.validator
    limit = error.validator_value
    if kind == "additionalProperties":
        allowed = sorted(error.schema.get("properties", {}))
        extra = sorted(k for k in value if k not in allowed)
        where = f"{path}." if error.absolute_path else ""
        return f"{where}{extra[0]}: unknown key (allowed at {path}: {', '.join(allowed)})"
    if kind == "minimum":
        return f"{path} = {value!r}: must be >= {limit}"
    if kind == "maximum":
        return f"{path} = {value!r}: must be <= {limit}"
    if kind == "exclusiveMinimum":
        return f"{path} = {value!r}: must be > {limit}"
    if kind == "exclusiveMaximum":
        return f"{path} = {value!r}: must be < {limit}"
    if kind == "enum":
        return f"{path} = {value!r}: must be one of {', '.join(map(str, limit))}"
    if kind == "type":
        types = limit if isinstance(limit, list) else [limit]
        return f"{path} = {value!r}: must be of type {' or '.join(types)}"
    if kind == "required":
        return f"{path}: {error.message}"
    if kind == "uniqueItems":
        return f"{path} = {value!r}: values must be distinct (each gives one sweep point)"
    if kind == "pattern":
        return f"{path} = {value!r}: must look like scheme://address (e.g. tcp://host:8786)"
    return f"{path} = {value!r}: {error.message}"


def validate_config(config: Mapping[str, Any]) -> dict[str, Any]:
    """Check a configuration and return a copy with defaults filled in.

    Parameters
    ----------
    config : mapping
        Parsed YAML/JSON (e.g. Snakemake's ``config``).

    Returns
    -------
    dict
        The validated config with defaults; integers where the schema says integer.

    Raises
    ------
    ConfigError
        On the first problem (in key order), naming the key path and its value.
    """
    import jsonschema

    if not isinstance(config, Mapping):
        raise ConfigError(f"<config> = {config!r}: must be a mapping")
    instance = _fill_defaults(CONFIG_SCHEMA, json.loads(json.dumps(_plain(config, ()))))
    validator = jsonschema.Draft202012Validator(CONFIG_SCHEMA)
    errors = sorted(
        validator.iter_errors(instance), key=lambda e: [str(p) for p in e.absolute_path]
    )
    if errors:
        raise ConfigError(_describe(errors[0]))
    _semantic_checks(instance)
    return instance


def _plain(value: Any, path: tuple) -> Any:
    """Mappings and sequences as plain dict/list (JSON types); refuses NaN and infinities."""
    if isinstance(value, Mapping):
        return {k: _plain(v, (*path, k)) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_plain(v, (*path, i)) for i, v in enumerate(value)]
    if isinstance(value, float) and not math.isfinite(value):
        raise ConfigError(f"{_key_path(path)} = {value!r}: must be finite")
    return value


def _semantic_checks(config: dict[str, Any]) -> None:
    """Checks JSON schema does not express; also turns integral floats into ints."""
    sweep = config["sweep"]
    for family, entry in sweep.items():
        for key in ("n_beads",):
            entry[key] = [int(v) for v in entry.get(key, [])]
        if family == "sequential":
            width = entry.get("width")
            for i, n in enumerate(entry["n_beads"]):
                if width is not None and width > n:
                    raise ConfigError(
                        f"sweep.sequential.width = {width!r}: must not exceed "
                        f"n_beads ({n} at sweep.sequential.n_beads[{i}]): a pack needs at least "
                        "one bead per unit width"
                    )
    _builder_checks(sweep)
    _response_checks(config["response"])
    _annealing_checks(config["annealing"])
    if not any(_family_points(f, e) for f, e in sweep.items()):
        raise ConfigError(f"sweep = {sweep!r}: no sweep point (every parameter list is empty)")
    for key in ("packs", "forcings_per_pack"):
        block = config["ensemble"][key]
        for f in block:
            block[f] = int(block[f])
    config["seed"] = int(config["seed"])


#: Largest lattice position noise accepted (bead radii): at beta = 1 the Gaussian displacement of
#: a bead is as large as its radius, and bonds of length 2R start to reverse direction.
MAX_LATTICE_BETA = 1.0
#: Profile bins and strips must hold contacts: a strip thinner than this (mean diameters) holds
#: almost none (contact points are ~0.5 d apart), and bins narrower than it exhaust memory for
#: no resolution (the cone positions are set by bead-scale structure).
MIN_PROFILE_LENGTH = 0.05
MIN_STRIP_HEIGHT = 0.25


def _builder_checks(sweep: Mapping[str, Any]) -> None:
    """What the pack builders would reject, checked before any job runs."""
    if "sequential" in sweep:
        from isostatic.packs.sequential import minimum_width

        entry = sweep["sequential"]
        width = entry.get("width")
        if width is not None:
            for key in ("bidisperse_alpha", "polydisperse_alpha"):
                for i, alpha in enumerate(entry.get(key, [])):
                    if width < minimum_width(alpha):
                        raise ConfigError(
                            f"sweep.sequential.width = {width!r}: below the builder's minimum "
                            f"width {minimum_width(alpha):.3f} for alpha {alpha!r} "
                            f"(sweep.sequential.{key}[{i}]); use null or a larger width"
                        )
    if "isotropic" in sweep:
        for i, n in enumerate(sweep["isotropic"].get("n_beads", [])):
            if n < 16:
                raise ConfigError(
                    f"sweep.isotropic.n_beads[{i}] = {n!r}: the jammed builder needs at least 16 "
                    "beads"
                )
    if "lattice" in sweep:
        from isostatic.packs.lattices import lattice_shape

        entry = sweep["lattice"]
        for i, beta in enumerate(entry.get("beta", [])):
            if beta > MAX_LATTICE_BETA:
                raise ConfigError(
                    f"sweep.lattice.beta[{i}] = {beta!r}: above {MAX_LATTICE_BETA} bead radii the "
                    "position noise reverses bonds and the lattice is no longer the paper's"
                )
        for kind in entry.get("kind", []):
            for i, n in enumerate(entry.get("n_beads", [])):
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
    for i, d in enumerate(response.get("depths", []) or []):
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


def load_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML config file and validate it."""
    import yaml

    with open(path) as fh:
        data = yaml.safe_load(fh)
    return validate_config(data if data is not None else {})


def default_config() -> dict[str, Any]:
    """The schema's defaults with the paper's default sweep (as in ``config.yaml``)."""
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
        text = repr(value)
        return text.replace("+", "")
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


def _family_points(family: str, entry: Mapping[str, Any]) -> list[SweepPoint]:
    points = []
    if family == "sequential":
        width = entry.get("width")
        for key, dispersity in DISPERSITIES.items():
            for alpha in entry.get(key, []):
                for n in entry.get("n_beads", []):
                    w = None if width is None else float(width)
                    name = f"{dispersity}_alpha{format_value(float(alpha))}_N{n}"
                    if w is not None:
                        name += f"_W{format_value(w)}"
                    placement = entry.get("placement", SEQUENTIAL_DEFAULTS["placement"])
                    floor = entry.get("floor", SEQUENTIAL_DEFAULTS["floor"])
                    if placement != SEQUENTIAL_DEFAULTS["placement"]:
                        name += f"_{placement}"
                    if floor != SEQUENTIAL_DEFAULTS["floor"]:
                        name += f"_floor{floor}"
                    params = {
                        "dispersity": dispersity,
                        "alpha": float(alpha),
                        "n_beads": int(n),
                        "width": w,
                        "placement": placement,
                        "floor": floor,
                    }
                    points.append(SweepPoint(family, params, f"{family}/{name}"))
    elif family == "lattice":
        for kind in entry.get("kind", []):
            for beta in entry.get("beta", []):
                for n in entry.get("n_beads", []):
                    name = f"{kind}_beta{format_value(float(beta))}_N{n}"
                    params = {"kind": kind, "beta": float(beta), "n_beads": int(n)}
                    points.append(SweepPoint(family, params, f"{family}/{name}"))
    elif family == "isotropic":
        for alpha in entry.get("alpha", []):
            for n in entry.get("n_beads", []):
                name = f"alpha{format_value(float(alpha))}_N{n}"
                params = {"alpha": float(alpha), "n_beads": int(n)}
                points.append(SweepPoint(family, params, f"{family}/{name}"))
    else:  # pragma: no cover - the schema rejects other families
        raise ConfigError(f"sweep.{family}: unknown family")
    return points


def sweep_points(config: Mapping[str, Any]) -> list[SweepPoint]:
    """All sweep points of a config, in config order (family, list order); ids are unique.

    The config is validated first, so a raw parsed YAML mapping is accepted.
    """
    config = validate_config(config)
    points = []
    for family in FAMILIES:
        if family in config["sweep"]:
            points.extend(_family_points(family, config["sweep"][family]))
    ids = [p.id for p in points]
    dup = sorted({i for i in ids if ids.count(i) > 1})
    if dup:
        raise ConfigError(f"sweep gives duplicate sweep points {dup} (repeated values?)")
    return points


def point_by_id(config: Mapping[str, Any], point_id: str) -> SweepPoint:
    """The sweep point with id ``point_id`` (``family/point``)."""
    for point in sweep_points(config):
        if point.id == point_id:
            return point
    raise ConfigError(f"sweep point {point_id!r} is not in the config's sweep")


def default_sequential_point(points: list[SweepPoint]) -> SweepPoint | None:
    """The sequential point an experiment uses by default: bidisperse alpha 1.4 (the paper's
    packs), else the first sequential point, else None."""
    seq = [p for p in points if p.family == "sequential"]
    pick = [
        p
        for p in seq
        if p.parameters["dispersity"] == "bidisperse" and p.parameters["alpha"] == 1.4
    ]
    return (pick or seq or [None])[0]


def schema_json() -> str:
    """:data:`CONFIG_SCHEMA` as the text of ``workflow/schemas/config.schema.json``."""
    return json.dumps(CONFIG_SCHEMA, indent=2) + "\n"


if __name__ == "__main__":  # python -m isostatic.workflow.config: rewrite the JSON copy
    _target = Path(__file__).resolve().parents[3] / "workflow" / "schemas" / "config.schema.json"
    _target.write_text(schema_json())
    print(f"wrote {_target}")
