"""Response experiments per pack (one Dask task = one pack) and the ensemble-level analysis.

Per-pack computation
--------------------
:func:`pack_responses` takes one network and the beads to force. It factorises the network once
(:class:`~isostatic.forces.ForceSolver`), builds one unit downward load per forcing (a point force,
or with ``cluster=True`` the same net force spread by :func:`~isostatic.cluster.cluster_force` over
the fewest nearby beads that make it balanceable), solves all loads as one stack, turns the forces
into response vectors G (:func:`~isostatic.response.response_vectors`) and bins G along the line
``depth`` below each forcing bead (:func:`~isostatic.response.depth_profile`, x relative to the
forcing bead, wrapped across the periodic x axis, common bins for the whole sweep point). A stack
that fails is re-solved load by load so that only the failing realisations are lost; every failure
is kept with its status and reason, never as a profile.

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

Response stores (``schema = "isostatic.responses"``), one per sweep point and experiment
---------------------------------------------------------------------------------------------
R successful realisations, F failed ones, ``nbins`` bins. Lengths in mean bead diameters; G per
unit applied force (dimensionless line density per unit length along x).

======================  ==============  =======  ===================================================
array                   shape           dtype    meaning
======================  ==============  =======  ===================================================
``profiles``            (R, nbins, 2)   float64  G_x, G_y line density at depth (negative G_y: a
                                                 compressive response to a downward force)
``bin_centres``         (nbins,)        float64  x relative to the forcing bead
``bin_edges``           (nbins+1,)      float64
``pack_index``          (R,)            int64    builder's pack index (``scalars/pack_index``)
``forcing_bead``        (R,)            int64    pack-local index of the forced bead
``forcing_position``    (R, 2)          float64  its centre
``residual``            (R,)            float64  relative force-balance residual |Mf - F| / |F|
``max_abs_force``       (R,)            float64  max |f|
``backward_error``      (R,)            float64  |Mf - F| / (|M|_2 |f| + |F|)
``condition_estimate``  (R,)            float64  condition estimate of the pack's M (per pack)
``cluster_beads``       (R,)            int64    beads the load was spread over (1: point force)
``integral``            (R, 2)          float64  sum of the profile times the bin width
``method``, ``status``  (R,)            str      solver method; "ok"
``failures/*``          (F,)            various  ``pack_index``, ``forcing_bead``, ``status``,
                                                 ``reason`` of the failed realisations
======================  ==============  =======  ===================================================

Root attributes: ``family``, ``experiment``, ``point_id``, ``parameters``, ``config_seed``,
``depth``, ``bin_width`` (actual), ``requested_bin_width``, ``strip_height``, ``forcing_rule``,
``n_packs``, ``n_attempted``, ``n_failed``, ``failure_rate``, ``max_failure_rate``, ``units``,
``skipped`` (a reason when no pack of the point can hold the experiment, else ""),
``mean_coordination`` (Z = 2n/N of the prepared networks, all beads and contacts, mean over packs)
and ``mean_contacts``, plus the generic ``schema``, ``created``, ``package_version``.

Isotropic experiments (:func:`run_isotropic_job`, :data:`ISOTROPIC_EXPERIMENTS`): ``floor`` (floor
cut, free top), ``ceiling`` (floor cut + hard ceiling) and ``hyperstatic_ceiling`` (floor cut +
contacts between all nearest-neighbour pairs, factor :data:`HYPERSTATIC_FACTOR`, + hard ceiling;
forced at the same beads as ``ceiling``; min-norm forces).
"""

from __future__ import annotations

import contextlib
import dataclasses
import logging
import math
import os
import time
import warnings
from collections.abc import Callable, Iterator, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from .cluster import cluster_force
from .config import SweepPoint, point_by_id, validate_config
from .errors import IsostaticError
from .forces import ForceSolver
from .joblog import job_logger
from .jsonfile import write_json_atomic
from .network import ContactNetwork
from .response import depth_profile, response_vectors
from .seeding import derive_rng
from .store import read_arrays, read_ensemble, read_scalars, write_arrays

__all__ = [
    "CENTRAL_WINDOW",
    "HYPERSTATIC_FACTOR",
    "ISOTROPIC_EXPERIMENTS",
    "ISOTROPIC_PREPARE",
    "LATTICE_ANGLE_WINDOW",
    "PAPER_VALUES",
    "RESPONSE_SCHEMA",
    "TABLE_COLUMNS",
    "PackResponses",
    "ResponseFailureError",
    "ResponseSettings",
    "angle_table_job",
    "angle_table_row",
    "choose_forcings",
    "common_x_range",
    "contact_angle_summary",
    "forcing_candidates",
    "hard_top_job",
    "light_cone_fit",
    "light_cone_job",
    "map_packs",
    "noise_curve",
    "noise_function_job",
    "noise_inputs",
    "pack_responses",
    "packing_fraction_summary",
    "point_type",
    "read_responses",
    "response_store_path",
    "run_isotropic_job",
    "run_response_job",
    "write_angle_table",
    "write_responses",
]

RESPONSE_SCHEMA = "isostatic.responses"
DOWN = (0.0, -1.0)


class ResponseFailureError(IsostaticError):
    """Too many realisations of a sweep point failed; nothing was written."""


