"""Speed against accuracy of the jammed-pack builder (speed/accuracy study, chart 3).

Chart 3: pack building
----------------------
Jammed packs (:func:`~isostatic.packs.jammed.jammed`) at small N built with one setting of the
minimiser's force tolerance ``force_tol`` or the smallest packing-fraction step ``dphi_min`` varied
at a time (the other at its default), the same pack seeds for every setting (``derive_rng``-style
seed sequence from the config seed, ``"pack_building"``, N and the pack index), so that settings
are compared pack by pack. Per pack: status (``"isostatic"``, ``"gave_up"`` or ``"error"`` with
the reason), build time, minimisations, FIRE steps, phi (packing fraction at acceptance, an
estimate of phi_J), pressure, contact excess. Per setting: the fraction that reaches the isostatic
count, build time, phi mean and spread over packs, and the paired deviation of phi from the
reference setting (both defaults).

:func:`pack_building_study` runs the study serially in memory; the workflow maps
:func:`build_one` over :func:`pack_building_tasks` on Dask instead.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import time
from collections.abc import Sequence

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.seeding import derive_seed_sequence

__all__ = [
    "PackBuildRecord",
    "SettingSummary",
    "build_one",
    "build_settings",
    "default_dphi_min_of_jammed",
    "pack_building_defaults",
    "pack_building_study",
    "pack_building_tasks",
    "settings_for_size",
    "summarise_pack_building",
    "warm_up",
]


def default_dphi_min_of_jammed() -> float:
    """The default ``dphi_min`` of :func:`isostatic.packs.jammed.jammed` (read from its
    signature, so that the default exists once; its ``force_tol`` depends on N:
    :func:`isostatic.packs.jammed.default_tolerances`)."""
    from isostatic.packs.jammed import jammed

    return float(inspect.signature(jammed).parameters["dphi_min"].default)


# ============================================================================ chart 3
@dataclasses.dataclass(frozen=True)
class PackBuildRecord:
    """One jammed pack built with one setting.

    ``status``: ``"isostatic"``, ``"gave_up"`` (builder's own verdict) or ``"error"`` (the
    builder raised; ``reason`` holds the exception). ``build_time``: wall seconds inside the
    builder; ``cpu_time``: CPU seconds of this process around the call (insensitive to other
    processes sharing the cores); phi is the packing fraction of all beads at acceptance (an
    estimate of phi_J); pressure in eps / d^2.
    """

    n_beads: int
    pack: int
    scan: str
    force_tol: float
    dphi_min: float
    status: str
    reason: str
    build_time: float
    cpu_time: float
    minimisations: int
    minimiser_steps: int
    phi: float
    pressure: float
    excess: int
    rattlers: int


@dataclasses.dataclass(frozen=True)
class SettingSummary:
    """Packs of one N and one setting.

    ``success_fraction`` = isostatic packs / packs built; phi statistics over the isostatic
    packs; ``phi_paired_deviation``: median over packs isostatic in both of
    ``|phi - phi(reference setting)|``.
    """

    n_beads: int
    scan: str
    force_tol: float
    dphi_min: float
    n_packs: int
    n_isostatic: int
    success_fraction: float
    build_time_median: float
    build_time_mean: float
    cpu_time_median: float
    minimisations_mean: float
    minimiser_steps_median: float
    phi_mean: float
    phi_std: float
    phi_paired_deviation: float
    statuses: dict


def build_settings(
    force_tols: Sequence[float] = (1e-8, 1e-10, 1e-12, 1e-13, 1e-14),
    dphi_mins: Sequence[float] = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12),
    default_dphi_min: float | None = None,
) -> list[tuple[str, float | None, float]]:
    """``(scan, force_tol, dphi_min)`` settings: one parameter varied at a time, the other at
    its default; the reference (both defaults) is listed once, as scan ``"reference"``.

    A ``force_tol`` of ``None`` stands for :func:`~isostatic.packs.jammed.jammed`'s default,
    which depends on N (:func:`~isostatic.packs.jammed.default_tolerances`); the study resolves
    it per size (:func:`settings_for_size`). ``default_dphi_min`` None is ``jammed``'s own
    default (:func:`default_dphi_min`).
    """
    if default_dphi_min is None:
        default_dphi_min = default_dphi_min_of_jammed()
    out: list[tuple[str, float | None, float]] = [("reference", None, float(default_dphi_min))]
    out += [("force_tol", float(ft), float(default_dphi_min)) for ft in force_tols]
    out += [("dphi_min", None, float(dm)) for dm in dphi_mins if float(dm) != default_dphi_min]
    for _, ft, dm in out:
        if not ((ft is None or (math.isfinite(ft) and ft > 0)) and math.isfinite(dm) and dm > 0):
            raise ValueError(f"force_tol and dphi_min must be positive; got {ft!r}, {dm!r}")
    return out


def settings_for_size(
    settings: Sequence[tuple[str, float | None, float]], n_beads: int, alpha: float
) -> list[tuple[str, float, float]]:
    """``settings`` at N = ``n_beads``: ``None`` replaced by ``jammed``'s default ``force_tol``
    there, and a ``force_tol`` scan row equal to that default dropped (it is the reference)."""
    from isostatic.packs.jammed import default_tolerances

    default = default_tolerances(int(n_beads), float(alpha))["force_tol"]
    out = []
    for scan, ft, dm in settings:
        if scan == "force_tol" and ft == default:
            continue
        out.append((scan, default if ft is None else float(ft), float(dm)))
    return out


def build_one(seed: int, n_beads: int, pack: int, scan: str, force_tol: float,
               dphi_min: float, alpha: float) -> PackBuildRecord:  # fmt: skip
    """Build pack ``pack`` of size ``n_beads`` with one setting (the Dask task of the study).

    The generator is ``derive_seed_sequence(seed, "pack_building", alpha, n_beads, pack)``:
    the same pack for every setting. A numerical failure is recorded with its reason; a bad
    setting (ValueError) propagates.
    """
    from isostatic.packs.jammed import jammed

    ss = derive_seed_sequence(int(seed), "pack_building", float(alpha), int(n_beads), int(pack))
    t0, c0 = time.perf_counter(), time.process_time()
    try:
        net = jammed(int(n_beads), float(alpha), seed=ss, force_tol=force_tol, dphi_min=dphi_min)
    except ValueError:
        raise  # a bad setting is the caller's error, not an outcome
    except (IsostaticError, np.linalg.LinAlgError) as exc:  # recorded with its reason
        wall, cpu = time.perf_counter() - t0, time.process_time() - c0
        return PackBuildRecord(n_beads, pack, scan, force_tol, dphi_min, "error",
                               f"{type(exc).__name__}: {exc}", wall, cpu, 0, 0, math.nan,
                               math.nan, 0, 0)  # fmt: skip
    cpu = time.process_time() - c0
    i = net.info
    return PackBuildRecord(
        int(n_beads), int(pack), scan, force_tol, dphi_min, str(i["status"]), str(i["reason"]),
        float(i["build_time"]), cpu, int(i["minimisations"]), int(i["minimiser_steps"]),
        float(i["phi"]), float(i["pressure"]), int(i["excess"]), int(i["rattlers"]),
    )  # fmt: skip


def pack_building_tasks(
    seed: int,
    sizes: Sequence[int],
    n_packs: int,
    alpha: float,
    settings: Sequence[tuple[str, float | None, float]] | None = None,
) -> list[tuple]:
    """The arguments of :func:`build_one` for every size, setting and pack, in record order.

    ``settings`` as from :func:`build_settings` (default: its defaults); a ``force_tol`` of
    ``None`` is ``jammed``'s default at each size.
    """
    if isinstance(n_packs, bool) or not isinstance(n_packs, (int, np.integer)) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    settings = build_settings() if settings is None else list(settings)
    return [(int(seed), int(n), p, scan, ft, dm, float(alpha))
            for n in sizes for (scan, ft, dm) in settings_for_size(settings, n, alpha)
            for p in range(n_packs)]  # fmt: skip


def warm_up(seed: int, alpha: float) -> None:
    """Build one small pack, not recorded: the first build of a process loads numba's compiled
    kernels, which would otherwise count in the first record's time."""
    from isostatic.packs.jammed import jammed

    jammed(32, float(alpha), seed=derive_seed_sequence(int(seed), "pack_building", "warm-up"))


