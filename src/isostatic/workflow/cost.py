"""What a config will cost: the sweep it expands to and a core-time estimate, printed before a
run starts (Snakefile ``onstart``), with a warning when the estimate is large.

The per-pack costs are fits to this machine's measurements in ``BENCHMARKS.md`` (2-core
x86-64, 2026-12): a sequential pack ~0.05 s at N = 2,000 growing like N^1.25; a jammed pack
~6 s at N = 1,024 growing like N^1.95; a lattice ~0.03 s at N = 2,340; a realisation (one
factorisation shared by a pack's loads, a solve and a profile) ~3.5 ms at N = 512 growing like
N (isotropic experiments, with cluster forces on floppy floors: ~21 ms at N = 1,024). They
are order-of-magnitude guides (the paper profile is estimated at 0.38 core-hours of builds and
responses; its whole run measured 0.95 core-hours with the studies); the studies (annealing,
null space, speed/accuracy) add a few core-minutes on the default sweep.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any

from isostatic.workflow.config import sweep_points

__all__ = ["WARN_CORE_HOURS", "SweepCost", "estimate_cost"]

#: Above this estimate (core-hours) the run starts with a warning.
WARN_CORE_HOURS = 2.0

# (seconds at n_ref, n_ref, exponent): per pack, from BENCHMARKS.md.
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


@dataclasses.dataclass(frozen=True)
class SweepCost:
    """The expanded sweep and its estimated core time.

    Attributes
    ----------
    points : tuple of (str, int, int)
        ``(point id, packs, realisations)`` per sweep point.
    core_seconds : float
        Estimated build + response core time (seconds).
    """

    points: tuple[tuple[str, int, int], ...]
    core_seconds: float

    @property
    def core_hours(self) -> float:
        return self.core_seconds / 3600.0

    def summary(self) -> str:
        """Lines for the start of a run: one per point, then the total and any warning."""
        lines = [f"isostatic: {len(self.points)} sweep points"]
        lines += [f"  {pid}: {p} packs, {r} realisations" for pid, p, r in self.points]
        lines.append(
            f"isostatic: estimated {self.core_hours:.2f} core-hours for builds and responses "
            f"(~{self.core_hours / 2:.2f} h on 2 cores), from BENCHMARKS.md per-pack costs"
        )
        if self.core_hours > WARN_CORE_HOURS:
            lines.append(
                f"isostatic: WARNING: the estimate exceeds {WARN_CORE_HOURS} core-hours; check "
                "the ensemble sizes, or run on a cluster (README, 'Beyond one machine')"
            )
        return "\n".join(lines)


def _scaled(cost: tuple[float, int, float], n: int) -> float:
    seconds, n_ref, exponent = cost
    return seconds * (max(n, 1) / n_ref) ** exponent


def estimate_cost(config: Mapping[str, Any]) -> SweepCost:
    """The sweep of a validated ``config`` and its estimated core time."""
    packs = config["ensemble"]["packs"]
    forcings = config["ensemble"]["forcings_per_pack"]
    rows, total = [], 0.0
    for point in sweep_points(config):
        n = int(point.parameters["n_beads"])
        p, f = int(packs[point.family]), int(forcings[point.family])
        real = p * f * _EXPERIMENTS[point.family]
        total += p * _scaled(_BUILD[point.family], n) + real * _scaled(
            _REALISATION[point.family], n
        )
        rows.append((point.id, p, real))
    return SweepCost(tuple(rows), total)