# ------------------------------------------------------------------------------ settings
@dataclasses.dataclass(frozen=True)
class ResponseSettings:
    """How the realisations of one pack are made and measured.

    Attributes
    ----------
    depth : float
        Depth of the response line below the forcing bead (mean diameters, > 0).
    bin_width, strip_height : float
        Profile bins (see :func:`~isostatic.response.depth_profile`), mean diameters.
    forcings : int
        Realisations per pack (distinct forcing beads; fewer when fewer candidates exist).
    rule : {"surface", "interior"}
        Forcing-bead rule (module docstring).
    surface_band : float
        ``"surface"``: largest depth of a forcing bead below the local top (mean diameters).
    floor_margin : float
        Forcing beads are at least ``depth + floor_margin`` above the floor.
    cluster : bool or "auto"
        Spread each load with :func:`~isostatic.cluster.cluster_force` (isotropic packs);
        ``"auto"`` (default): only on packs whose M^T has a null space (floppy modes found by
        the solver's rank analysis, e.g. some horizontal-bond kagome lattices), where a point
        force is almost never balanceable. The cluster size is stored per realisation.
    cluster_max_beads : int or None
        Largest cluster tried (None: cluster_force's default, floppy modes + 2).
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

    def __post_init__(self) -> None:
        for name in ("depth", "bin_width", "strip_height"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"{name} must be a finite positive number; got {v!r}")
        for name in ("surface_band", "floor_margin"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0):
                raise ValueError(f"{name} must be a finite number >= 0; got {v!r}")
        if (
            isinstance(self.forcings, bool)
            or not isinstance(self.forcings, int)
            or self.forcings < 1
        ):
            raise ValueError(f"forcings must be an integer >= 1; got {self.forcings!r}")
        if self.cluster not in (True, False, "auto"):
            raise ValueError(f"cluster must be True, False or 'auto'; got {self.cluster!r}")
        if self.rule not in ("surface", "interior"):
            raise ValueError(f"rule must be 'surface' or 'interior'; got {self.rule!r}")
        m = self.cluster_max_beads
        if m is not None and (isinstance(m, bool) or not isinstance(m, int) or m < 1):
            raise ValueError(f"cluster_max_beads must be None or an integer >= 1; got {m!r}")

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
    return np.flatnonzero(keep)


def choose_forcings(candidates: np.ndarray, n: int, rng: np.random.Generator) -> np.ndarray:
    """``min(n, m)`` distinct beads drawn from ``candidates`` (draw order), shape (k,)."""
    candidates = np.asarray(candidates, dtype=np.int64)
    if candidates.size == 0:
        return candidates
    return rng.choice(candidates, size=min(int(n), candidates.size), replace=False)


def common_x_range(networks: Sequence[ContactNetwork], bin_width: float) -> tuple[float, float]:
    """Symmetric bin span shared by all packs of a point, with a bin centred on x = 0.

    ``(-(m + 1/2) h, (m + 1/2) h)`` with the largest m that fits in half the narrowest periodic
    width (or, for non-periodic packs, half their narrowest x extent).
    """
    halves = []
    for net in networks:
        if net.periodic[0]:
            halves.append(0.5 * net.box[0])
        else:
            halves.append(0.5 * float(np.ptp(net.positions[:, 0])) + 1.0)
    if not halves:
        raise ValueError("networks must hold at least one network")
    m = max(0, math.floor(min(halves) / bin_width - 0.5))
    return (-(m + 0.5) * bin_width, (m + 0.5) * bin_width)


# ------------------------------------------------------------------------------ one pack
@dataclasses.dataclass(frozen=True, eq=False)
class PackResponses:
    """All realisations of one pack.

    Attributes
    ----------
    pack_index : int
    forcing_bead : ndarray (k,) int64
    forcing_position : ndarray (k, 2)
    status, reason, method : tuple of str, length k
        ``status`` is "ok" or the failure kind.
    profiles : ndarray (k, nbins, 2)
        NaN rows for failed realisations.
    bin_edges : ndarray (nbins + 1,)
    residual, max_abs_force, backward_error, condition_estimate : ndarray (k,)
    cluster_beads : ndarray (k,) int64
    integral : ndarray (k, 2)
    bin_width : float
        Actual bin width.
    seconds : float
    """

    pack_index: int
    forcing_bead: np.ndarray
    forcing_position: np.ndarray
    status: tuple[str, ...]
    reason: tuple[str, ...]
    method: tuple[str, ...]
    profiles: np.ndarray
    bin_edges: np.ndarray
    residual: np.ndarray
    max_abs_force: np.ndarray
    backward_error: np.ndarray
    condition_estimate: np.ndarray
    cluster_beads: np.ndarray
    integral: np.ndarray
    bin_width: float
    seconds: float

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.status], dtype=bool)


def _reason(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


def pack_responses(
    network: ContactNetwork,
    beads: Sequence[int],
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int = 0,
    *,
    pack_status: str | None = None,
) -> PackResponses:
    """Responses of one pack to a unit downward force at each of ``beads``.

    Parameters
    ----------
    network : ContactNetwork
    beads : sequence of int, length k
        Forced beads (free).
    settings : ResponseSettings
    x_range : (xmin, xmax)
        Bin span relative to the forcing bead (:func:`common_x_range`), mean diameters.
    pack_index : int
    pack_status : str, optional
        When given, every realisation fails with this status (e.g. ``"no_candidate"``).

    Returns
    -------
    PackResponses
        One entry per bead, in the order given; never raises for a numerical failure.
    """
    start = time.perf_counter()
    beads = np.asarray(beads, dtype=np.int64).reshape(-1)
    k = beads.size
    lo, hi = float(x_range[0]), float(x_range[1])
    nbins = max(1, round((hi - lo) / settings.bin_width))
    edges = np.linspace(lo, hi, nbins + 1)
    status = ["ok"] * k
    reason = [""] * k
    method = [""] * k
    profiles = np.full((k, nbins, 2), np.nan)
    residual = np.full(k, np.nan)
    fmax = np.full(k, np.nan)
    backward = np.full(k, np.nan)
    condition = np.full(k, np.nan)
    n_cluster = np.zeros(k, dtype=np.int64)
    integral = np.full((k, 2), np.nan)
    positions = network.positions[beads] if k else np.zeros((0, 2))

    def finish() -> PackResponses:
        return PackResponses(
            int(pack_index), beads, np.array(positions, dtype=np.float64), tuple(status),
            tuple(reason), tuple(method), profiles, edges, residual, fmax, backward, condition,
            n_cluster, integral,
            float((hi - lo) / nbins), time.perf_counter() - start,
        )  # fmt: skip

    def fail_all(kind: str, why: str) -> PackResponses:
        for i in range(k):
            status[i], reason[i] = kind, why
        return finish()

    if pack_status is not None:
        return fail_all(pack_status, pack_status)
    if k == 0:
        return finish()
    try:
        solver = ForceSolver(network)
    except Exception as exc:  # a factorisation failure loses this pack's realisations
        return fail_all("factorisation_failed", _reason(exc))

    loads = np.zeros((k, network.n_beads, 2))
    floppy = solver.floppy_modes
    has_floppy = floppy is not None and floppy.shape[1] > 0
    use_cluster = settings.cluster is True or (settings.cluster == "auto" and has_floppy)
    for i, b in enumerate(beads):
        if network.fixed[b]:
            status[i], reason[i] = "fixed_bead", f"bead {int(b)} is fixed"
            continue
        if use_cluster:
            try:
                cf = cluster_force(
                    network, int(b), DOWN, solver=solver, max_beads=settings.cluster_max_beads
                )
            except Exception as exc:
                status[i], reason[i] = "unreachable", _reason(exc)
                continue
            loads[i] = cf.applied
            n_cluster[i] = cf.n_beads
        else:
            loads[i, b] = DOWN
            n_cluster[i] = 1
    todo = [i for i in range(k) if status[i] == "ok"]
    forces: dict[int, np.ndarray] = {}
    try:
        if todo:
            sol = solver.solve(loads[todo])
            for j, i in enumerate(todo):
                forces[i] = sol.forces[j]
                residual[i], fmax[i], method[i] = sol.residual[j], sol.max_abs_force[j], sol.method
                backward[i], condition[i] = sol.backward_error[j], sol.condition_estimate
    except Exception:  # isolate the failing loads
        for i in todo:
            try:
                sol = solver.solve(loads[i])
            except Exception as exc:
                status[i], reason[i] = "solve_failed", _reason(exc)
                continue
            forces[i] = sol.forces
            residual[i], fmax[i], method[i] = sol.residual, sol.max_abs_force, sol.method
            backward[i], condition[i] = sol.backward_error, sol.condition_estimate
    done = sorted(forces)
    if done:
        f = np.stack([forces[i] for i in done])
        net = np.tile(np.asarray(DOWN), (len(done), 1))
        G, loc = response_vectors(network, f, net)
        for j, i in enumerate(done):
            try:
                prof = depth_profile(
                    network, G[j], loc, network.positions[beads[i]], settings.depth,
                    bin_width=settings.bin_width, strip_height=settings.strip_height,
                    x_range=(lo, hi),
                )  # fmt: skip
            except Exception as exc:
                status[i], reason[i] = "profile_failed", _reason(exc)
                continue
            profiles[i] = prof.profile
            integral[i] = prof.integral
    return finish()


def _pack_task(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    identity: tuple,
    prepare: Callable[[ContactNetwork], ContactNetwork] | None,
) -> PackResponses:
    """One Dask task: optional boundary preparation, forcing choice, all responses of a pack."""
    if prepare is not None:
        try:
            network = prepare(network)
        except Exception as exc:
            return pack_responses(
                network, np.zeros(1, np.int64), settings, x_range, pack_index,
                pack_status=f"boundary_failed: {_reason(exc)}",
            )  # fmt: skip
    rng = derive_rng(seed, "response", *identity, int(pack_index))
    beads = choose_forcings(forcing_candidates(network, settings), settings.forcings, rng)
    if beads.size == 0:
        return pack_responses(
            network, np.zeros(1, np.int64), settings, x_range, pack_index,
            pack_status="no_candidate",
        )  # fmt: skip
    return pack_responses(network, beads, settings, x_range, pack_index)


def _network_summary(network: ContactNetwork) -> dict[str, float]:
    """Size and coordination of a prepared network: N, n, Z = 2 n / N, free beads."""
    n_beads = int(network.n_beads)
    n_contacts = int(network.n_contacts)
    return {
        "n_beads": n_beads,
        "n_contacts": n_contacts,
        "coordination": 2.0 * n_contacts / n_beads if n_beads else math.nan,
        "n_free": int((~network.fixed).sum()),
    }


def _multi_pack_task(
    network: ContactNetwork,
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int,
    seed: int,
    experiments: Sequence[tuple[tuple, Callable[[ContactNetwork], ContactNetwork] | None]],
) -> list[tuple[PackResponses, dict[str, float] | None]]:
    """One Dask task: every experiment ``(identity, prepare)`` of one pack, in order.

    Returns one ``(PackResponses, summary)`` per experiment; ``summary`` (size and coordination
    of the prepared network, :func:`_network_summary`) is None when the preparation failed.
    """
    out = []
    for identity, prepare in experiments:
        try:
            prepared = prepare(network) if prepare is not None else network
        except Exception as exc:  # recorded like _pack_task records it
            failed = pack_responses(
                network, np.zeros(1, np.int64), settings, x_range, pack_index,
                pack_status=f"boundary_failed: {_reason(exc)}",
            )  # fmt: skip
            out.append((failed, None))
            continue
        result = _pack_task(prepared, settings, x_range, pack_index, seed, identity, None)
        out.append((result, _network_summary(prepared)))
    return out


# ------------------------------------------------------------------------------ Dask mapping
def map_packs(
    func: Callable[..., Any],
    arguments: Sequence[tuple],
    *,
    threads: int = 1,
    scheduler: str | None = None,
    logger: logging.Logger | None = None,
    label: str = "pack",
) -> list[Any]:
    """``[func(*a) for a in arguments]``, one Dask task per item, results in input order.

    ``threads == 1`` without a scheduler runs serially in this process; otherwise a
    ``LocalCluster(n_workers=threads, threads_per_worker=1)`` (processes) is started, or the tasks
    go to ``scheduler``. Tasks are submitted with ``pure=False``. One progress line per finished
    task goes to ``logger``.
    """
    n = len(arguments)
    threads = max(1, min(int(threads), max(n, 1)))
    log = logger or logging.getLogger("isostatic.experiments")
    out: list[Any] = [None] * n
    if scheduler is None and threads == 1:
        for i, args in enumerate(arguments):
            out[i] = func(*args)
            log.info("%s %d done (%d/%d)", label, i, i + 1, n)
        return out
    from distributed import as_completed

    from .parallel import dask_client

    with dask_client(threads, scheduler) as client:
        futures = {client.submit(func, *args, pure=False): i for i, args in enumerate(arguments)}
        for done, future in enumerate(as_completed(futures), start=1):
            i = futures[future]
            out[i] = future.result()  # func records numerical failures itself
            future.release()
            log.info("%s %d done (%d/%d)", label, i, done, n)
    return out


# ------------------------------------------------------------------------------ stores
def write_responses(
    path: str | os.PathLike,
    results: Sequence[PackResponses],
    attrs: Mapping[str, Any],
) -> Path:
    """Write the realisations of a sweep point (module docstring schema), atomically."""
    if not results:
        raise ValueError("results must hold at least one PackResponses")
    edges = results[0].bin_edges
    ok_rows = [(r, i) for r in results for i in range(len(r.status)) if r.status[i] == "ok"]
    bad_rows = [(r, i) for r in results for i in range(len(r.status)) if r.status[i] != "ok"]
    nbins = edges.size - 1

    def col(rows, getter, dtype, shape=()):
        if not rows:
            return np.zeros((0, *shape), dtype=dtype)
        return np.array([getter(r, i) for r, i in rows], dtype=dtype)

    arrays = {
        "profiles": col(ok_rows, lambda r, i: r.profiles[i], np.float64, (nbins, 2)),
        "bin_centres": 0.5 * (edges[:-1] + edges[1:]),
        "bin_edges": edges,
        "pack_index": col(ok_rows, lambda r, i: r.pack_index, np.int64),
        "forcing_bead": col(ok_rows, lambda r, i: r.forcing_bead[i], np.int64),
        "forcing_position": col(ok_rows, lambda r, i: r.forcing_position[i], np.float64, (2,)),
        "residual": col(ok_rows, lambda r, i: r.residual[i], np.float64),
        "max_abs_force": col(ok_rows, lambda r, i: r.max_abs_force[i], np.float64),
        "backward_error": col(ok_rows, lambda r, i: r.backward_error[i], np.float64),
        "condition_estimate": col(ok_rows, lambda r, i: r.condition_estimate[i], np.float64),
        "cluster_beads": col(ok_rows, lambda r, i: r.cluster_beads[i], np.int64),
        "integral": col(ok_rows, lambda r, i: r.integral[i], np.float64, (2,)),
        "method": np.array([r.method[i] for r, i in ok_rows] or [""], dtype=str)[: len(ok_rows)],
        "status": np.array(["ok"] * len(ok_rows) or [""], dtype=str)[: len(ok_rows)],
        "failures/pack_index": col(bad_rows, lambda r, i: r.pack_index, np.int64),
        "failures/forcing_bead": col(bad_rows, lambda r, i: r.forcing_bead[i], np.int64),
        "failures/status": np.array([r.status[i] for r, i in bad_rows] or [""], dtype=str)[
            : len(bad_rows)
        ],
        "failures/reason": np.array([r.reason[i] for r, i in bad_rows] or [""], dtype=str)[
            : len(bad_rows)
        ],
    }
    n_att = len(ok_rows) + len(bad_rows)
    meta = {
        **dict(attrs),
        "bin_width": float(results[0].bin_width),
        "n_packs": len(results),
        "n_attempted": n_att,
        "n_realisations": len(ok_rows),
        "n_failed": len(bad_rows),
        "failure_rate": len(bad_rows) / n_att if n_att else 0.0,
        "units": {"length": "mean bead diameter", "G": "per unit applied force"},
    }
    return write_arrays(path, arrays, meta, overwrite=True, schema=RESPONSE_SCHEMA)


@contextlib.contextmanager
def _quiet_snakemake_marker() -> Iterator[None]:
    """Snakemake leaves ``.snakemake_timestamp`` in directory outputs; zarr warns about it."""
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
        yield


def read_responses(path: str | os.PathLike) -> tuple[dict[str, Any], dict[str, Any]]:
    """``(arrays, attrs)`` of a response store; string arrays as numpy ``str_``."""
    with _quiet_snakemake_marker():
        arrays, attrs = read_arrays(path)
    if attrs.get("schema") != RESPONSE_SCHEMA:
        raise ValueError(f"{str(path)!r} has schema {attrs.get('schema')!r}, not a response store")
    return arrays, attrs


# ------------------------------------------------------------------------------ jobs
def _run_experiment(
    point: SweepPoint,
    config: Mapping[str, Any],
    networks: list[ContactNetwork],
    pack_index: np.ndarray,
    settings: ResponseSettings,
    out_path: str | os.PathLike,
    experiment: str,
    identity: tuple,
    prepare: Callable | None,
    threads: int,
    logger: logging.Logger,
    *,
    allow_skip: bool = False,
) -> Path:
    """One experiment of a sweep point (:func:`_run_experiments` with one entry)."""
    return _run_experiments(
        point, config, networks, pack_index, settings,
        [(experiment, identity, prepare, out_path)], threads, logger, allow_skip=allow_skip,
    )[0]  # fmt: skip


def _run_experiments(
    point: SweepPoint,
    config: Mapping[str, Any],
    networks: list[ContactNetwork],
    pack_index: np.ndarray,
    settings: ResponseSettings,
    experiments: Sequence[tuple[str, tuple, Callable | None, str | os.PathLike]],
    threads: int,
    logger: logging.Logger,
    *,
    allow_skip: bool = False,
) -> list[Path]:
    """Several experiments ``(name, identity, prepare, out_path)`` of a sweep point.

    One Dask task per pack runs every experiment of that pack (:func:`_multi_pack_task`); each
    experiment is then checked against ``ensemble.max_failure_rate`` and written to its store.
    No store is written unless every experiment passes the check.
    """
    seed = int(config["seed"])
    max_rate = float(config["ensemble"]["max_failure_rate"])
    if not networks:
        raise ResponseFailureError(f"{point.id}: the ensemble store holds no pack")
    names = [e[0] for e in experiments]
    # Boundaries cut rows of M, never the box: the bins follow from the packs as built.
    x_range = common_x_range(networks, settings.bin_width)
    logger.info(
        "%s %s: %d packs x %d forcings, depth %g, bins %g over %s, on %s",
        point.id, names, len(networks), settings.forcings, settings.depth,
        settings.bin_width, x_range,
        config["dask"]["scheduler"] or (f"{threads} worker(s)"),
    )  # fmt: skip
    specs = tuple((identity, prepare) for _, identity, prepare, _ in experiments)
    args = [
        (net, settings, x_range, int(p), seed, specs)
        for net, p in zip(networks, pack_index, strict=True)
    ]
    per_pack = map_packs(
        _multi_pack_task, args, threads=threads, scheduler=config["dask"]["scheduler"],
        logger=logger, label=f"{point.id} {names} pack",
    )  # fmt: skip
    pending = []
    for k, (experiment, _, _, out_path) in enumerate(experiments):
        results = [pack[k][0] for pack in per_pack]
        summaries = [pack[k][1] for pack in per_pack if pack[k][1] is not None]
        n_att = sum(len(r.status) for r in results)
        n_bad = sum(int((~r.ok).sum()) for r in results)
        rate = n_bad / n_att if n_att else 0.0
        kinds = sorted({s for r in results for s in r.status if s != "ok"})
        logger.info(
            "%s [%s]: %d realisations ok, %d failed (rate %.3f) %s",
            point.id, experiment, n_att - n_bad, n_bad, rate, kinds,
        )  # fmt: skip
        skipped = ""
        if (
            allow_skip
            and n_bad == n_att
            and all(s == "no_candidate" for r in results for s in r.status)
        ):
            skipped = (
                f"no bead lies depth + {settings.floor_margin} = "
                f"{settings.depth + settings.floor_margin} above the floor in any pack (too small)"
            )
            logger.warning("%s [%s]: skipped: %s", point.id, experiment, skipped)
        elif rate > max_rate:
            reasons = sorted({r.reason[i] for r in results for i in range(len(r.status))
                              if r.status[i] != "ok"})  # fmt: skip
            message = (
                f"{point.id} [{experiment}]: {n_bad} of {n_att} realisations failed (rate "
                f"{rate:.3f} > ensemble.max_failure_rate {max_rate}); reasons: {reasons[:5]}"
            )
            logger.error(message)
            raise ResponseFailureError(message)
        z = np.array([m["coordination"] for m in summaries], dtype=np.float64)
        attrs = {
            "family": point.family,
            "experiment": experiment,
            "point_id": point.id,
            "parameters": dict(point.parameters),
            "config_seed": seed,
            "depth": settings.depth,
            "requested_bin_width": settings.bin_width,
            "strip_height": settings.strip_height,
            "forcings_per_pack": settings.forcings,
            "forcing_rule": settings.describe(),
            "max_failure_rate": max_rate,
            "skipped": skipped,
            # Z = 2 n / N of the prepared networks (all beads and contacts), mean over packs.
            # (None when no pack could be prepared).
            "mean_coordination": float(z.mean()) if z.size else None,
            "mean_contacts": float(np.mean([m["n_contacts"] for m in summaries]))
            if summaries
            else None,
        }
        pending.append((out_path, results, attrs))
    paths = []
    for out_path, results, attrs in pending:
        path = write_responses(out_path, results, attrs)
        logger.info("%s [%s]: wrote %s", point.id, attrs["experiment"], path)
        paths.append(path)
    return paths


def _load(ensemble_path) -> tuple[list[ContactNetwork], np.ndarray]:
    with _quiet_snakemake_marker():
        networks = read_ensemble(ensemble_path)
        scalars = read_scalars(ensemble_path)
    idx = scalars.get("pack_index", np.arange(len(networks)))
    return networks, np.asarray(idx, dtype=np.int64)


def run_response_job(
    point: SweepPoint | str,
    config: Mapping[str, Any],
    ensemble_path: str | os.PathLike,
    out_path: str | os.PathLike,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
) -> Path:
    """Body of the Snakemake rule ``respond`` (sequential and lattice points).

    Point forces near the top of every pack of ``ensemble_path``; one response store at
    ``out_path``. Raises :class:`ResponseFailureError` above ``ensemble.max_failure_rate``.
    """
    config = validate_config(config)
    if isinstance(point, str):
        point = point_by_id(config, point)
    if point.family not in ("sequential", "lattice"):
        raise ValueError(f"point must be a sequential or lattice point; got {point.id!r}")
    settings = ResponseSettings.from_config(config, point.family)
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path)
        return _run_experiment(
            point, config, networks, idx, settings, out_path, "point", (point.id,), None,
            threads, logger,
        )  # fmt: skip


#: Distance factor of :func:`~isostatic.boundaries.nearest_neighbour_contacts` for the
#: hyperstatic comparison packs: factor 1.4 gives Z ~ 5.7, the paper's Z ~ 5.6-5.7.
HYPERSTATIC_FACTOR = 1.4

#: Isotropic experiments: name -> (store directory under results/responses, forcing identity).
#: The hyperstatic packs are forced at the same beads as the isostatic packs with a ceiling
#: (same identity, same positions and fixed beads, hence the same candidates and draw).
ISOTROPIC_EXPERIMENTS = {
    "floor": ("isotropic_floor", "floor"),
    "ceiling": ("isotropic_ceiling", "ceiling"),
    "hyperstatic_ceiling": ("isotropic_hyperstatic_ceiling", "ceiling"),
}


def _floor_only(network: ContactNetwork) -> ContactNetwork:
    from .boundaries import floor_cut

    return floor_cut(network, height=0.0)


def _floor_and_ceiling(network: ContactNetwork) -> ContactNetwork:
    from .boundaries import floor_cut, hard_ceiling

    return hard_ceiling(floor_cut(network, height=0.0))


def _hyperstatic_floor_and_ceiling(network: ContactNetwork) -> ContactNetwork:
    from .boundaries import floor_cut, hard_ceiling, nearest_neighbour_contacts

    cut = floor_cut(network, height=0.0)
    return hard_ceiling(nearest_neighbour_contacts(cut, factor=HYPERSTATIC_FACTOR))


#: The boundary preparation of each isotropic experiment (public for the spectra and tests).
ISOTROPIC_PREPARE: dict[str, Callable[[ContactNetwork], ContactNetwork]] = {
    "floor": _floor_only,
    "ceiling": _floor_and_ceiling,
    "hyperstatic_ceiling": _hyperstatic_floor_and_ceiling,
}


def run_isotropic_job(
    point: SweepPoint | str,
    config: Mapping[str, Any],
    ensemble_path: str | os.PathLike,
    floor_path: str | os.PathLike,
    ceiling_path: str | os.PathLike,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    hyperstatic_path: str | os.PathLike | None = None,
) -> tuple[Path, ...]:
    """Body of ``respond_isotropic``: floor with a free top, floor with a hard ceiling, and
    (with ``hyperstatic_path``) the hyperstatic comparison packs with a hard ceiling.

    Each load is a unit downward net force made reachable with
    :func:`~isostatic.cluster.cluster_force` (the cluster size is stored). The hyperstatic packs
    are the floor-cut packs with contacts added between all nearest-neighbour pairs
    (:func:`~isostatic.boundaries.nearest_neighbour_contacts`, ``factor =``
    :data:`HYPERSTATIC_FACTOR`) and then the hard ceiling; they are forced at the same beads as
    the isostatic packs with a ceiling and solved for the min-norm forces (paper Sec. V, Fig.
    HardTopResponse). One Dask task per pack runs every experiment of that pack. A point whose
    packs are too small for the depth is written with no realisation and a ``skipped`` reason.

    Returns
    -------
    tuple of Path
        ``(floor, ceiling)`` or ``(floor, ceiling, hyperstatic)``.
    """
    config = validate_config(config)
    if isinstance(point, str):
        point = point_by_id(config, point)
    if point.family != "isotropic":
        raise ValueError(f"point must be an isotropic point; got {point.id!r}")
    settings = ResponseSettings.from_config(config, "isotropic")
    outputs = {"floor": floor_path, "ceiling": ceiling_path}
    if hyperstatic_path is not None:
        outputs["hyperstatic_ceiling"] = hyperstatic_path
    experiments = [
        (name, (point.id, ISOTROPIC_EXPERIMENTS[name][1]), ISOTROPIC_PREPARE[name], out)
        for name, out in outputs.items()
    ]
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path)
        paths = _run_experiments(
            point, config, networks, idx, settings, experiments, threads, logger,
            allow_skip=True,
        )  # fmt: skip
    return tuple(paths)


# ------------------------------------------------------------------------------ analysis
#: Paper values (Table AnglesVsPeakPositions and Sec. VI): point id stem -> (theta, err, phi, err).
PAPER_VALUES: dict[tuple[str, str, float], tuple[float, float, float, float]] = {
    ("sequential", "bidisperse", 1.4): (43.4, 0.6, 40.0, 3.0),
    ("sequential", "bidisperse", 2.0): (41.7, 0.6, 38.0, 4.0),
    ("sequential", "bidisperse", 2.5): (39.4, 1.0, 40.0, 5.0),
    ("sequential", "bidisperse", 3.0): (42.8, 1.1, 40.0, 5.0),
    ("sequential", "bidisperse", 3.5): (45.8, 1.1, 38.0, 4.0),
    ("sequential", "polydisperse", 1.1): (44.0, 0.4, 44.0, 2.0),
    ("sequential", "polydisperse", 2.0): (43.0, 0.4, 40.0, 3.0),
    ("sequential", "polydisperse", 3.0): (42.5, 0.6, 40.0, 5.0),
    ("sequential", "polydisperse", 6.0): (43.5, 0.6, 39.0, 4.0),
    ("lattice", "kagome_horizontal", 0.2): (30.0, 1.4, 30.0, 3.0),
    ("lattice", "kagome_vertical", 0.2): (59.8, 2.9, 60.0, 3.0),
    ("lattice", "diagonal", 0.2): (45.0, math.nan, 45.0, math.nan),
}

#: Light-cone fits: half-width of the excluded central window as a fraction of the depth. The
#: vertical-strut kagome lattice has a central peak from forcings on the struts (paper Sec. VI)
#: besides its light cones at 60 degrees.
CENTRAL_WINDOW = {"kagome_vertical": 0.3}

#: Lattices: folded contact angles kept for <theta> (degrees): the non-horizontal and
#: non-vertical bond families, cut midway between the lattice's peaks.
LATTICE_ANGLE_WINDOW = {
    "diagonal": (0.0, 90.0),
    "kagome_horizontal": (0.0, 60.0),
    "kagome_vertical": (30.0, 90.0),
}


def point_type(point: SweepPoint) -> str:
    """Table "type": bidisperse / polydisperse / the lattice kind / isotropic."""
    p = point.parameters
    if point.family == "sequential":
        return str(p["dispersity"])
    if point.family == "lattice":
        return str(p["kind"])
    return "isotropic"


def contact_angle_summary(
    networks: Sequence[ContactNetwork], point: SweepPoint
) -> tuple[float, float, str]:
    """``(<theta>, standard error over packs, rule)`` in degrees for the angle table.

    Sequential bidisperse: the paper's large-bead downward angle
    (:func:`~isostatic.angles.mean_downward_angle`); sequential polydisperse: the folded angle of
    all bead-bead contacts (:func:`~isostatic.angles.mean_contact_angle`); lattices: the mean
    folded angle of the bonds inside :data:`LATTICE_ANGLE_WINDOW` (pack means, error over packs).
    """
    from .angles import contact_angles, mean_contact_angle, mean_downward_angle

    if point.family == "sequential":
        if point.parameters["dispersity"] == "bidisperse" and point.parameters["alpha"] > 1:
            m = mean_downward_angle(networks, beads="large")
            return m.mean, m.sem, "large-bead downward contacts"
        m = mean_contact_angle(networks)
        return m.mean, m.sem, "all contacts"
    if point.family == "lattice":
        lo, hi = LATTICE_ANGLE_WINDOW[point.parameters["kind"]]
        means = []
        for net in networks:
            keep = ~net.fixed[net.contacts].any(axis=1)
            theta = np.degrees(contact_angles(net)[keep])
            theta = theta[(theta > lo) & (theta < hi)]
            if theta.size:
                means.append(float(theta.mean()))
        if not means:
            return math.nan, math.nan, f"bonds with theta in ({lo:g}, {hi:g}) deg"
        m = np.asarray(means)
        sem = float(m.std(ddof=1) / math.sqrt(m.size)) if m.size > 1 else math.nan
        return float(m.mean()), sem, f"bonds with theta in ({lo:g}, {hi:g}) deg"
    m = mean_contact_angle(networks)
    return m.mean, m.sem, "all contacts"


def packing_fraction_summary(scalars: Mapping[str, np.ndarray]) -> tuple[float, float, str]:
    """Mean and standard error of the ensemble's packing fraction and its scalar name."""
    for name in ("packing_fraction", "phi"):
        if name in scalars:
            v = np.asarray(scalars[name], dtype=np.float64)
            v = v[np.isfinite(v)]
            if v.size:
                sem = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
                return float(v.mean()), sem, name
    return math.nan, math.nan, ""


