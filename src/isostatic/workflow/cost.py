"""What a config will cost: the sweep it expands to and a core-time estimate, printed before a
run starts (Snakefile ``onstart``); a run above :data:`REFUSE_CORE_HOURS` is refused before any
job unless the config sets ``allow_expensive: true`` (issue 28.10).

The per-unit costs (:data:`_BUILD`, :data:`_REALISATION` and the smaller loops below) are fits
to this machine's measurements in ``benchmarks/README.md`` (2-core x86-64, 2026-12). Every
parameter that scales the work enters: the radius ratio (the builders' widths and neighbour
searches grow like alpha^2 above the paper's 1.4), the pack and forcing counts, the bootstrap
resamples, the noise-function splits and each study's counts. They are order-of-magnitude guides
(the paper config is estimated at 0.4 core-hours of builds and responses; its whole run measured
0.95 core-hours with the studies).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

from isostatic.errors import ConfigError
from isostatic.workflow.config import SweepPoint, sweep_points

__all__ = [
    "REFUSE_CORE_HOURS",
    "WARN_CORE_HOURS",
    "SweepCost",
    "check_cost",
    "estimate_cost",
    "point_seconds",
]

#: Above this estimate (core-hours) the run starts with a warning.
WARN_CORE_HOURS = 2.0
#: Above this estimate (a day on the 2 cores of a laptop) the run is refused unless the config
#: sets ``allow_expensive: true``.
REFUSE_CORE_HOURS = 48.0

# (seconds at n_ref, n_ref, exponent): per pack, from benchmarks/README.md.
_BUILD = {
    "sequential": (0.05, 2000, 1.25),
    "lattice": (0.03, 2340, 1.0),
    "isotropic": (6.0, 1024, 1.95),
}
_REALISATION = {
    "sequential": (3.5e-3, 512, 1.0),
    "lattice": (3.5e-3, 512, 1.0),
    # Per experiment: floor-cut packs need cluster forces and rank-revealing (deflated) solves;
    # the paper profile's respond_isotropic job at N = 1,024 took 7.6 core-minutes for
    # 120 packs x 20 forcings x 3 experiments (README, 2026-12-13).
    "isotropic": (2.1e-2, 1024, 1.5),
}
#: Isotropic packs run three experiments (floor, ceiling, hyperstatic ceiling) per forcing.
_EXPERIMENTS = {"sequential": 1, "lattice": 1, "isotropic": 3}
#: Seconds per unit of the smaller loops (orders of magnitude, measured on the default run).
_PER_RESAMPLE = 1e-3  # one bootstrap resample of a fit or a peak position
_PER_SPLIT = 1e-5  # one realisation in one random split of the noise function
_PER_SWAP_ATTEMPT = 1e-4  # one attempted contact swap (N = 512)
_PER_ANNEAL_STEP = 2e-3  # one annealing step with the structural energy (N = 512)


@dataclasses.dataclass(frozen=True)
class SweepCost:
    """The expanded sweep and its estimated core time.

    Attributes
    ----------
    points : tuple of (str, int, int)
        ``(point id, packs, realisations)`` per sweep point.
    core_seconds : float
        Estimated core time of the whole run (seconds): builds, responses, fits, studies.
    studies : tuple of (str, float)
        ``(name, core seconds)`` of the parts besides builds and responses.
    """

    points: tuple[tuple[str, int, int], ...]
    core_seconds: float
    studies: tuple[tuple[str, float], ...] = ()

    @property
    def core_hours(self) -> float:
        return self.core_seconds / 3600.0

    def summary(self, cores: int = 2) -> str:
        """Lines for the start of a run: one per point, the parts, the total and any warning."""
        cores = max(int(cores or 1), 1)
        lines = [f"isostatic: {len(self.points)} sweep points"]
        lines += [f"  {pid}: {p} packs, {r} realisations" for pid, p, r in self.points]
        lines += [f"  {name}: {_duration(s)} core time" for name, s in self.studies]
        lines.append(
            f"isostatic: estimated {_duration(self.core_seconds)} of core time "
            f"(~{_duration(self.core_seconds / cores)} on {cores} core{'s' * (cores > 1)}), "
            "from benchmarks/README.md per-unit costs"
        )
        if self.core_hours > WARN_CORE_HOURS:
            lines.append(
                f"isostatic: WARNING: the estimate exceeds {WARN_CORE_HOURS} core-hours; check "
                "the ensemble sizes, or run on a cluster (README, 'Beyond one machine')"
            )
        return "\n".join(lines)


def _duration(seconds: float) -> str:
    """Seconds as the largest unit that keeps two significant digits (never '0.00 h')."""
    if seconds >= 3600:
        return f"{seconds / 3600:.2f} core-hours".replace(" core-hours", " h")
    if seconds >= 60:
        return f"{seconds / 60:.1f} min"
    return f"{seconds:.1f} s"


def _scaled(cost: tuple[float, int, float], n: int) -> float:
    seconds, n_ref, exponent = cost
    return seconds * (max(n, 1) / n_ref) ** exponent


def _alpha_factor(parameters: Mapping[str, Any]) -> float:
    """Growth of a build with the radius ratio: the builders' widths and neighbour searches."""
    return max(float(parameters.get("alpha", 1.0)) / 1.4, 1.0) ** 2


