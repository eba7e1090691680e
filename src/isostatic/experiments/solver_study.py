"""Speed against accuracy of the force solvers (speed/accuracy study, chart 1), and the
null-space count of the sparse method against the dense SVD.

For each network every applicable method of :class:`~isostatic.mechanics.solvers.ForceSolver` is
timed
(factorisation and per right-hand side) and its forces compared with a high-accuracy reference:

- networks with ``m + n <= dense_limit``: the dense SVD pseudo-inverse (``method="dense"``);
- larger networks: the ``auto`` solution refined once with a residual accumulated in extended
  precision (``numpy.longdouble``), which removes the rounding of the residual itself.

A method that fails (ForceBalanceError, ConvergenceError, InconsistentLoadError, a singular
factorisation) is recorded with its reason instead of a time and an error.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np

from isostatic.errors import ConvergenceError, IsostaticError
from isostatic.mechanics.cluster_forces import cluster_force
from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork

__all__ = [
    "RankRecord",
    "SolverRecord",
    "compare_rank_methods",
    "compare_solvers",
    "reference_forces",
    "study_networks",
]


@dataclasses.dataclass(frozen=True)
class SolverRecord:
    """One method on one network.

    Times in seconds; ``error`` is ``max_k |f_k - f_ref,k| / |f_ref,k|``; ``residual`` the largest
    relative force-balance residual; ``status`` is "ok" or the failure reason.
    """

    label: str
    n_beads: int
    n_equations: int
    n_contacts: int
    method: str
    tolerance: float | None
    factor_seconds: float
    seconds_per_rhs: float
    error: float
    residual: float
    max_abs_force: float
    condition_estimate: float
    is_auto_choice: bool
    status: str


def _extended_residual(network: ContactNetwork, forces: np.ndarray, rhs: np.ndarray) -> np.ndarray:
    m = contact_matrix(network).tocoo()
    f = forces.astype(np.longdouble)
    out = -rhs.astype(np.longdouble)
    contrib = m.data.astype(np.longdouble)[:, None] * f[m.col]
    np.add.at(out, m.row, contrib)
    return -np.asarray(out, dtype=np.float64)


def reference_forces(
    network: ContactNetwork, rhs: np.ndarray, *, dense_limit: int = 3000
) -> tuple[np.ndarray, str]:
    """High-accuracy forces (n, k) for right-hand sides (m, k), and the name of the reference."""
    m, n = contact_matrix(network).shape
    if m + n <= dense_limit:
        return ForceSolver(network, "dense").min_norm_unchecked(rhs)[0], "dense SVD"
    solver = ForceSolver(network, "auto")
    f = solver.min_norm_unchecked(rhs)[0]
    r = _extended_residual(network, f, rhs)
    f = f + solver.min_norm_unchecked(r)[0]
    return f, f"{solver.method} + extended-precision refinement"


def _balanceable_loads(
    net: ContactNetwork, beads: np.ndarray, auto_solver: ForceSolver
) -> tuple[np.ndarray, str]:
    """Unit downward loads (k, N, 2) at ``beads``; on a floppy network each is spread over a
    cluster, and loads that no cluster balances are dropped (their last reason returned)."""
    loads = np.zeros((beads.size, net.n_beads, 2))
    loads[np.arange(beads.size), beads, 1] = -1.0
    why = ""
    if auto_solver.floppy_modes is not None and auto_solver.floppy_modes.shape[1]:
        # Floppy network (e.g. a floor cut with a free top): point forces are not
        # balanceable, so each load is spread over a cluster (paper Sec. IV.B).
        for k, bead in enumerate(beads):
            loads[k] = 0.0
            try:
                loads[k] = cluster_force(net, int(bead), (0.0, -1.0), solver=auto_solver).applied
            except IsostaticError as exc:
                why = str(exc)
                continue
        loads = loads[np.any(loads != 0.0, axis=(1, 2))]
    return loads, why


def _candidates(
    m: int, n: int, dense_limit: int, iterative_tolerances
) -> list[tuple[str, float | None]]:
    """The (method, tolerance) pairs that apply to an m x n contact matrix."""
    candidates: list[tuple[str, float | None]] = [("auto", None)]
    candidates += [(meth, None) for meth in ("lu", "normal", "deflated")]
    if m + n <= dense_limit:
        candidates.append(("dense", None))
    candidates += [(meth, tol) for meth in ("lsqr", "lsmr") for tol in iterative_tolerances]
    # lu needs a square M, normal equations at most as many rows as columns.
    return [
        (meth, tol)
        for meth, tol in candidates
        if not (meth == "lu" and m != n) and not (meth == "normal" and m > n)
    ]


def _time_method(
    label: str,
    net: ContactNetwork,
    rhs: np.ndarray,
    ref: np.ndarray,
    method: str,
    tol: float | None,
    auto_method: str,
    repeats: int,
) -> SolverRecord:
    """Time one method (median over ``repeats``) and compare its forces with ``ref``."""
    m, n = contact_matrix(net).shape
    options = {"iterative_tol": tol} if tol is not None else {}
    iterative = method in ("lsqr", "lsmr")
    # Iterative solves cost ~1e3 times a direct one: fewer loads, one repeat.
    loads_used = rhs[:, : min(2, rhs.shape[1])] if iterative else rhs
    try:
        factor_times, solve_times = [], []
        for _ in range(1 if iterative else repeats):
            t0 = time.perf_counter()
            solver = ForceSolver(net, method, residual_tol=1e300, **options)
            t1 = time.perf_counter()
            sol = solver.solve_rhs(loads_used)
            t2 = time.perf_counter()
            factor_times.append(t1 - t0)
            solve_times.append((t2 - t1) / loads_used.shape[1])
        ref_used = ref[:, : loads_used.shape[1]]
        err = np.linalg.norm(sol.forces.T - ref_used, axis=0) / np.linalg.norm(ref_used, axis=0)
    except (IsostaticError, RuntimeError, ValueError) as exc:
        nan = np.nan
        return SolverRecord(label, net.n_beads, m, n, method, tol, nan, nan, nan, nan, nan, nan,
                            method == auto_method, f"{type(exc).__name__}: {exc}")  # fmt: skip
    return SolverRecord(
        label, net.n_beads, m, n, method, tol, float(np.median(factor_times)),
        float(np.median(solve_times)), float(err.max()), float(np.max(sol.residual)),
        float(np.max(sol.max_abs_force)), float(sol.condition_estimate),
        method == "auto" or method == auto_method, "ok",
    )  # fmt: skip


def compare_solvers(
    networks: dict[str, ContactNetwork],
    *,
    n_loads: int = 20,
    iterative_tolerances=(1e-6, 1e-9, 1e-12),
    dense_limit: int = 3000,
    seed: int = 0,
    repeats: int = 3,
) -> tuple[list[SolverRecord], dict[str, str]]:
    """Time and check every method on every network with ``n_loads`` unit point forces.

    Parameters
    ----------
    networks : dict of str to ContactNetwork
        Labelled networks.
    n_loads : int
        Unit downward forces per network (at distinct random free beads; spread over clusters
        on floppy networks).
    iterative_tolerances : sequence of float
        Tolerances of lsqr and lsmr.
    dense_limit : int
        Largest ``m + n`` for the dense SVD (method and reference).
    seed : int
        Seed of the bead choice.
    repeats : int
        Timings per direct method (the median is kept).

    Returns
    -------
    records : list of SolverRecord
    references : dict of str to str
        Per network label, the reference used, or why there is none (its methods are then
        not timed).
    """
    rng = np.random.default_rng(seed)
    records: list[SolverRecord] = []
    references: dict[str, str] = {}
    for label, net in networks.items():
        free = net.free_beads()
        beads = rng.choice(free, size=min(n_loads, free.size), replace=False)
        auto_solver = ForceSolver(net, "auto")
        loads, why = _balanceable_loads(net, beads, auto_solver)
        if loads.shape[0] == 0:
            # Recorded, not a crash: e.g. the N = 512 floor-only network (9 floppy modes,
            # s_min 1.1e-9 s_max) on one CPU type had no cluster within the solver's bounds.
            references[label] = (
                f"no reference: no cluster force at any of the {beads.size} chosen beads "
                f"could be balanced ({why})"
            )
            continue
        rhs = applied_vector(net, loads)
        try:
            ref, references[label] = reference_forces(net, rhs, dense_limit=dense_limit)
        except IsostaticError as exc:
            references[label] = f"no reference: {exc}"
            continue
        m, n = contact_matrix(net).shape
        for method, tol in _candidates(m, n, dense_limit, iterative_tolerances):
            records.append(
                _time_method(label, net, rhs, ref, method, tol, auto_solver.method, repeats)
            )
    return records, references


@dataclasses.dataclass(frozen=True)
class RankRecord:
    """Null-space counting on one network: the sparse method against the dense SVD."""

    label: str
    n_beads: int
    n_equations: int
    n_contacts: int
    sparse_seconds: float
    dense_seconds: float
    sparse_null_space_dimension: int
    dense_null_space_dimension: int
    agree: bool
    sparse_status: str = "ok"  # or the ConvergenceError's message (dimension then -1)


def compare_rank_methods(
    networks: dict[str, ContactNetwork], *, dense_limit: int = 8000
) -> list[RankRecord]:
    """Time ``rank_analysis`` sparse vs dense on each network (dense skipped above the limit).

    A sparse count whose subspace iteration does not converge is recorded (``sparse_status``,
    dimension -1, ``agree`` False) and the dense count still made.
    """
    from isostatic.mechanics.rank import rank_analysis

    out = []
    for label, net in networks.items():
        m = contact_matrix(net)
        t0 = time.perf_counter()
        try:
            s_dim, s_status = rank_analysis(m, method="sparse").null_space_dimension, "ok"
        except ConvergenceError as err:
            s_dim, s_status = -1, f"ConvergenceError: {err}"
        t1 = time.perf_counter()
        if m.shape[0] + m.shape[1] <= dense_limit:
            dense = rank_analysis(m, method="dense")
            t2 = time.perf_counter()
            d_dim, d_time = dense.null_space_dimension, t2 - t1
        else:
            d_dim, d_time = -1, np.nan
        out.append(
            RankRecord(
                label,
                net.n_beads,
                m.shape[0],
                m.shape[1],
                t1 - t0,
                d_time,
                s_dim,
                d_dim,
                s_status == "ok" and d_dim in (-1, s_dim),
                s_status,
            )
        )
    return out


def study_networks(seed: int, *, sizes=(250, 1000, 2000)) -> dict[str, ContactNetwork]:
    """The networks of the default study: sequential packs, disordered lattices and an isotropic
    jammed pack with floor and hard ceiling, each seeded from ``seed`` and its label."""
    from isostatic.packs import jammed, lattice, sequential
    from isostatic.seeding import derive_seed_sequence

    nets: dict[str, ContactNetwork] = {}
    for n in sizes:
        label = f"sequential bidisperse 1.4 N={n}"
        nets[label] = sequential(n, float(np.sqrt(n)), 1.4, seed=derive_seed_sequence(seed, label))
    for kind in ("diagonal", "kagome_horizontal", "kagome_vertical"):
        for n in (600, 2340):
            label = f"{kind} beta=0.2 N={n}"
            nets[label] = lattice(kind, n, 0.2, seed=derive_seed_sequence(seed, label))
    try:
        from isostatic.floors.cuts import floor_cut, hard_ceiling
    except ImportError:  # pragma: no cover - boundaries are part of the package
        return nets
    for n in (128, 512):
        label = f"isotropic 1.4 N={n} floor+ceiling"
        pack = jammed(n, 1.4, seed=derive_seed_sequence(seed, label))
        if pack.info.get("status") == "isostatic":
            nets[label] = hard_ceiling(floor_cut(pack, 0.0))
            # The same pack with a free top: floppy, cluster forces, exponentially large forces.
            nets[f"isotropic 1.4 N={n} floor only"] = floor_cut(pack, 0.0)
    return nets
