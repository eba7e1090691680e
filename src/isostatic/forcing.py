"""Which beads are forced, and how (paper Sec. II: a unit point force near the top; Sec. IV.B:
interior beads of isotropic packs).

Forcing beads
-------------
* ``"surface"`` (sequential packs and lattices, the paper's realisations): free beads whose centre
  is within ``surface_band`` of the local top surface (the highest free-bead centre within about one
  diameter in x) and at least ``depth + floor_margin`` above the floor (the highest fixed bead
  centre below the middle of the pack; ``info["floor_height"]`` for a floor cut).
* ``"interior"`` (isotropic packs with a floor, and with a ceiling): free beads at least
  ``depth + floor_margin`` above the floor and in the upper half of the region between the floor and
  the top free bead.

``n`` distinct beads are drawn with ``derive_rng(config seed, "response", point id, pack index)``
(isotropic experiments add the experiment name to the identity), so the choice does not depend on
the number of workers.


:class:`ResponseSettings` gathers the depth, bins, strip, forcing rule and cluster option of
one sweep point's realisations.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.mechanics.solvers import METHODS
from isostatic.network import ContactNetwork

__all__ = ["DOWN", "ResponseSettings", "choose_forcings", "forcing_candidates"]


DOWN = (0.0, -1.0)


# ------------------------------------------------------------------------------ settings
@dataclasses.dataclass(frozen=True)
class ResponseSettings:
    """How the realisations of one pack are made and measured.

    Attributes
    ----------
    depth : float
        Depth of the response line below the forcing bead (mean diameters, > 0).
    bin_width, strip_height : float
        Profile bins (see :func:`~isostatic.observables.response.depth_profile`), mean diameters.
    forcings : int
        Realisations per pack (distinct forcing beads; fewer when fewer candidates exist).
    rule : {"surface", "interior"}
        Forcing-bead rule (module docstring).
    surface_band : float
        ``"surface"``: largest depth of a forcing bead below the local top (mean diameters).
    floor_margin : float
        Forcing beads are at least ``depth + floor_margin`` above the floor.
    cluster : bool or "auto"
        Spread each load with :func:`~isostatic.mechanics.cluster_forces.cluster_force` (isotropic
        packs);
        ``"auto"`` (default): only on packs whose M^T has a null space (floppy modes found by
        the solver's rank analysis, e.g. some horizontal-bond kagome lattices), where a point
        force is almost never balanceable. The cluster size is stored per realisation.
    cluster_max_beads : int or None
        Largest cluster tried (None: cluster_force's default, the paper's
        ``ceil((k + 2) / 2)`` beads, i.e. k + 2 force components for k floppy modes).
    depths : tuple of float
        Extra depths (mean diameters) at which each realisation is also binned, for the
        multi-depth light-cone fit (``response.depths``; empty: none).
    solver : str
        :class:`~isostatic.mechanics.solvers.ForceSolver` method of the responses (``"auto"``;
        ``"lu"`` for the exact forces of tall, ill-conditioned sequential packs).
    """

    depth: float = 5.0
    bin_width: float = 0.5
    strip_height: float = 1.0
    forcings: int = 10
    rule: str = "surface"
    surface_band: float = 2.0
    floor_margin: float = 1.0
    cluster: bool | str = "auto"
    cluster_max_beads: int | None = None
    depths: tuple[float, ...] = ()
    solver: str = "auto_lu"

    def __post_init__(self) -> None:
        if self.solver not in METHODS:
            raise InvalidArgumentError(f"solver must be one of {METHODS}; got {self.solver!r}")
        object.__setattr__(self, "depths", tuple(float(d) for d in self.depths))
        if not all(math.isfinite(d) and d > 0 for d in self.depths):
            raise InvalidArgumentError(
                f"depths must be finite positive numbers; got {self.depths!r}"
            )
        for name in ("depth", "bin_width", "strip_height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise InvalidArgumentError(f"{name} must be a finite positive number; got {v!r}")
        for name in ("surface_band", "floor_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise InvalidArgumentError(f"{name} must be a finite number >= 0; got {v!r}")
        if (
            isinstance(self.forcings, bool)
            or not isinstance(self.forcings, int)
            or self.forcings < 1
        ):
            raise InvalidArgumentError(f"forcings must be an integer >= 1; got {self.forcings!r}")
        if self.cluster not in (True, False, "auto"):
            raise InvalidArgumentError(
                f"cluster must be True, False or 'auto'; got {self.cluster!r}"
            )
        if self.rule not in ("surface", "interior"):
            raise InvalidArgumentError(f"rule must be 'surface' or 'interior'; got {self.rule!r}")
        m = self.cluster_max_beads
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise InvalidArgumentError(
                f"cluster_max_beads must be None or an integer >= 1; got {m!r}"
            )

    def describe(self) -> str:
        """One line stating the forcing rule (stored in the attributes)."""
        spread = {
            True: "spread by cluster_force",
            False: "on the bead alone",
            "auto": "on the bead alone, spread by cluster_force on packs with floppy modes",
        }[self.cluster]
        if self.rule == "surface":
            return (
                f"free beads within {self.surface_band} of the local top surface and at least "
                f"depth + {self.floor_margin} above the floor; unit downward force {spread}"
            )
        return (
            f"free beads at least depth + {self.floor_margin} above the floor, in the upper half "
            f"between floor and top; unit downward force {spread}"
        )

    @classmethod
    def from_config(cls, config: Mapping[str, Any], family: str, experiment: str = "point"):
        """Settings of a family's experiment from a validated config."""
        r = config["response"]
        common = dict(
            depth=float(r["depth"]),
            bin_width=float(r["bin_width"]),
            strip_height=float(r["strip_height"]),
            forcings=int(config["ensemble"]["forcings_per_pack"][family]),
        )
        if family == "isotropic":
            return cls(
                **common,
                rule="interior",
                floor_margin=float(r["isotropic_floor_margin"]),
                cluster=True,
                cluster_max_beads=r["cluster_max_beads"],
            )
        return cls(
            **common,
            rule="surface",
            surface_band=float(r["surface_band"]),
            floor_margin=float(r["floor_margin"]),
            # Profiles at several depths for the multi-depth light-cone fit (issue 11).
            depths=tuple(float(d) for d in r.get("depths") or ()),
            solver=str(r["solver"]),
        )


# ------------------------------------------------------------------------------ forcing beads
def _floor_level(network: ContactNetwork) -> float:
    """Height of the floor: ``info["floor_height"]`` of a floor cut, else the top of the low
    fixed beads (sequential floors, lattice floors), else the lowest bead centre."""
    if "floor_height" in network.info:
        return float(network.info["floor_height"])
    fixed = network.fixed
    low_fixed = fixed & (network.positions[:, 1] < np.median(network.positions[:, 1]))
    if np.any(low_fixed):
        return float(network.positions[low_fixed, 1].max())
    if np.any(fixed):
        return float(network.positions[fixed, 1].min())
    return float(network.positions[:, 1].min())


def _local_top(network: ContactNetwork, reach: float = 1.0) -> np.ndarray:
    """Highest free-bead centre within ``reach`` in x (minimum image) of every bead, (N,)."""
    x = network.positions[:, 0]
    y = network.positions[:, 1]
    free = ~network.fixed
    periodic = network.periodic[0]
    width = network.box[0] if periodic else float(np.ptp(x) + 2 * reach)
    lo = 0.0 if periodic else float(x.min() - reach)
    ncol = max(1, int(width // reach))
    col = np.floor(((x - lo) % width if periodic else x - lo) / (width / ncol)).astype(np.int64)
    col = np.clip(col, 0, ncol - 1)
    tops = np.full(ncol, -np.inf)
    np.maximum.at(tops, col[free], y[free])
    # Neighbouring columns cover every bead within `reach` (column width >= reach).
    out = tops[col].copy()
    for shift in (-1, 1):
        nb = col + shift
        nb = nb % ncol if periodic else np.clip(nb, 0, ncol - 1)
        out = np.maximum(out, tops[nb])
    return out


def forcing_candidates(network: ContactNetwork, settings: ResponseSettings) -> np.ndarray:
    """Pack-local indices of the beads that may be forced (ascending), shape (m,)."""
    y = network.positions[:, 1]
    free = ~network.fixed
    floor = _floor_level(network)
    deep_enough = y >= floor + settings.depth + settings.floor_margin
    if settings.rule == "surface":
        near_top = y >= _local_top(network) - settings.surface_band
        keep = free & deep_enough & near_top
    else:
        top = float(y[free].max()) if np.any(free) else floor
        lowest = floor + settings.depth + settings.floor_margin
        upper = y >= max(lowest, 0.5 * (floor + top))
        keep = free & deep_enough & upper & (y < top)
    window = network.info.get("forcing_x_range")
    if window is not None:
        # A builder can restrict forcings in x (the open-line kagome keeps them away from its
        # pinned column: isostatic.packs.lattices).
        lo, hi = (float(v) for v in window)
        x = network.positions[:, 0]
        keep = keep & (x >= lo) & (x <= hi)
    return np.flatnonzero(keep)


def choose_forcings(candidates: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``min(n, m)`` distinct beads drawn from ``candidates`` (draw order), shape (k,)."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if candidates.size == 0:
        return candidates
    return rng.choice(candidates, size=min(int(n), candidates.size), replace=False)
