"""Point forces spread over a local cluster so that M can balance them (paper Sec. IV.B).

When M^T has a null space V (k floppy modes) a point force is almost never in the image of M. The
paper's remedy applies x and y forces to a few beads around the forcing point: with the force
vector ``F = B a`` (B selects the x and y rows of the cluster beads, a their force components),
``F`` is reachable when ``V^T B a = 0`` and has the requested net force when ``S a = F_net``
(S sums the components). Among the admissible ``a`` we take the one minimising the contact-force
energy ``|f|^2 = |M^+ B a|^2``, the paper's prescription. Beads are added in order of distance
from the centre bead until a load passes the acceptance rule below.

The cap (the paper's count)
---------------------------
The k + 2 linear constraints (k floppy directions, 2 net-force components) can generically be
met with k + 2 independent force components, that is ``ceil((k + 2) / 2)`` beads: "if we use
k + 2 independent forces, then we can specify the magnitude and direction of F as well". That is
the default cap; the paper notes that far fewer beads usually suffice, and
:attr:`ClusterForce.n_beads` against :attr:`ClusterForce.floppy_mode_count` reports how many were
needed.

The acceptance rule (conditioning-aware, replaces a fixed 1e-9 feasibility tolerance)
-------------------------------------------------------------------------------------
A candidate load F (including the bare point force, b = 1) is accepted when its min-norm forces
``f = M^+ P F`` (P projects onto the image of M) satisfy

1. The force-balance residual ``|M f - F|`` is within what rounding produces:
   ``backward_tol (|M|_2 |f| + |F|) + eps_V |F|`` (+ the construction terms below), with
   ``backward_tol`` the solver's bound (default 1e-13 ~ 450 eps) and ``eps_V`` the a posteriori
   accuracy of the floppy basis V (:func:`basis_error`, ``|M^T V|_2 / s_min``). Because ``M f``
   lies in the image of M, ``|M f - F| >= |V^T F|``: the rule says the load's floppy projection
   ``p = |V^T F| / |F|`` is below ``backward_tol (|M|_2 |f| / |F| + 1) + eps_V``, the residual
   that a backward-stable solve of this size leaves anyway plus what the computed basis cannot
   resolve. Such a load is the exact load of a network perturbed by no more than the rounding
   of the computation; a larger projection is a genuine violation of force balance, however
   small. The bound grows with ``|f|`` like the solver's own backward-error criterion. A cluster
   load (b >= 2) is itself computed, so its allowance adds the rounding of that construction:
   ``backward_tol (|C|_2 |a| + |F_net|)`` for the least-squares solve of the constraints C,
   ``eps_V |F|`` for the basis in C, and ``s_0 |c|`` for the energy step ``Z c`` along the
   directions of C whose singular values ``s_0`` (<= 1e-9 s_max(C)) count as zero.
2. ``max |f| <= max_force |F_net|`` (default ``1 / RANK_RTOL = 1e10``): forces beyond that
   belong to directions the rank rule already treats as floppy (singular values below
   ``RANK_RTOL s_max``), so a load that needs them is not trusted.
3. The net force is met to the construction's rounding (exactly for a point force).
4. The load passes the solver's own check (relative residual <= ``residual_tol`` or backward
   error <= ``backward_tol``), so every accepted load also passes :meth:`ForceSolver.solve`.

Measured on five floor-cut jammed packs with a free top (N = 512, k = 7-9, 200 interior point
loads): the point loads' floppy projections are bimodal, either at the accuracy of the computed
basis (55 loads, <= 5e-11: the floppy modes of a floor cut vanish exactly on part of the beads,
whose point forces are balanceable alone) or above 2e-5 (145 loads), so the single-bead decision
does not hinge on the bounds' exact values (it agrees with the former fixed tolerance on every
load). What changes: loads that needed more beads than the paper's cap, and, on a pack with an
ambiguous rank (smallest singular value 1.5e-9, condition ~1.6e9), cluster loads whose forces
fail the solver's bounds are refused here instead of failing later in the solve.

Every result records the point load's floppy projection (:attr:`ClusterForce.point_projection`)
and that of the accepted load, so that a workflow can report their distributions.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from isostatic.errors import InconsistentLoadError, InvalidArgumentError, NetworkValidationError
from isostatic.mechanics.matrices import bead_rows
from isostatic.mechanics.rank import RANK_RTOL
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork, minimum_image

__all__ = ["DEFAULT_MAX_FORCE", "ClusterForce", "basis_error", "cluster_cap", "cluster_force"]


#: Default bound on max |f| per unit net force for an accepted cluster load (1 / RANK_RTOL).
DEFAULT_MAX_FORCE = 1.0 / RANK_RTOL


@dataclasses.dataclass(frozen=True)
class ClusterForce:
    """A load spread over a cluster of beads.

    Attributes
    ----------
    applied : ndarray, shape (N, 2)
        The per-bead load, in the image of M, summing to ``net_force``.
    beads : ndarray, shape (b,)
        Cluster beads, nearest first (the centre bead first).
    bead_forces : ndarray, shape (b, 2)
        Their forces.
    net_force : ndarray, shape (2,)
    n_beads : int
        Number of beads the cluster needed (1 when the point force itself is accepted).
    floppy_mode_count : int
        k = dim null M^T.
    radius : float
        Distance of the farthest cluster bead from the centre bead (mean diameters).
    max_beads : int
        The cap that applied (default ``ceil((k + 2) / 2)``, the paper's k + 2 components).
    point_projection : float
        ``|V^T F_point| / |F_point|`` of the bare point force ``net_force`` on the centre bead:
        its relative component along the floppy modes (0 when k = 0).
    projection : float
        The same for the accepted load ``applied``.
    backward_error : float
        ``|M f - F| / (|M|_2 |f| + |F|)`` of the accepted load's min-norm forces.
    max_abs_force : float
        max |f| of those forces (units of the applied force).
    basis_error : float
        :func:`basis_error` of the floppy basis used (the projections are uncertain by this).
    """

    applied: np.ndarray
    beads: np.ndarray
    bead_forces: np.ndarray
    net_force: np.ndarray
    n_beads: int
    floppy_mode_count: int
    radius: float
    max_beads: int = 1
    point_projection: float = 0.0
    projection: float = 0.0
    backward_error: float = 0.0
    max_abs_force: float = np.nan
    basis_error: float = 0.0


def cluster_cap(floppy_mode_count: int) -> int:
    """The paper's cluster size: ``ceil((k + 2) / 2)`` beads, i.e. k + 2 force components."""
    k = int(floppy_mode_count)
    if k < 0:
        raise InvalidArgumentError(f"floppy_mode_count must be >= 0; got {floppy_mode_count!r}")
    return math.ceil((k + 2) / 2)


def _bound(name: str, value, default: float) -> float:
    if value is None:
        return default
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = np.nan
    if isinstance(value, bool) or not (np.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"{name} must be a positive number; got {name}={value!r}")
    return v


def _min_energy(
    constraints: np.ndarray, target: np.ndarray, f_cols: np.ndarray
) -> tuple[np.ndarray, float]:
    """The ``a`` meeting ``constraints a = target`` (least squares) of least ``|f_cols a|``.

    Also returns how far the energy step may move ``constraints a`` off ``target``: the largest
    singular value counted as zero times the length of the step (0 when there is no step).
    """
    a_p, *_ = np.linalg.lstsq(constraints, target, rcond=None)
    # Minimise |M^+ B a|^2 over a = a_p + Z c with Z spanning null(constraints).
    # The floppy basis is accurate to ~1e-12, so the constraint rank uses a looser cut.
    _, s, vt = np.linalg.svd(constraints)
    rank = int(np.count_nonzero(s > 1e-9 * s[0]))
    z = vt[rank:].T
    if not z.shape[1]:
        return a_p, 0.0
    c, *_ = np.linalg.lstsq(f_cols @ z, -(f_cols @ a_p), rcond=None)
    s_zero = float(s[rank]) if rank < s.size else 0.0
    return a_p + z @ c, s_zero * float(np.linalg.norm(c))


def basis_error(solver: ForceSolver) -> float:
    """A posteriori bound on the angle between the computed and the true null M^T.

    ``|M^T V|_2 / s_min`` with V the solver's floppy basis and s_min the smallest singular value
    of M above the rank tolerance (the sin-theta theorem of Davis-Kahan/Wedin: a basis with
    residual R lies within angle ``|R| / gap`` of the invariant subspace). 0 without floppy
    modes; ``s_min`` defaults to ``RANK_RTOL |M|_2`` (the smallest the rank rule allows) when
    the rank analysis did not resolve it.
    """
    v = solver.floppy_basis()
    if v.shape[1] == 0:
        return 0.0
    residual = float(np.linalg.norm(solver.matrix_csr.T @ v, 2))
    s_min = solver.rank.s_min_nonzero if solver.rank is not None else np.nan
    if not (np.isfinite(s_min) and s_min > 0):
        s_min = RANK_RTOL * solver.norm_2
    if s_min == 0.0:  # M = 0: every direction is floppy and the basis is exact
        return 0.0 if residual == 0.0 else 1.0
    return min(1.0, residual / s_min)


def cluster_force(
    network: ContactNetwork,
    centre_bead: int,
    net_force=(0.0, -1.0),
    *,
    solver: ForceSolver | None = None,
    max_beads: int | None = None,
    backward_tol: float | None = None,
    max_force: float = DEFAULT_MAX_FORCE,
) -> ClusterForce:
    """Spread ``net_force`` over the fewest beads near ``centre_bead`` that make it balanceable.

    Parameters
    ----------
    network : ContactNetwork
    centre_bead : int
        The forcing bead (must be free).
    net_force : array_like, shape (2,)
        Requested total force (units of the applied force), non-zero.
    solver : ForceSolver, optional
        A factorisation of ``network`` to reuse (its floppy modes are computed if it does not
        know them).
    max_beads : int, optional
        Largest cluster tried (default :func:`cluster_cap` of k, the paper's count).
    backward_tol : float, optional
        Bound of rule 1 (module docstring); default the solver's ``backward_tol`` (1e-13).
    max_force : float
        Bound of rule 2 on max |f| per unit |net_force| (default 1e10 = 1 / RANK_RTOL).

    Returns
    -------
    ClusterForce

    Raises
    ------
    InconsistentLoadError
        No cluster of at most ``max_beads`` beads passes the acceptance rule; the message gives
        the smallest backward error reached.
    NetworkValidationError, InvalidArgumentError
        Bad centre bead, net force or bounds.
    """
    net_force, centre_bead, solver, limit = _checked_request(
        network, centre_bead, net_force, solver, max_beads
    )
    btol = _bound("backward_tol", backward_tol, solver.backward_tol)
    fbound = _bound("max_force", max_force, DEFAULT_MAX_FORCE)
    ctx = _ClusterContext.of(network, centre_bead, net_force, solver, limit)
    best = (np.inf, "")
    for b in range(1, ctx.limit + 1):
        found, backward, why = _try_cluster(ctx, b, btol, fbound)
        if found is not None:
            return found
        if backward < best[0] or not np.isfinite(best[0]):
            best = (backward, why)  # the message reports the closest candidate
    raise InconsistentLoadError(
        f"no cluster of up to {ctx.limit} beads around bead {centre_bead} can carry net force "
        f"{net_force.tolist()} in the image of M ({ctx.k} floppy modes; the point force's "
        f"floppy projection is {ctx.point_projection:.3g}; best candidate: {best[1]})",
        projection=ctx.point_projection,
    )


def _checked_request(network, centre_bead, net_force, solver, max_beads):
    """The validated net force, centre bead, solver and cluster-size limit of a request."""
    net_force = np.asarray(net_force, dtype=np.float64)
    if net_force.shape != (2,) or not np.all(np.isfinite(net_force)) or not np.any(net_force):
        raise NetworkValidationError(
            f"net_force must be a finite non-zero 2-vector; got {net_force!r}"
        )
    n_beads = network.n_beads
    if isinstance(centre_bead, bool) or not (
        isinstance(centre_bead, int | np.integer) and 0 <= int(centre_bead) < n_beads
    ):
        raise NetworkValidationError(
            f"centre_bead must be a bead index in 0..{n_beads - 1}; got {centre_bead!r}"
        )
    centre_bead = int(centre_bead)
    if network.fixed[centre_bead]:
        raise NetworkValidationError(f"centre_bead {centre_bead} is fixed: it cannot be forced")
    if solver is None:
        solver = ForceSolver(network)
    elif solver.network is not network and solver.matrix.shape != (
        2 * network.free_beads().size,
        network.n_contacts,
    ):
        raise InvalidArgumentError(
            f"solver must be a ForceSolver of this network; its M is {solver.matrix.shape}"
        )
    if max_beads is None:
        limit = None
    elif isinstance(max_beads, bool) or not isinstance(max_beads, int | np.integer):
        raise InvalidArgumentError(f"max_beads must be an integer >= 1; got {max_beads!r}")
    elif max_beads < 1:
        raise InvalidArgumentError(f"max_beads must be an integer >= 1; got {max_beads!r}")
    else:
        limit = int(max_beads)
    return net_force, centre_bead, solver, limit


@dataclasses.dataclass(frozen=True)
class _ClusterContext:
    """What every candidate cluster of one request shares: the floppy basis, the beads by
    distance from the centre, the row map and the point force's projection."""

    network: ContactNetwork
    solver: ForceSolver
    net_force: np.ndarray
    v: np.ndarray
    k: int
    rows: np.ndarray
    free: np.ndarray
    dist: np.ndarray
    order: np.ndarray
    limit: int
    target: np.ndarray
    f_net: float
    eps_v: float
    point_projection: float

    @classmethod
    def of(cls, network, centre_bead, net_force, solver, limit) -> _ClusterContext:
        v = solver.floppy_basis()
        k = v.shape[1]
        limit = cluster_cap(k) if limit is None else limit
        rows = bead_rows(network)
        free = network.free_beads()
        d = minimum_image(
            network.positions[free] - network.positions[centre_bead], network.box,
            network.periodic,
        )  # fmt: skip
        dist = np.hypot(d[:, 0], d[:, 1])
        f_net = float(np.linalg.norm(net_force))
        point_rows = v[[rows[centre_bead], rows[centre_bead] + 1]]
        return cls(
            network=network, solver=solver, net_force=net_force, v=v, k=k, rows=rows,
            free=free, dist=dist, order=free[np.lexsort((free, dist))],
            limit=min(limit, free.size), target=np.concatenate([np.zeros(k), net_force]),
            f_net=f_net, eps_v=basis_error(solver),
            point_projection=(
                float(np.linalg.norm(point_rows.T @ net_force) / f_net) if k else 0.0
            ),
        )  # fmt: skip


def _try_cluster(ctx: _ClusterContext, b: int, btol: float, fbound: float):
    """The cluster of the ``b`` beads nearest the centre: ``(ClusterForce, backward, "")`` when
    it passes the acceptance rule (module docstring), else ``(None, backward, why)``."""
    solver, v, net_force, f_net, eps_v = ctx.solver, ctx.v, ctx.net_force, ctx.f_net, ctx.eps_v
    m = solver.matrix.shape[0]
    beads = ctx.order[:b]
    cols = np.concatenate([[ctx.rows[i], ctx.rows[i] + 1] for i in beads])
    selection = np.zeros((m, 2 * b))
    selection[cols, np.arange(2 * b)] = 1.0
    sum_rows = np.tile(np.eye(2), b)
    constraints = np.vstack([v.T @ selection, sum_rows])
    projected = selection - v @ (v.T @ selection)
    f_cols, _ = solver.min_norm_unchecked(projected)
    if b == 1:
        # One bead: the load is the point force itself, judged by the rule as it is.
        a, step_error = net_force.copy(), 0.0
    else:
        a, step_error = _min_energy(constraints, ctx.target, f_cols)
    # The acceptance rule (module docstring), evaluated on the load itself.
    load = selection @ a
    # Solved afresh rather than combined from f_cols: on an ill-conditioned M the columns
    # can be large and inaccurate while the load itself avoids the soft directions.
    f = solver.min_norm_unchecked((load - v @ (v.T @ load))[:, None])[0][:, 0]
    load_norm = float(np.linalg.norm(load))
    f_norm = float(np.linalg.norm(f))
    residual = float(np.linalg.norm(solver.matrix_csr @ f - load))
    solve_scale = solver.norm_2 * f_norm + load_norm
    backward = residual / solve_scale if solve_scale > 0 else np.inf
    # Rounding of the constraint solve that built a cluster load (none for a point force),
    # and the step along directions of the constraints that are zero only to the accuracy
    # of the floppy basis.
    build_scale = 0.0 if b == 1 else np.linalg.norm(constraints, 2) * np.linalg.norm(a) + f_net
    build_allowance = btol * build_scale + step_error + eps_v * load_norm * (b > 1)
    fmax = float(np.abs(f).max()) if f.size else 0.0
    net_error = float(np.linalg.norm(sum_rows @ a - net_force))
    relative = residual / load_norm if load_norm > 0 else np.inf
    # The basis itself is uncertain by eps_v: so is any load's projection on it.
    allowance = btol * solve_scale + eps_v * load_norm + build_allowance
    if not (net_error <= build_allowance):
        return None, backward, f"net force missed by {net_error:.3g}"
    if not (residual <= allowance):
        return (
            None,
            backward,
            (
                f"force-balance residual {residual:.3g} above the rounding allowance "
                f"{allowance:.3g} (backward error {backward:.3g})"
            ),
        )
    if not (fmax <= fbound * f_net):
        return None, backward, f"max |f| {fmax:.3g} > {fbound:g} |F_net|"
    if not (relative <= solver.residual_tol or backward <= solver.backward_tol):
        return (
            None,
            backward,
            (f"the solver's bounds (residual {relative:.3g}, backward error {backward:.3g})"),
        )
    applied = np.zeros((ctx.network.n_beads, 2))
    applied[beads] = a.reshape(b, 2)
    projection = float(np.linalg.norm(v.T @ load) / load_norm) if ctx.k else 0.0
    found = ClusterForce(
        applied=applied, beads=beads, bead_forces=a.reshape(b, 2), net_force=net_force,
        n_beads=b, floppy_mode_count=ctx.k, radius=float(ctx.dist[np.isin(ctx.free, beads)].max()),
        max_beads=ctx.limit, point_projection=ctx.point_projection, projection=projection,
        backward_error=float(backward), max_abs_force=fmax, basis_error=eps_v,
    )  # fmt: skip
    return found, backward, ""
