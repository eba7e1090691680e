"""Response jobs: every pack of a sweep point forced and solved (one task = one pack), the
realisations checked against the failure rate and written to a response store (arrays and root
attributes: ``docs/store_schema.md``). The per-pack task is
:func:`isostatic.experiments.responses.pack_experiments`; the isotropic preparations (floor, hard
ceiling, hyperstatic packs with a hard ceiling) are
:data:`isostatic.floors.preparations.ISOTROPIC_PREPARE`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from isostatic.errors import IsostaticError
from isostatic.experiments.responses import collect_responses, pack_experiments, response_tasks
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.identity import point_expectation
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_packs, response_attrs, write_responses
from isostatic.workflow.tasks import map_tasks

__all__ = ["ISOTROPIC_EXPERIMENTS", "ResponseFailureError", "run_isotropic_job", "run_response_job"]

#: Isotropic experiments: name -> (store directory under results/responses, forcing identity).
#: The hyperstatic packs are forced at the same beads as the isostatic packs with a ceiling.
ISOTROPIC_EXPERIMENTS = {
    "floor": ("isotropic_floor", "floor"),
    "ceiling": ("isotropic_ceiling", "ceiling"),
    "hyperstatic_ceiling": ("isotropic_hyperstatic_ceiling", "ceiling"),
}


class ResponseFailureError(IsostaticError):
    """Too many realisations of a sweep point failed; nothing was written."""


def _run(
    point: SweepPoint, ensemble_path, settings: ResponseSettings,
    experiments: Sequence[tuple[str, tuple, Callable | None, str | os.PathLike]],
    run: Mapping[str, Any], log_path, *, allow_skip: bool = False,
) -> list[Path]:  # fmt: skip
    """Experiments ``(name, identity, prepare, out_path)`` of a point: one task per pack, each
    experiment checked against ``max_failure_rate``; no store is written unless all pass."""
    seed, max_rate, threads = int(run["seed"]), float(run["max_failure_rate"]), run["threads"]
    scheduler = run["scheduler"]
    names = [e[0] for e in experiments]
    with job_logger(log_path) as logger:
        networks, idx = read_packs(ensemble_path, point_expectation(point, seed))
        if not networks:
            raise ResponseFailureError(f"{point.id}: the ensemble store holds no pack")
        specs = [(identity, prepare) for _, identity, prepare, _ in experiments]
        args = response_tasks(networks, idx, settings, seed, specs)
        where = scheduler or f"{threads} worker(s)"
        logger.info("%s %s: %d packs x %d forcings, depth %g, bins %g over %s, on %s",
                    point.id, names, len(networks), settings.forcings, settings.depth,
                    settings.bin_width, args[0][2], where)  # fmt: skip
        per_pack = map_tasks(pack_experiments, args, threads=threads, scheduler=scheduler,
                             logger=logger, label=f"{point.id} {names} pack")  # fmt: skip
        collected = collect_responses(per_pack, settings, allow_skip=allow_skip)
        pending = []
        for (name, _, _, out_path), got in zip(experiments, collected, strict=True):
            t = got.tally
            logger.info("%s [%s]: %d realisations ok, %d failed (rate %.3f) %s", point.id, name,
                        t.n_attempted - t.n_failed, t.n_failed, t.failure_rate,
                        list(t.failure_kinds))  # fmt: skip
            if t.skipped:
                logger.warning("%s [%s]: skipped: %s", point.id, name, t.skipped)
            elif t.exceeds(max_rate):
                message = (
                    f"{point.id} [{name}]: {t.n_failed} of {t.n_attempted} realisations failed "
                    f"(rate {t.failure_rate:.3f} > ensemble.max_failure_rate {max_rate}); "
                    f"reasons: {list(t.reasons)[:5]}"
                )
                logger.error(message)
                raise ResponseFailureError(message)
            attrs = response_attrs(point, name, settings, seed, max_rate, skipped=t.skipped,
                                   mean_coordination=t.mean_coordination,
                                   mean_contacts=t.mean_contacts)  # fmt: skip
            pending.append((out_path, got.results, attrs))
        paths = []
        for out_path, results, attrs in pending:
            paths.append(write_responses(out_path, results, attrs))
            logger.info("%s [%s]: wrote %s", point.id, attrs["experiment"], paths[-1])
    return paths


def run_response_job(
    point: SweepPoint, ensemble_path: str | os.PathLike, out_path: str | os.PathLike, *,
    settings: ResponseSettings, seed: int, max_failure_rate: float, threads: int = 1,
    log_path: str | os.PathLike | None = None, scheduler: str | None = None,
) -> Path:  # fmt: skip
    """Body of the rule ``respond`` (sequential and lattice points): point forces near the top
    of every pack; one response store at ``out_path``. Raises :class:`ResponseFailureError`
    above ``max_failure_rate``."""
    if point.family not in ("sequential", "lattice"):
        raise ValueError(f"point must be a sequential or lattice point; got {point.id!r}")
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "threads": threads,
           "scheduler": scheduler}  # fmt: skip
    experiments = [("point", (point.id,), None, out_path)]
    return _run(point, ensemble_path, settings, experiments, run, log_path)[0]


def run_isotropic_job(
    point: SweepPoint, ensemble_path: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike], *, settings: ResponseSettings, seed: int,
    max_failure_rate: float, threads: int = 1, log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> tuple[Path, ...]:  # fmt: skip
    """Body of ``respond_isotropic`` (paper Sec. V, Fig. HardTopResponse): ``outputs`` maps
    names of :data:`ISOTROPIC_EXPERIMENTS` to store paths; returns the stores in that order. A
    point whose packs are too small for the depth is written with no realisation and a
    ``skipped`` reason."""
    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    unknown = sorted(set(outputs) - set(ISOTROPIC_EXPERIMENTS))
    if unknown:
        raise ValueError(
            f"unknown isotropic experiments {unknown}; known: {list(ISOTROPIC_EXPERIMENTS)}"
        )
    experiments = [
        (name, (point.id, ISOTROPIC_EXPERIMENTS[name][1]), ISOTROPIC_PREPARE[name], out)
        for name, out in outputs.items()
    ]
    run = {"seed": seed, "max_failure_rate": max_failure_rate, "threads": threads,
           "scheduler": scheduler}  # fmt: skip
    return tuple(_run(point, ensemble_path, settings, experiments, run, log_path,
                      allow_skip=True))  # fmt: skip
