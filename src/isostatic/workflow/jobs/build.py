"""Build the ensemble of one sweep point: one task per pack, serially or on a Dask cluster.

Each pack's generator comes from ``derive_seed_sequence(seed, family, parameters, pack_index)``,
so a pack's bytes depend only on the config seed, the sweep point and its index, never on the
number of workers or the order in which tasks finish. Tasks are submitted with ``pure=False``
(Dask would otherwise compute identical-looking calls once).

A pack fails when its builder raises or returns a network whose ``info["status"]`` is not in
:data:`OK_STATUSES` (``"isostatic"``, ``"ok"``; a missing status counts as ``"ok"``); the
failure is recorded with its reason and the ensemble goes on. Only successful packs are stored;
the store attributes carry ``n_requested``, ``n_failed``, ``failure_rate`` and the list of
``failures``. A failure rate above ``max_failure_rate`` raises :class:`EnsembleFailureError`
and writes no store.

The family -> builder mapping (:data:`BUILDERS`) is the one place that knows the builders'
signatures.
"""

from __future__ import annotations

import dataclasses
import logging
import math
import os
import shutil
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.seeding import derive_seed_sequence
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import is_complete, read_attrs, write_ensemble
from isostatic.workflow.tasks import map_tasks

__all__ = [
    "BUILDERS",
    "BUILDER_NAMES",
    "MISSING_STATUS",
    "OK_STATUSES",
    "Builder",
    "EnsembleBuild",
    "EnsembleFailureError",
    "PackOutcome",
    "build_ensemble",
    "build_pack",
    "builder_for",
    "default_width",
    "pack_seed_sequence",
    "run_build_job",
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
def pack_seed_sequence(seed: int, point: SweepPoint, pack_index: int) -> np.random.SeedSequence:
    """The SeedSequence of pack ``pack_index`` of ``point`` (its entropy is stored per pack)."""
    return derive_seed_sequence(seed, point.family, dict(point.parameters), int(pack_index))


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
    ss = derive_seed_sequence(seed, family, dict(parameters), int(pack_index))
    entropy = tuple(int(w) for w in np.atleast_1d(ss.entropy))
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


# ------------------------------------------------------------------------------- ensemble
@dataclasses.dataclass(frozen=True)
class EnsembleBuild:
    """The result of :func:`build_ensemble`.

    Attributes
    ----------
    point : SweepPoint
    seed : int
        The config seed.
    outcomes : tuple of PackOutcome
        One per requested pack, in pack order.
    seconds : float
        Wall time of the whole build.
    """

    point: SweepPoint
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


def _log_outcome(logger: logging.Logger, o: PackOutcome, done: int, total: int) -> None:
    if o.ok:
        logger.info("pack %d done (%d/%d) in %.2f s", o.pack_index, done, total, o.seconds)
    else:
        logger.warning(
            "pack %d FAILED (%d/%d): status=%s reason=%s", o.pack_index, done, total, o.status,
            o.reason,
        )  # fmt: skip


def build_ensemble(
    point: SweepPoint,
    n_packs: int,
    seed: int,
    *,
    threads: int = 1,
    scheduler: str | None = None,
    log: str | os.PathLike | logging.Logger | None = None,
    progress: bool = True,
    max_failure_rate: float | None = None,
    builder: Builder | None = None,
) -> EnsembleBuild:
    """Build the ``n_packs`` packs of a sweep point.

    Parameters
    ----------
    point : SweepPoint
    n_packs : int
        Packs to build (>= 1).
    seed : int
        Config seed (>= 0).
    threads : int
        Worker processes of the local Dask cluster; 1 builds serially in this process. Ignored
        when ``scheduler`` is given.
    scheduler : str, optional
        Address of an existing Dask scheduler to send the tasks to.
    log : path, Logger or None
        Where progress lines go (a file is appended to).
    progress : bool
        Log one line per completed pack (otherwise only failures and the summary).
    max_failure_rate : float, optional
        Raise :class:`EnsembleFailureError` when more than this fraction of packs fail.
    builder : callable, optional
        ``builder(parameters, seed_sequence) -> ContactNetwork``; default
        ``builder_for(point.family)``. Must be picklable for Dask.

    Returns
    -------
    EnsembleBuild
        Outcomes in pack order; ``.networks`` are the successful networks in pack order.
    """
    if not isinstance(point, SweepPoint):
        raise TypeError(f"point must be a SweepPoint; got {type(point).__name__}")
    if isinstance(n_packs, bool) or not isinstance(n_packs, (int, np.integer)) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"seed must be a non-negative integer; got {seed!r}")
    if isinstance(threads, bool) or not isinstance(threads, (int, np.integer)) or threads < 1:
        raise ValueError(f"threads must be an integer >= 1; got {threads!r}")
    if max_failure_rate is not None and not 0.0 <= float(max_failure_rate) <= 1.0:
        raise ValueError(f"max_failure_rate must be in [0, 1]; got {max_failure_rate!r}")
    build = builder if builder is not None else builder_for(point.family)
    params = dict(point.parameters)
    # More workers than packs would only cost start-up time.
    n_packs, seed, threads = int(n_packs), int(seed), min(int(threads), int(n_packs))

    start = time.perf_counter()
    outcomes: dict[int, PackOutcome] = {}
    with job_logger(log) as logger:
        where = scheduler or ("serial" if threads == 1 else f"LocalCluster({threads} processes)")
        logger.info("building %s: %d packs, seed %d, on %s", point.id, n_packs, seed, where)

        def report(k: int, o: PackOutcome, done: int) -> None:
            if progress or not o.ok:
                _log_outcome(logger, o, done, n_packs)

        def killed(k: int, exc: BaseException) -> PackOutcome:
            # A dead worker (KilledWorker) loses that pack only; it is recorded, never dropped.
            ss = pack_seed_sequence(seed, point, k)
            entropy = tuple(int(w) for w in np.atleast_1d(ss.entropy))
            return PackOutcome(k, "error", f"{type(exc).__name__}: {exc}", None, entropy, 0.0)

        built = map_tasks(
            build_pack,
            [(build, point.family, params, seed, k) for k in range(n_packs)],
            threads=threads,
            scheduler=scheduler,
            on_result=report,
            killed=killed,
        )
        outcomes = dict(enumerate(built))
        result = EnsembleBuild(
            point, seed, tuple(outcomes[k] for k in range(n_packs)), time.perf_counter() - start
        )
        logger.info(
            "%s: %d/%d packs ok, failure rate %.3f, %.2f s",
            point.id,
            len(result.networks),
            n_packs,
            result.failure_rate,
            result.seconds,
        )
        if max_failure_rate is not None and result.failure_rate > max_failure_rate:
            reasons = sorted({o.reason for o in result.failures})
            message = (
                f"{point.id}: {len(result.failures)} of {n_packs} packs failed "
                f"(rate {result.failure_rate:.3f} > max_failure_rate {max_failure_rate}); "
                f"reasons: {reasons[:5]}"
            )
            logger.error(message)
            raise EnsembleFailureError(message)
    return result