def _point_cost(config: Mapping[str, Any], point: SweepPoint) -> tuple[int, int, float, float]:
    """``(packs, realisations, seconds per realisation, build seconds)`` of a sweep point."""
    family, n = point.family, int(point.parameters["n_beads"])
    p = int(config["ensemble"]["packs"][family])
    real = p * int(config["ensemble"]["forcings_per_pack"][family]) * _EXPERIMENTS[family]
    build = p * _scaled(_BUILD[family], n) * _alpha_factor(point.parameters)
    return p, real, _scaled(_REALISATION[family], n), build


def point_seconds(config: Mapping[str, Any], point: SweepPoint) -> dict[str, float]:
    """Estimated serial core seconds of a sweep point's ``build`` and ``respond`` jobs.

    The workflow sizes those jobs from it (``dask.parallel_above_seconds``): a job estimated
    below the threshold runs serially in its own process, since starting a local Dask cluster
    (a scheduler, and worker processes that import the package) costs ~10 core seconds.
    """
    _, real, one, build = _point_cost(config, point)
    return {"build": build, "respond": real * one}


def estimate_cost(config: Mapping[str, Any]) -> SweepCost:
    """The sweep of a validated ``config`` and its estimated core time."""
    costs = [(point.id, _point_cost(config, point)) for point in sweep_points(config)]
    total = sum(build + real * one for _, (_, real, one, build) in costs)
    parts = _study_costs(config, dict(costs))
    rows = tuple((pid, p, real) for pid, (p, real, _, _) in costs)
    return SweepCost(rows, total + sum(s for _, s in parts), tuple(parts))


def _study_costs(config: Mapping[str, Any], per_real: Mapping[str, tuple]) -> list:
    """(name, core seconds) of the fits and of each study in ``studies``."""
    realisations = sum(r for _, r, _, _ in per_real.values())
    parts = [
        (
            "noise-function splits",
            config["response"]["isotropic_n_splits"] * realisations * _PER_SPLIT,
        ),
        ("moduli bootstrap", config["moduli"]["bootstrap"] * _PER_RESAMPLE),
    ]
    studies = set(config["studies"])
    if "null_stress" in studies:
        c = config["null_stress"]
        seconds = c["bootstrap"] * _PER_RESAMPLE * 4
        for key in ("sequential_point", "isotropic_point"):
            if c[key] in per_real:
                p, _, one, _ = per_real[c[key]]
                used = p if c["packs"] is None else min(p, c["packs"])
                seconds += used * c["forcings_per_pack"] * (2 + len(c["angles"])) * one
        parts.append(("null_stress", seconds))
    if "contact_swaps" in studies:
        c = config["contact_swaps"]
        runs = 3 + (c["isotropic_point"] is not None)
        parts.append(("contact_swaps", runs * c["packs"] * c["max_attempts"] * _PER_SWAP_ATTEMPT))
    if "annealing" in studies:
        c = config["annealing"]
        starts = c["max_starts"] or 1 / (c["start_spacing"] or 0.25) * 30
        steps = len(c["points"]) * c["packs"] * c["repeats"] * starts * c["steps"]
        parts.append(("annealing", steps * _PER_ANNEAL_STEP))
    if "ensemble_size" in studies:
        c = config["speed_accuracy"]
        parts.append(
            (
                "ensemble_size",
                len(per_real) * c["ensemble_draws"] * c["ensemble_bootstrap"] * _PER_RESAMPLE,
            )
        )
    if "pack_building" in studies:
        c = config["speed_accuracy"]
        settings = len(c["force_tols"]) + len(c["dphi_mins"])
        builds = sum(_scaled(_BUILD["isotropic"], n) for n in c["pack_building_sizes"])
        parts.append(("pack_building", builds * settings * c["pack_building_packs"]))
    if "speed_accuracy" in studies:
        c = config["speed_accuracy"]
        solves = sum(_scaled(_REALISATION["sequential"], n) ** 1.5 for n in c["sizes"])
        parts.append(("speed_accuracy", 3 * c["n_loads"] * solves * 10 + 60.0))
    return [(name, float(s)) for name, s in parts if math.isfinite(s)]


def check_cost(config: Mapping[str, Any], cost: SweepCost | None = None) -> SweepCost:
    """The cost of a validated config; refuses one above :data:`REFUSE_CORE_HOURS` unless
    ``allow_expensive`` is true.

    Raises
    ------
    ConfigError
        Naming the estimate, the limit and the override key.
    """
    cost = estimate_cost(config) if cost is None else cost
    if cost.core_hours > REFUSE_CORE_HOURS and not config["allow_expensive"]:
        biggest = sorted(cost.points, key=lambda row: -row[2])[:3]
        raise ConfigError(
            f"estimated {cost.core_hours:.0f} core-hours, above the limit of "
            f"{REFUSE_CORE_HOURS:.0f} (a day on 2 cores); largest points: "
            f"{', '.join(f'{pid} ({p} packs, {r} realisations)' for pid, p, r in biggest)}. "
            "Shrink the sweep or the ensembles, or set allow_expensive: true"
        )
    return cost