def light_cone_fit(arrays: Mapping[str, Any], attrs: Mapping[str, Any], seed: int, kind: str = ""):
    """:func:`~isostatic.response.light_cone_angle` of a response store's profiles (G_y).

    The bootstrap generator is ``derive_rng(seed, "light_cone", point id)``. Returns None when
    the store has fewer than 2 realisations.
    """
    from .response import light_cone_angle

    profiles = np.asarray(arrays["profiles"])
    if profiles.shape[0] < 2:
        return None
    return light_cone_angle(
        profiles,
        arrays["bin_centres"],
        float(attrs["depth"]),
        seed=derive_rng(int(seed), "light_cone", str(attrs["point_id"])),
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
    )


def _fmt(mean: float, err: float, digits: int = 1) -> str:
    if not math.isfinite(mean):
        return "-"
    if not math.isfinite(err):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} +- {err:.{digits}f}"


TABLE_COLUMNS = (
    "point", "family", "type", "parameter", "value", "N", "packs", "realisations",
    "theta_mean_deg", "theta_err_deg", "theta_rule", "theta_all_deg", "theta_all_err_deg",
    "phi_deg", "phi_err_deg", "phi_status",
    "packing_fraction", "packing_fraction_err", "paper_theta_deg", "paper_theta_err_deg",
    "paper_phi_deg", "paper_phi_err_deg",
)  # fmt: skip