# ------------------------------------------------------------------------- Snakemake job
def run_build_job(
    point: SweepPoint,
    out_path: str | os.PathLike,
    *,
    n_packs: int,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
    builder: Builder | None = None,
) -> Path:
    """Build one sweep point's ensemble store (the body of Snakemake's ``build_ensemble``).

    Skips the work when a complete store for the same point, seed and pack count exists. An
    incomplete directory at ``out_path`` (not written by :func:`write_ensemble`) is removed.
    Every value that shapes the store arrives as an argument (the rule's ``params``).

    Parameters
    ----------
    point : SweepPoint
    out_path : path-like
        Final store path.
    n_packs : int
        Packs to build (config ``ensemble.packs.<family>``).
    seed : int
        Config seed.
    max_failure_rate : float
        Config ``ensemble.max_failure_rate``: above it the job fails and writes nothing.
    threads : int
        Dask worker processes (see :func:`build_ensemble`).
    log_path : path-like or None
        Progress log file.
    scheduler : str, optional
        Address of an existing Dask scheduler (config ``dask.scheduler``).
    builder : callable, optional
        Override of the family's builder (tests).

    Returns
    -------
    Path
        ``out_path``.
    """
    out_path = Path(out_path)
    expected = {
        "family": point.family,
        "parameters": dict(point.parameters),
        "config_seed": int(seed),
        "n_requested": int(n_packs),
    }
    with job_logger(log_path) as logger:
        if is_complete(out_path):
            attrs = read_attrs(out_path)
            if all(attrs.get(k) == v for k, v in expected.items()):
                logger.info("%s: complete store %s exists; skipping", point.id, out_path)
                return out_path
            logger.info("%s: store %s is for other settings; rebuilding", point.id, out_path)
        elif out_path.exists():
            logger.info("%s: removing incomplete %s", point.id, out_path)
            shutil.rmtree(out_path)
        result = build_ensemble(
            point,
            int(n_packs),
            int(seed),
            threads=threads,
            scheduler=scheduler,
            log=logger,
            max_failure_rate=max_failure_rate,
            builder=builder,
        )
        attrs = {**result.attrs(), "threads": int(threads)}
        attrs["max_failure_rate"] = max_failure_rate
        write_ensemble(
            out_path, result.networks, attrs=attrs, scalars=result.scalars(), overwrite=True
        )
        logger.info("%s: wrote %s", point.id, out_path)
    return out_path
