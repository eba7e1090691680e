"""One pack of a sweep point, built by its family's builder from its parameters and seed, and
the bookkeeping of an ensemble's failures.

Each pack's generator comes from ``derive_seed_sequence(seed, family, parameters, pack_index)``,
so a pack's bytes depend only on the config seed, the sweep point and its index, never on the
number of workers or the order in which tasks finish.

A pack fails when its builder raises a numerical error or returns a network whose
``info["status"]`` is not in :data:`OK_STATUSES` (``"isostatic"``, ``"ok"``; a missing status
counts as ``"ok"``); the failure is recorded with its reason (:class:`PackOutcome`) and the
ensemble goes on. :class:`EnsembleBuild` holds the outcomes of a sweep point in pack order and
says whether they exceed a failure rate (:meth:`EnsembleBuild.failure_message`).

The family -> builder mapping (:data:`BUILDERS`) is the one place that knows the builders'
signatures. Mapping :func:`build_pack` over packs (serially or on Dask) is the workflow's job.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.seeding import derive_seed_sequence

__all__ = [
    "BUILDERS",
    "BUILDER_NAMES",
    "MISSING_STATUS",
    "OK_STATUSES",
    "Builder",
    "EnsembleBuild",
    "EnsembleFailureError",
    "PackOutcome",
    "build_pack",
    "builder_for",
    "check_build_request",
    "default_width",
    "failed_outcome",
    "pack_seed_sequence",
]


Builder = Callable[[Mapping[str, Any], np.random.SeedSequence], ContactNetwork]


#: ``info["status"]`` values of a usable pack. The jammed builder says "isostatic", the
#: sequential one "ok"; the lattice builder records no status (it raises on failure), so a
#: missing status counts as "ok".
OK_STATUSES = frozenset({"isostatic", "ok"})


MISSING_STATUS = "ok"


class EnsembleFailureError(IsostaticError):
    """Too many packs of an ensemble failed; nothing was written."""


# ------------------------------------------------------------------------------- builders
def default_width(n_beads: int, alpha: float) -> float:
    """Sequential width for ``width: null``: ``max(sqrt(n_beads), minimum_width(alpha))``.

    ``sqrt(n_beads)`` mean diameters gives a roughly square pack; the builder's
    ``minimum_width`` takes over for large alpha or small N.
    """
    from isostatic.packs.sequential import minimum_width

    return max(math.sqrt(n_beads), float(minimum_width(alpha)))


def _sequential(p: Mapping[str, Any], seed: np.random.SeedSequence) -> ContactNetwork:
    from isostatic.packs.sequential import sequential

    width = p["width"] if p.get("width") is not None else default_width(p["n_beads"], p["alpha"])
    return sequential(
        n_beads=p["n_beads"],
        width=width,
        alpha=p["alpha"],
        dispersity=p["dispersity"],
        seed=seed,
        # The sweep's variant (config sweep.sequential.placement / floor); points built before
        # these parameters existed used the builder's defaults.
        placement=p.get("placement", "from_above"),
        floor=p.get("floor", "bumpy"),
    )


def _lattice(p: Mapping[str, Any], seed: np.random.SeedSequence) -> ContactNetwork:
    from isostatic.packs.lattices import lattice

    return lattice(kind=p["kind"], n_beads=p["n_beads"], beta=p["beta"], seed=seed)


def _isotropic(p: Mapping[str, Any], seed: np.random.SeedSequence) -> ContactNetwork:
    from isostatic.packs.jammed import jammed

    return jammed(n_beads=p["n_beads"], alpha=p["alpha"], seed=seed)


#: Family -> ``builder(parameters, seed_sequence) -> ContactNetwork``. Builders are imported
#: lazily so that a missing builder only matters to the family that needs it.
BUILDERS: dict[str, Builder] = {
    "sequential": _sequential,
    "lattice": _lattice,
    "isotropic": _isotropic,
}


BUILDER_NAMES = {
    "sequential": "isostatic.packs.sequential.sequential",
    "lattice": "isostatic.packs.lattices.lattice",
    "isotropic": "isostatic.packs.jammed.jammed",
}


def builder_for(family: str) -> Builder:
    """The builder of a family (see :data:`BUILDERS`)."""
    try:
        return BUILDERS[family]
    except KeyError:
        raise ValueError(f"family = {family!r}: must be one of {sorted(BUILDERS)}") from None


# ---------------------------------------------------------------------------- one pack
def pack_seed_sequence(
    seed: int, family: str, parameters: Mapping[str, Any], pack_index: int
) -> np.random.SeedSequence:
    """The SeedSequence of pack ``pack_index`` of a sweep point (its entropy is stored)."""
    return derive_seed_sequence(seed, family, dict(parameters), int(pack_index))


@dataclasses.dataclass(frozen=True)
class PackOutcome:
    """What one pack task produced.

    Attributes
    ----------
    pack_index : int
    status : str
        ``info["status"]`` of the network, or ``"error"`` when the builder raised.
    reason : str
        Why the pack failed (empty when it succeeded).
    network : ContactNetwork or None
        The network (also for a non-isostatic status, for diagnostics); None on an exception.
    entropy : tuple of int
        The pack's SeedSequence entropy words.
    seconds : float
        Wall time of the build.
    """

    pack_index: int
    status: str
    reason: str
    network: ContactNetwork | None
    entropy: tuple[int, ...]
    seconds: float

    @property
    def ok(self) -> bool:
        """True when the pack is usable (status ``"isostatic"``)."""
        return self.network is not None and self.status in OK_STATUSES


def _entropy(ss: np.random.SeedSequence) -> tuple[int, ...]:
    return tuple(int(w) for w in np.atleast_1d(ss.entropy))


def failed_outcome(
    seed: int, family: str, parameters: Mapping[str, Any], pack_index: int, exc: BaseException
) -> PackOutcome:
    """The outcome of a pack whose task was lost (e.g. a killed worker): recorded, not dropped."""
    ss = pack_seed_sequence(seed, family, parameters, pack_index)
    return PackOutcome(
        int(pack_index), "error", f"{type(exc).__name__}: {exc}", None, _entropy(ss), 0.0
    )


def build_pack(
    builder: Builder,
    family: str,
    parameters: Mapping[str, Any],
    seed: int,
    pack_index: int,
) -> PackOutcome:
    """Build one pack; never raises for a builder failure (the outcome records it).

    This is the Dask task; everything it needs travels in its arguments.
    """
    ss = pack_seed_sequence(seed, family, parameters, pack_index)
    entropy = _entropy(ss)
    start = time.perf_counter()
    try:
        network = builder(parameters, ss)
    except (IsostaticError, np.linalg.LinAlgError, FloatingPointError) as exc:
        # A numerical failure of one pack is an outcome; anything else is a bug and propagates.
        return PackOutcome(
            int(pack_index),
            "error",
            f"{type(exc).__name__}: {exc}",
            None,
            entropy,
            time.perf_counter() - start,
        )
    seconds = time.perf_counter() - start
    if not isinstance(network, ContactNetwork):
        return PackOutcome(
            int(pack_index),
            "error",
            f"builder returned {type(network).__name__}, not a ContactNetwork",
            None,
            entropy,
            seconds,
        )
    status = str(network.info.get("status", MISSING_STATUS))
    reason = "" if status in OK_STATUSES else str(network.info.get("reason", "")) or status
    return PackOutcome(int(pack_index), status, reason, network, entropy, seconds)


def _is_int(value: Any) -> bool:
    return not isinstance(value, bool) and isinstance(value, (int, np.integer))


def check_build_request(
    n_packs: Any, seed: Any, threads: Any, max_failure_rate: float | None
) -> None:
    """Raise ValueError unless ``n_packs >= 1``, ``seed >= 0``, ``threads >= 1`` are integers
    and ``max_failure_rate`` is None or in [0, 1]."""
    if not _is_int(n_packs) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    if not _is_int(seed) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer; got {seed!r}")
    if not _is_int(threads) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1; got {threads!r}")
    if max_failure_rate is not None and not 0.0 <= float(max_failure_rate) <= 1.0:
        raise ValueError(f"max_failure_rate must be in [0, 1]; got {max_failure_rate!r}")


# ------------------------------------------------------------------------------- ensemble
@dataclasses.dataclass(frozen=True)
class EnsembleBuild:
    """The packs of one sweep point, in pack order.

    Attributes
    ----------
    point : object
        The sweep point (anything with ``family``, ``parameters`` and ``id``; the workflow's
        :class:`~isostatic.workflow.config.SweepPoint`).
    seed : int
        The config seed.
    outcomes : tuple of PackOutcome
        One per requested pack, in pack order.
    seconds : float
        Wall time of the whole build.
    """

    point: Any
    seed: int
    outcomes: tuple[PackOutcome, ...]
    seconds: float

    @property
    def networks(self) -> list[ContactNetwork]:
        """Successful networks, in pack order."""
        return [o.network for o in self.outcomes if o.ok]

    @property
    def failures(self) -> list[PackOutcome]:
        """Failed packs, in pack order."""
        return [o for o in self.outcomes if not o.ok]

    @property
    def n_requested(self) -> int:
        return len(self.outcomes)

    @property
    def failure_rate(self) -> float:
        """Fraction of requested packs that failed (0 for an empty request)."""
        return len(self.failures) / self.n_requested if self.outcomes else 0.0

    def failure_message(self, max_failure_rate: float | None) -> str | None:
        """Why the ensemble is rejected (failure rate above ``max_failure_rate``), else None."""
        if max_failure_rate is None or self.failure_rate <= max_failure_rate:
            return None
        reasons = sorted({o.reason for o in self.failures})
        return (
            f"{self.point.id}: {len(self.failures)} of {self.n_requested} packs failed "
            f"(rate {self.failure_rate:.3f} > max_failure_rate {max_failure_rate}); "
            f"reasons: {reasons[:5]}"
        )

    def scalars(self) -> dict[str, np.ndarray]:
        """Per stored pack: ``pack_index`` (P,) int64 and ``seed_entropy`` (P, k) uint64."""
        ok = [o for o in self.outcomes if o.ok]
        width = max((len(o.entropy) for o in ok), default=0)
        entropy = np.zeros((len(ok), width), dtype=np.uint64)
        for row, o in enumerate(ok):
            entropy[row, : len(o.entropy)] = o.entropy
        return {
            "pack_index": np.array([o.pack_index for o in ok], dtype=np.int64),
            "seed_entropy": entropy,
        }

    def attrs(self) -> dict[str, Any]:
        """Store attributes describing the build (no timings that would vary in arrays)."""
        return {
            "family": self.point.family,
            "parameters": dict(self.point.parameters),
            "point_id": self.point.id,
            "config_seed": int(self.seed),
            "builder": BUILDER_NAMES.get(self.point.family, "custom"),
            "n_requested": self.n_requested,
            "n_failed": len(self.failures),
            "failure_rate": self.failure_rate,
            "failures": [
                {"pack_index": o.pack_index, "status": o.status, "reason": o.reason}
                for o in self.failures
            ],
            "build_seconds": round(self.seconds, 3),
        }