def angle_table_row(
    point: SweepPoint, ensemble_path: str | os.PathLike, response_path: str | os.PathLike
) -> dict[str, Any]:
    """One row of ``contact_angle_vs_light_cone`` (see :data:`TABLE_COLUMNS`)."""
    networks, _ = _load(ensemble_path)
    with _quiet_snakemake_marker():
        scalars = read_scalars(ensemble_path)
    arrays, attrs = read_responses(response_path)
    theta, theta_err, rule = contact_angle_summary(networks, point)
    from .angles import mean_contact_angle

    # The folded angle of every bead-bead contact, beside the paper's rule, for comparison.
    theta_all = mean_contact_angle(networks)
    kind = point_type(point)
    cone = light_cone_fit(arrays, attrs, attrs["config_seed"], kind)
    pf, pf_err, _ = packing_fraction_summary(scalars)
    p = point.parameters
    value = float(p["alpha"] if point.family == "sequential" else p["beta"])
    paper = PAPER_VALUES.get((point.family, kind, value), (math.nan,) * 4)
    return {
        "point": point.id,
        "family": point.family,
        "type": kind,
        "parameter": "alpha" if point.family == "sequential" else "beta",
        "value": value,
        "N": int(p["n_beads"]),
        "packs": len(networks),
        "realisations": int(np.asarray(arrays["profiles"]).shape[0]),
        "theta_mean_deg": theta,
        "theta_err_deg": theta_err,
        "theta_rule": rule,
        "theta_all_deg": theta_all.mean,
        "theta_all_err_deg": theta_all.sem,
        "phi_deg": cone.phi if cone else math.nan,
        "phi_err_deg": cone.phi_error if cone else math.nan,
        "phi_status": cone.status if cone else "too few realisations",
        "packing_fraction": pf,
        "packing_fraction_err": pf_err,
        "paper_theta_deg": paper[0],
        "paper_theta_err_deg": paper[1],
        "paper_phi_deg": paper[2],
        "paper_phi_err_deg": paper[3],
    }


