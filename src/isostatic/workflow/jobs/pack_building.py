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
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.plotting.speed_accuracy import plot_pack_building
from isostatic.seeding import derive_seed_sequence
from isostatic.workflow.figures import save_figure
from isostatic.workflow.jobs.ensemble_size import DEFAULT_DPHI_MIN
from isostatic.workflow.jsonfile import write_json_atomic

__all__ = [
    "PackBuildRecord",
    "SettingSummary",
    "build_settings",
    "pack_building_job",
    "pack_building_study",
    "settings_for_size",
    "summarise_pack_building",
]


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
    default_dphi_min: float = DEFAULT_DPHI_MIN,
) -> list[tuple[str, float | None, float]]:
    """``(scan, force_tol, dphi_min)`` settings: one parameter varied at a time, the other at
    its default; the reference (both defaults) is listed once, as scan ``"reference"``.

    A ``force_tol`` of ``None`` stands for :func:`~isostatic.packs.jammed.jammed`'s default,
    which depends on N (:func:`~isostatic.packs.jammed.default_tolerances`); the study resolves
    it per size (:func:`settings_for_size`).
    """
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


def _build_one(seed: int, n_beads: int, pack: int, scan: str, force_tol: float,
               dphi_min: float, alpha: float) -> PackBuildRecord:  # fmt: skip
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


def pack_building_study(
    seed: int,
    *,
    sizes: Sequence[int] = (64, 128),
    n_packs: int = 8,
    alpha: float = 1.4,
    settings: Sequence[tuple[str, float, float]] | None = None,
    threads: int = 1,
    logger=None,
) -> list[PackBuildRecord]:
    """Build ``n_packs`` jammed packs of each size with every setting (module docstring).

    ``settings`` as from :func:`build_settings` (default: its defaults); a ``force_tol`` of
    ``None`` is ``jammed``'s default at each size.

    ``threads == 1`` runs serially (cleanest timings); otherwise one Dask task per pack on
    :func:`~isostatic.workflow.tasks.dask_client`.
    """
    if isinstance(n_packs, bool) or not isinstance(n_packs, (int, np.integer)) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    settings = build_settings() if settings is None else list(settings)
    # Warm-up (not recorded): the first build of a process loads numba's compiled kernels.
    from isostatic.packs.jammed import jammed

    jammed(32, float(alpha), seed=derive_seed_sequence(int(seed), "pack_building", "warm-up"))
    args = [(int(seed), int(n), p, scan, ft, dm, float(alpha))
            for n in sizes for (scan, ft, dm) in settings_for_size(settings, n, alpha)
            for p in range(n_packs)]  # fmt: skip
    if threads <= 1:
        out = []
        for a in args:
            out.append(_build_one(*a))
            if logger:
                r = out[-1]
                logger.info("N=%d pack %d force_tol=%g dphi_min=%g: %s %.3fs", r.n_beads,
                            r.pack, r.force_tol, r.dphi_min, r.status, r.build_time)  # fmt: skip
        return out
    from isostatic.workflow.tasks import dask_client

    with dask_client(int(threads)) as client:
        futures = [client.submit(_build_one, *a, pure=False) for a in args]
        return [f.result() for f in futures]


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


def pack_building_job(
    seed: int,
    png_path,
    json_path,
    *,
    sizes: Sequence[int] = (64, 128),
    n_packs: int = 8,
    alpha: float = 1.4,
    force_tols: Sequence[float] = (1e-8, 1e-10, 1e-12, 1e-13, 1e-14),
    dphi_mins: Sequence[float] = (1e-4, 1e-6, 1e-8, 1e-10, 1e-12),
    threads: int = 1,
    logger=None,
) -> list[SettingSummary]:
    """Chart 3: build, summarise, plot and write the JSON (records and summaries)."""
    from isostatic.packs.jammed import default_tolerances

    t0 = time.perf_counter()
    settings = build_settings(force_tols, dphi_mins)
    records = pack_building_study(seed, sizes=sizes, n_packs=n_packs, alpha=alpha,
                                  settings=settings, threads=threads, logger=logger)  # fmt: skip
    summaries = summarise_pack_building(records)
    save_figure(plot_pack_building(summaries)[0, 0].figure, png_path, dpi=110)
    write_json_atomic(
        json_path,
        {
            "description": (
                "jammed packs (isostatic.packs.jammed, bidisperse) built with one minimiser "
                "setting varied at a time; same pack seeds for every setting; build_time is "
                "wall time inside the builder (s), cpu_time CPU seconds of the build; phi the "
                "packing fraction of all beads at acceptance; success = status 'isostatic' "
                "(contact count 2 N')"
            ),
            "config_seed": int(seed),
            "alpha": alpha,
            "sizes": list(sizes),
            "n_packs": n_packs,
            "defaults": {
                "force_tol_by_size": {
                    str(n): default_tolerances(int(n), float(alpha))["force_tol"] for n in sizes
                },
                "dphi_min": DEFAULT_DPHI_MIN,
            },
            "total_seconds": time.perf_counter() - t0,
            "summaries": [dataclasses.asdict(s) for s in summaries],
            "records": [dataclasses.asdict(r) for r in records],
        },
        safe=True,
    )
    return summaries
