"""All realisations of one pack: forcings, one factorisation, stacked solves, response vectors
and depth profiles (paper Sec. II, Figs. AveragingResponses and PullAtAngle).

Per-pack computation
--------------------
:func:`pack_responses` takes one network and the beads to force. It factorises the network once
(:class:`~isostatic.mechanics.solvers.ForceSolver`), builds one unit downward load per forcing (a
point force,
or with ``cluster=True`` the same net force spread by
:func:`~isostatic.mechanics.cluster_forces.cluster_force` over
the fewest nearby beads that make it balanceable), solves all loads as one stack, turns the forces
into response vectors G (:func:`~isostatic.observables.response.response_vectors`) and bins G along
the line
``depth`` below each forcing bead (:func:`~isostatic.observables.response.depth_profile`, x
relative to the
forcing bead, wrapped across the periodic x axis, common bins for the whole sweep point). A stack
that fails is re-solved load by load so that only the failing realisations are lost; every failure
is kept with its status and reason, never as a profile.


The forcing rules are :mod:`isostatic.forcing`; the workflow's response jobs
(:mod:`isostatic.workflow.jobs.respond`) map this over the packs of a sweep point.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError, IsostaticError
from isostatic.forcing import DOWN, ResponseSettings
from isostatic.mechanics.cluster_forces import cluster_force
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.response import depth_profile, response_vectors

__all__ = ["PackResponses", "common_x_range", "pack_responses"]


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
        raise InvalidArgumentError("networks must hold at least one network")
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
    #: Optional profiles at several depths (``pack_responses(..., depths=...)``): shape
    #: (k, D, nbins, 2), NaN rows for failed realisations and for depths whose line lies below
    #: the lowest free bead; ``depths`` the D depths (mean diameters). None when not asked for.
    depth_profiles: np.ndarray | None = None
    depths: np.ndarray | None = None
    #: Relative component ``|V^T F| / |F|`` of each bare point force along the floppy modes
    #: (:attr:`~isostatic.mechanics.cluster_forces.ClusterForce.point_projection`), shape (k,);
    #: NaN where no cluster was built (point forces, fixed beads). None for a failed pack.
    point_projection: np.ndarray | None = None
    #: k = dim null M^T of the pack (-1 when the factorisation failed): the cluster sizes
    #: ``cluster_beads`` are to be read against the paper's cap ``ceil((k + 2) / 2)``.
    floppy_mode_count: int = -1
    #: Contact forces of every realisation (``pack_responses(..., keep_forces=True)``), shape
    #: (k, n), f > 0 compressive, per unit applied force; NaN rows where the solve failed. None
    #: when not asked for or when the factorisation failed.
    forces: np.ndarray | None = None
    #: Contact forces of the ``extra_loads`` solved with the same factorisation, shape (m, n);
    #: None when not asked for or when their solve failed.
    extra_forces: np.ndarray | None = None

    @property
    def ok(self) -> np.ndarray:
        return np.array([s == "ok" for s in self.status], dtype=bool)


def _reason(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {exc}"


class _Outcomes:
    """Per-realisation results of :func:`pack_responses`, filled in step by step.

    One slot per forced bead (``k`` of them); ``status`` stays ``"ok"`` until a step fails.
    """

    def __init__(self, network, beads, settings, x_range, extra_depths, pack_index, start):
        k = beads.size
        self.network, self.beads, self.settings, self.k = network, beads, settings, k
        self.pack_index, self.start = int(pack_index), start
        self.lo, self.hi = float(x_range[0]), float(x_range[1])
        self.nbins = nbins = max(1, round((self.hi - self.lo) / settings.bin_width))
        self.edges = np.linspace(self.lo, self.hi, nbins + 1)
        self.status = ["ok"] * k
        self.reason = [""] * k
        self.method = [""] * k
        self.profiles = np.full((k, nbins, 2), np.nan)
        self.residual = np.full(k, np.nan)
        self.fmax = np.full(k, np.nan)
        self.backward = np.full(k, np.nan)
        self.condition = np.full(k, np.nan)
        self.n_cluster = np.zeros(k, dtype=np.int64)
        self.integral = np.full((k, 2), np.nan)
        self.point_projection = np.full(k, np.nan)
        self.floppy_count = -1
        self.positions = network.positions[beads] if k else np.zeros((0, 2))
        self.extra_depths = extra_depths
        self.multi = (
            None if extra_depths is None else np.full((k, extra_depths.size, nbins, 2), np.nan)
        )

    def fail(self, i: int, kind: str, why: str) -> None:
        self.status[i], self.reason[i] = kind, why

    def fail_all(self, kind: str, why: str) -> PackResponses:
        for i in range(self.k):
            self.fail(i, kind, why)
        return self.result()

    def result(self) -> PackResponses:
        lo, hi, nbins = self.lo, self.hi, self.nbins
        done = PackResponses(
            self.pack_index, self.beads, np.array(self.positions, dtype=np.float64),
            tuple(self.status), tuple(self.reason), tuple(self.method), self.profiles, self.edges,
            self.residual, self.fmax, self.backward, self.condition, self.n_cluster,
            self.integral, float((hi - lo) / nbins), time.perf_counter() - self.start,
        )  # fmt: skip
        done = dataclasses.replace(
            done, point_projection=self.point_projection, floppy_mode_count=self.floppy_count
        )
        if self.multi is not None:
            return dataclasses.replace(done, depth_profiles=self.multi, depths=self.extra_depths)
        return done

    def loads(self, solver: ForceSolver) -> np.ndarray:
        """The applied load of every realisation, (k, N, 2): a point force or its cluster."""
        network, settings = self.network, self.settings
        loads = np.zeros((self.k, network.n_beads, 2))
        floppy = solver.floppy_modes
        has_floppy = floppy is not None and floppy.shape[1] > 0
        self.floppy_count = int(floppy.shape[1]) if floppy is not None else 0
        use_cluster = settings.cluster is True or (settings.cluster == "auto" and has_floppy)
        for i, b in enumerate(self.beads):
            if network.fixed[b]:
                self.fail(i, "fixed_bead", f"bead {int(b)} is fixed")
                continue
            if use_cluster:
                try:
                    cf = cluster_force(
                        network, int(b), DOWN, solver=solver, max_beads=settings.cluster_max_beads
                    )
                except IsostaticError as exc:
                    self.fail(i, "unreachable", _reason(exc))
                    projection = getattr(exc, "projection", None)
                    self.point_projection[i] = np.nan if projection is None else projection
                    continue
                loads[i] = cf.applied
                self.n_cluster[i] = cf.n_beads
                self.point_projection[i] = cf.point_projection
            else:
                loads[i, b] = DOWN
                self.n_cluster[i] = 1
        return loads

    def solve(self, solver: ForceSolver, loads: np.ndarray) -> dict[int, np.ndarray]:
        """Contact forces of every realisation still ``"ok"``: realisation -> (n,)."""
        todo = [i for i in range(self.k) if self.status[i] == "ok"]
        forces: dict[int, np.ndarray] = {}
        try:
            if todo:
                sol = solver.solve(loads[todo])
                for j, i in enumerate(todo):
                    forces[i] = sol.forces[j]
                    self.residual[i], self.fmax[i] = sol.residual[j], sol.max_abs_force[j]
                    self.method[i] = sol.method
                    self.backward[i] = sol.backward_error[j]
                    self.condition[i] = sol.condition_estimate
        except IsostaticError:  # isolate the failing loads
            for i in todo:
                try:
                    sol = solver.solve(loads[i])
                except IsostaticError as exc:
                    self.fail(i, "solve_failed", _reason(exc))
                    continue
                forces[i] = sol.forces
                self.residual[i], self.fmax[i], self.method[i] = (
                    sol.residual,
                    sol.max_abs_force,
                    sol.method,
                )
                self.backward[i], self.condition[i] = sol.backward_error, sol.condition_estimate
        return forces

    def measure(self, forces: dict[int, np.ndarray]) -> None:
        """Response vectors and depth profiles of every solved realisation."""
        network, settings, beads = self.network, self.settings, self.beads
        done = sorted(forces)
        if not done:
            return
        f = np.stack([forces[i] for i in done])
        net = np.tile(np.asarray(DOWN), (len(done), 1))
        G, loc = response_vectors(network, f, net)
        for j, i in enumerate(done):
            try:
                prof = depth_profile(
                    network, G[j], loc, network.positions[beads[i]], settings.depth,
                    bin_width=settings.bin_width, strip_height=settings.strip_height,
                    x_range=(self.lo, self.hi),
                )  # fmt: skip
            except IsostaticError as exc:
                self.fail(i, "profile_failed", _reason(exc))
                continue
            if not np.any(prof.counts):
                # No contact point in the strip: an all-zero profile is not a measurement.
                self.fail(
                    i, "empty_strip",
                    f"no contact in the strip of height {settings.strip_height} at depth "
                    f"{settings.depth} below bead {int(beads[i])}",
                )  # fmt: skip
                continue
            self.profiles[i] = prof.profile
            self.integral[i] = prof.integral
            if self.multi is not None:
                self._other_depths(i, G[j], loc)

    def _other_depths(self, i: int, g: np.ndarray, loc: np.ndarray) -> None:
        network, settings, bead = self.network, self.settings, self.beads[i]
        free_y = network.positions[~network.fixed, 1]
        lowest = float(free_y.min()) if free_y.size else -np.inf
        for jd, dj in enumerate(self.extra_depths):
            if network.positions[bead, 1] - dj < lowest:
                continue
            self.multi[i, jd] = depth_profile(
                network, g, loc,
                network.positions[bead], float(dj),
                bin_width=settings.bin_width, strip_height=settings.strip_height,
                x_range=(self.lo, self.hi),
            ).profile  # fmt: skip


def pack_responses(
    network: ContactNetwork,
    beads: Sequence[int],
    settings: ResponseSettings,
    x_range: tuple[float, float],
    pack_index: int = 0,
    *,
    pack_status: str | None = None,
    depths: Sequence[float] | None = None,
    keep_forces: bool = False,
    extra_loads: np.ndarray | None = None,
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
    depths : sequence of float, optional
        Also bin G at each of these depths (same bins, strip and weighting); the result's
        ``depth_profiles`` has shape (k, D, nbins, 2), NaN where a realisation failed or the
        line ``depth`` below the forcing bead lies below the lowest free bead.
    keep_forces : bool
        Also return the contact forces of every realisation (``forces``), e.g. for stresses.
    extra_loads : ndarray, shape (m, N, 2), optional
        Further loads solved with the same factorisation (``extra_forces``; e.g. a uniform top
        load), not realisations of the response.

    Returns
    -------
    PackResponses
        One entry per bead, in the order given; never raises for a numerical failure.
    """
    start = time.perf_counter()
    beads = np.asarray(beads, dtype=np.int64).reshape(-1)
    extra_depths = None if depths is None else np.asarray(depths, dtype=np.float64).reshape(-1)
    if extra_depths is not None and not np.all(np.isfinite(extra_depths) & (extra_depths > 0)):
        raise InvalidArgumentError(f"depths must be finite positive numbers; got {depths!r}")
    out = _Outcomes(network, beads, settings, x_range, extra_depths, pack_index, start)
    if pack_status is not None:
        return out.fail_all(pack_status, pack_status)
    if beads.size == 0:
        return out.result()
    # Only the package's errors are failures of a realisation: the solver turns every known
    # numerical failure (SuperLU, LAPACK, ARPACK) into one; anything else is a bug and propagates.
    try:
        solver = ForceSolver(network, method=settings.solver)
    except IsostaticError as exc:  # a factorisation failure loses this pack's realisations
        return out.fail_all("factorisation_failed", _reason(exc))
    loads = out.loads(solver)
    forces = out.solve(solver, loads)
    out.measure(forces)
    result = out.result()
    if keep_forces:
        kept = np.full((beads.size, network.n_contacts), np.nan)
        for i, f in forces.items():
            kept[i] = f
        result = dataclasses.replace(result, forces=kept)
    if extra_loads is not None:
        try:
            extra = solver.solve(np.asarray(extra_loads, dtype=np.float64)).forces
        except IsostaticError:
            extra = None
        result = dataclasses.replace(result, extra_forces=extra)
    return result