def write_angle_table(rows: Sequence[Mapping[str, Any]], csv_path, md_path) -> None:
    """The angle table as CSV (all columns, full precision) and Markdown (rounded)."""
    import csv

    for path in (csv_path, md_path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(csv_path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v)
                             for k, v in row.items()})  # fmt: skip
    head = ("family", "type", "alpha / beta", "N", "packs", "realisations", "<theta> (deg)",
            "theta from", "<theta> all contacts", "phi (deg)", "packing fraction", "paper <theta>",
            "paper phi")  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        cells = [
            r["family"], r["type"], f"{r['parameter']} = {r['value']:g}", str(r["N"]),
            str(r["packs"]), str(r["realisations"]),
            _fmt(r["theta_mean_deg"], r["theta_err_deg"]), r["theta_rule"],
            _fmt(r["theta_all_deg"], r["theta_all_err_deg"]),
            _fmt(r["phi_deg"], r["phi_err_deg"]) + ("" if r["phi_status"] == "two_peaks"
                                                    else f" ({r['phi_status']})"),
            _fmt(r["packing_fraction"], r["packing_fraction_err"], 4),
            _fmt(r["paper_theta_deg"], r["paper_theta_err_deg"]),
            _fmt(r["paper_phi_deg"], r["paper_phi_err_deg"], 0),
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    note = (
        "\n\nErrors: <theta> standard error over packs; phi bootstrap over realisations combined "
        "with the bin resolution (isostatic.response.light_cone_angle); packing fraction "
        "standard error over packs (sequential: bulk packing fraction; lattices: none).\n"
    )
    Path(md_path).write_text("\n".join(lines) + note)


def noise_curve(arrays: Mapping[str, Any], seed: int, label: str, n_splits: int = 25, sizes=None):
    """:func:`~isostatic.response.noise_function` of a store's G_y profiles.

    ``sizes`` default: powers of two up to R // 2. Returns None when R < 2.
    """
    from .response import noise_function

    profiles = np.asarray(arrays["profiles"])
    r = profiles.shape[0]
    if r < 2:
        return None
    if sizes is None:
        sizes = [2**k for k in range(int(math.log2(r // 2)) + 1)]
    sizes = [int(s) for s in sizes if 1 <= int(s) <= r // 2]
    return noise_function(
        profiles, sizes, n_splits=n_splits, seed=derive_rng(int(seed), "noise", label)
    )


# ------------------------------------------------------------------------------ analysis jobs
def _mean_profile(profiles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of G_y over realisations (nan error for one realisation)."""
    g = np.asarray(profiles)[:, :, 1]
    if g.shape[0] == 0:
        nb = g.shape[1]
        return np.full(nb, np.nan), np.full(nb, np.nan)
    sem = g.std(axis=0, ddof=1) / math.sqrt(g.shape[0]) if g.shape[0] > 1 else 0 * g[0]
    return g.mean(axis=0), sem


def light_cone_job(point: SweepPoint, response_path, png_path, json_path) -> None:
    """Averaged light-cone profile figure and its fit (JSON) of one sweep point."""
    from .figures import plot_light_cone

    arrays, attrs = read_responses(response_path)
    kind = point_type(point)
    cone = light_cone_fit(arrays, attrs, attrs["config_seed"], kind)
    value = float(point.parameters.get("alpha", point.parameters.get("beta", math.nan)))
    paper = PAPER_VALUES.get((point.family, kind, value), (math.nan,) * 4)
    mean, sem = _mean_profile(arrays["profiles"])
    depth = float(attrs["depth"])
    plot_light_cone(
        arrays["bin_centres"], mean, sem, depth, cone, png_path,
        title=f"{point.id}: response at depth {depth:g} diameters",
        paper_phi=paper[2],
    )  # fmt: skip
    write_json_atomic(
        json_path,
        {
            "point": point.id,
            "depth": depth,
            "bin_width": attrs["bin_width"],
            "n_realisations": int(np.asarray(arrays["profiles"]).shape[0]),
            "n_failed": attrs["n_failed"],
            "central_window": CENTRAL_WINDOW.get(kind, 0.0),
            "fit": None if cone is None else dataclasses.asdict(cone),
            "paper_phi": paper[2],
            "paper_phi_err": paper[3],
        },
        safe=True,
    )


def angle_table_job(
    points: Sequence[SweepPoint], ensemble_paths, response_paths, csv_path, md_path
) -> list[dict[str, Any]]:
    """The contact-angle vs light-cone table of the sequential and lattice points."""
    rows = [
        angle_table_row(p, e, r)
        for p, e, r in zip(points, ensemble_paths, response_paths, strict=True)
    ]
    write_angle_table(rows, csv_path, md_path)
    return rows


def noise_function_job(
    labelled_paths: Sequence[tuple[str, str | os.PathLike]],
    seed: int,
    n_splits: int,
    png_path,
    json_path,
) -> None:
    """Fig. NoiseFunction: c(N_R) of each store's G_y profiles, one curve each."""
    from .figures import plot_noise_function

    curves, record, depth = [], [], None
    for label, path in labelled_paths:
        arrays, attrs = read_responses(path)
        depth = attrs["depth"]
        nf = noise_curve(arrays, seed, label, n_splits=n_splits)
        entry = {
            "label": label,
            "store": str(path),
            "n_realisations_total": int(np.asarray(arrays["profiles"]).shape[0]),
            "skipped": attrs.get("skipped", ""),
        }
        if nf is not None and nf.n_realisations.size:
            curves.append((label, nf))
            entry.update(N_R=nf.n_realisations.tolist(), c_mean=nf.mean.tolist(),
                         c_std=nf.std.tolist())  # fmt: skip
            if nf.n_realisations.size >= 2:
                ok = np.isfinite(nf.mean) & (nf.mean > 0)
                slope = np.polyfit(np.log(nf.n_realisations[ok]), np.log(nf.mean[ok]), 1)[0]
                entry["log_log_slope"] = float(slope)
        record.append(entry)
    plot_noise_function(
        curves, png_path,
        title=f"Noise function of the response at depth {depth:g} diameters",
    )  # fmt: skip
    write_json_atomic(json_path, {"n_splits": n_splits, "curves": record}, safe=True)


def _profile_entry(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Peak, concentration and cluster size of a response store's averaged -G_y (JSON)."""
    r = int(np.asarray(arrays["profiles"]).shape[0])
    entry: dict[str, Any] = {
        "n_realisations": r,
        "n_failed": attrs.get("n_failed"),
        "skipped": attrs.get("skipped", ""),
        "mean_coordination": attrs.get("mean_coordination"),
    }
    if r:
        mean, _ = _mean_profile(arrays["profiles"])
        x = np.asarray(arrays["bin_centres"])
        depth = float(attrs["depth"])
        k = int(np.argmax(-mean))
        total = float(-mean.sum())
        near = float(-mean[np.abs(x) <= depth].sum())
        entry.update(
            peak_x=float(x[k]),
            peak_value=float(-mean[k]),
            fraction_within_one_depth=near / total if total else math.nan,
            mean_cluster_beads=float(np.mean(arrays["cluster_beads"])),
            max_residual=float(np.max(arrays["residual"])),
        )
    return entry


def hard_top_job(
    point: SweepPoint, ceiling_path, floor_path, png_path, json_path, hyperstatic_path=None
) -> None:
    """Fig. HardTopResponse: averaged profiles with a hard ceiling, and with a free top.

    Left panel: the isostatic packs with a hard ceiling and (``hyperstatic_path``) the
    hyperstatic comparison packs with a hard ceiling, each ``-G_y`` normalised to its own
    maximum (the paper's normalisation); right panel: the free top on its own scale (its average
    does not converge and is far larger). The JSON holds, per experiment, the peak position and
    height (unnormalised), the fraction of the line integral within one depth of the forcing
    point, the mean cluster size, the largest residual and the mean coordination Z = 2n/N.
    """
    from .figures import _pyplot, _save

    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11.0, 4.2))
    record: dict[str, Any] = {"point": point.id}
    depth = math.nan
    left = [("isostatic, hard ceiling", "hard_ceiling", ceiling_path, "C3", "o-")]
    if hyperstatic_path is not None:
        left.append(
            ("hyperstatic, hard ceiling", "hyperstatic_hard_ceiling", hyperstatic_path, "C2", "s--")
        )
    empty = []
    for label, key, path, colour, style in left:
        arrays, attrs = read_responses(path)
        depth = float(attrs["depth"])
        entry = _profile_entry(arrays, attrs)
        record[key] = entry
        r = entry["n_realisations"]
        if not r:
            empty.append(label)
            continue
        mean, sem = _mean_profile(arrays["profiles"])
        peak = entry["peak_value"]
        u = np.asarray(arrays["bin_centres"]) / depth
        z = attrs.get("mean_coordination")
        z_text = f", Z = {z:.2f}" if isinstance(z, (int, float)) else ""
        axes[0].fill_between(u, (-mean - sem) / peak, (-mean + sem) / peak, color=colour,
                             alpha=0.2, lw=0)  # fmt: skip
        axes[0].plot(u, -mean / peak, style, ms=3, color=colour,
                     label=f"{label}{z_text} ({r} realisations)")  # fmt: skip
    if empty:
        axes[0].text(0.5, 0.5, "no realisation:\npack too small for this depth",
                     ha="center", va="center", transform=axes[0].transAxes)  # fmt: skip
    axes[0].set_ylabel(r"$-G_y$ / its maximum (dimensionless)")
    axes[0].set_title("hard ceiling: isostatic vs hyperstatic (each normalised)", fontsize=10)
    arrays, attrs = read_responses(floor_path)
    depth = float(attrs["depth"])
    entry = _profile_entry(arrays, attrs)
    record["free_top"] = entry
    if entry["n_realisations"]:
        mean, sem = _mean_profile(arrays["profiles"])
        u = np.asarray(arrays["bin_centres"]) / depth
        axes[1].fill_between(u, -mean - sem, -mean + sem, color="C0", alpha=0.25, lw=0,
                             label="standard error")  # fmt: skip
        r = entry["n_realisations"]
        label = f"isostatic, free top ({r} realisations)"
        axes[1].plot(u, -mean, "o-", ms=3, color="C0", label=label)
    else:
        axes[1].text(0.5, 0.5, "no realisation:\npack too small for this depth",
                     ha="center", va="center", transform=axes[1].transAxes)  # fmt: skip
    axes[1].set_ylabel(r"$-G_y$ (per unit force per mean diameter)")
    axes[1].set_title("free top (no ceiling)", fontsize=10)
    for ax in axes:
        ax.axhline(0, color="0.6", lw=0.6)
        ax.set_xlabel("x / depth  (offset from the forcing point / depth)")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8)
    fig.suptitle(f"{point.id}: floor-cut packs, response at depth {depth:g} diameters "
                 "(shaded: standard error)", fontsize=10)  # fmt: skip
    fig.tight_layout()
    _save(fig, png_path)
    write_json_atomic(json_path, record, safe=True)


# ------------------------------------------------------------------------------ workflow paths
def response_store_path(point: SweepPoint, experiment: str | None = None) -> str:
    """Workflow path of a sweep point's response store.

    ``results/responses/{family}/{point}.zarr``; for the isotropic experiments
    (``experiment="isotropic_floor"``, ``"isotropic_ceiling"`` or
    ``"isotropic_hyperstatic_ceiling"``) ``results/responses/{experiment}/{point}.zarr``.
    """
    if experiment is None:
        return f"results/responses/{point.id}.zarr"
    return f"results/responses/{experiment}/{point.name}.zarr"


def noise_inputs(points: Sequence[SweepPoint]) -> list[tuple[str, str]]:
    """(label, response store) pairs of Fig. NoiseFunction.

    Every isotropic point's floor store, and the sequential bidisperse points with an isotropic
    alpha (the paper compares packs of the same radius ratio); without such a point, the first
    sequential point.
    """
    iso = [p for p in points if p.family == "isotropic"]
    seq = [p for p in points if p.family == "sequential"]
    pairs = [
        (
            f"isotropic N={p.parameters['n_beads']} (floor, free top)",
            response_store_path(p, "isotropic_floor"),
        )
        for p in iso
    ]
    alphas = {p.parameters["alpha"] for p in iso}
    chosen = [
        p
        for p in seq
        if p.parameters["dispersity"] == "bidisperse" and p.parameters["alpha"] in alphas
    ] or seq[:1]
    pairs += [
        (
            f"sequential {p.parameters['dispersity']} alpha={p.parameters['alpha']:g} "
            f"N={p.parameters['n_beads']}",
            response_store_path(p),
        )
        for p in chosen
    ]
    return pairs