def pack_building_study(
    seed: int,
    *,
    sizes: Sequence[int] = (64, 128),
    n_packs: int = 8,
    alpha: float = 1.4,
    settings: Sequence[tuple[str, float | None, float]] | None = None,
) -> list[PackBuildRecord]:
    """Build ``n_packs`` jammed packs of each size with every setting (module docstring),
    serially in this process (the cleanest timings), after a :func:`warm_up`."""
    args = pack_building_tasks(seed, sizes, n_packs, alpha, settings)
    warm_up(seed, alpha)
    return [build_one(*a) for a in args]


def summarise_pack_building(records: Sequence[PackBuildRecord]) -> list[SettingSummary]:
    """One :class:`SettingSummary` per (N, setting), in first-seen order."""
    keys: list[tuple] = []
    groups: dict[tuple, list[PackBuildRecord]] = {}
    for r in records:
        k = (r.n_beads, r.scan, r.force_tol, r.dphi_min)
        if k not in groups:
            keys.append(k)
            groups[k] = []
        groups[k].append(r)
    ref_phi = {}
    for (n, scan, _, _), rs in groups.items():
        if scan == "reference":
            ref_phi[n] = {r.pack: r.phi for r in rs if r.status == "isostatic"}
    out = []
    for k in keys:
        rs = groups[k]
        n, scan, ft, dm = k
        iso = [r for r in rs if r.status == "isostatic"]
        times = np.array([r.build_time for r in rs])
        phis = np.array([r.phi for r in iso])
        ref = ref_phi.get(n, {})
        paired = [abs(r.phi - ref[r.pack]) for r in iso if r.pack in ref]
        statuses: dict[str, int] = {}
        for r in rs:
            statuses[r.status] = statuses.get(r.status, 0) + 1
        out.append(
            SettingSummary(
                n_beads=n, scan=scan, force_tol=ft, dphi_min=dm, n_packs=len(rs),
                n_isostatic=len(iso), success_fraction=len(iso) / len(rs),
                build_time_median=float(np.median(times)), build_time_mean=float(times.mean()),
                cpu_time_median=float(np.median([r.cpu_time for r in rs])),
                minimisations_mean=float(np.mean([r.minimisations for r in rs])),
                minimiser_steps_median=float(np.median([r.minimiser_steps for r in rs])),
                phi_mean=float(phis.mean()) if phis.size else math.nan,
                phi_std=float(phis.std(ddof=1)) if phis.size > 1 else math.nan,
                phi_paired_deviation=float(np.median(paired)) if paired else math.nan,
                statuses=statuses,
            )
        )  # fmt: skip
    return out


def pack_building_defaults(sizes: Sequence[int], alpha: float) -> dict:
    """``jammed``'s defaults of the two scanned settings: ``force_tol`` per size, ``dphi_min``."""
    from isostatic.packs.jammed import default_tolerances

    return {
        "force_tol_by_size": {
            str(n): default_tolerances(int(n), float(alpha))["force_tol"] for n in sizes
        },
        "dphi_min": default_dphi_min_of_jammed(),
    }
