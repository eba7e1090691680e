"""Point forces spread over a local cluster so that M can balance them (paper Sec. IV.B).

When M^T has a null space V (k floppy modes) a point force is almost never in the image of M. The
paper's remedy applies x and y forces to a few beads around the forcing point: with the force
vector ``F = B a`` (B selects the x and y rows of the cluster beads, a their force components),
``F`` is reachable when ``V^T B a = 0`` and has the requested net force when ``S a = F_net``
(S sums the components). Among the admissible ``a`` we take the one minimising the contact-force
energy ``|f|^2 = |M^+ B a|^2``, the paper's prescription. Beads are added in order of distance
from the centre bead until the constraints can be met; the number needed is reported (the paper
notes it is usually far fewer than ``(k + 2) / 2``).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from isostatic.errors import InconsistentLoadError, NetworkValidationError
from isostatic.mechanics.matrices import bead_rows
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork, minimum_image

__all__ = ["ClusterForce", "cluster_force"]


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
        Number of beads the cluster needed (1 when M^T has no null space).
    floppy_mode_count : int
        k = dim null M^T.
    radius : float
        Distance of the farthest cluster bead from the centre bead (mean diameters).
    """

    applied: np.ndarray
    beads: np.ndarray
    bead_forces: np.ndarray
    net_force: np.ndarray
    n_beads: int
    floppy_mode_count: int
    radius: float


def cluster_force(
    network: ContactNetwork,
    centre_bead: int,
    net_force=(0.0, -1.0),
    *,
    solver: ForceSolver | None = None,
    max_beads: int | None = None,
    feasibility_tol: float = 1e-9,
) -> ClusterForce:
    """Spread ``net_force`` over the fewest beads near ``centre_bead`` that make it balanceable.

    Parameters
    ----------
    network : ContactNetwork
    centre_bead : int
        The forcing bead (must be free).
    net_force : array_like, shape (2,)
        Requested total force (units of the applied force).
    solver : ForceSolver, optional
        A factorisation of ``network`` to reuse (its floppy modes are needed; a ``deflated``
        or ``dense`` solver has them).
    max_beads : int, optional
        Largest cluster tried (default ``k + 2``, at least 1; the paper's count).
    feasibility_tol : float
        Relative residual under which the linear constraints count as met.

    Returns
    -------
    ClusterForce

    Raises
    ------
    InconsistentLoadError
        No cluster of at most ``max_beads`` beads can carry the requested net force.
    """
    net_force = np.asarray(net_force, dtype=np.float64)
    if net_force.shape != (2,) or not np.all(np.isfinite(net_force)):
        raise NetworkValidationError(f"net_force must be a finite 2-vector; got {net_force!r}")
    n_beads = network.n_beads
    if not (0 <= int(centre_bead) < n_beads):
        raise NetworkValidationError(
            f"centre_bead must be a bead index in 0..{n_beads - 1}; got {centre_bead!r}"
        )
    centre_bead = int(centre_bead)
    if network.fixed[centre_bead]:
        raise NetworkValidationError(f"centre_bead {centre_bead} is fixed: it cannot be forced")
    if solver is None:
        solver = ForceSolver(network)
    v = solver.floppy_modes
    if v is None:
        if solver.method in ("lu", "normal"):
            v = np.zeros((solver.matrix.shape[0], 0))
        else:
            v = solver._ensure_rank().left_null_space
    k = v.shape[1]
    rows = bead_rows(network)
    free = network.free_beads()
    d = minimum_image(
        network.positions[free] - network.positions[centre_bead], network.box, network.periodic
    )
    dist = np.hypot(d[:, 0], d[:, 1])
    order = free[np.lexsort((free, dist))]
    limit = max(1, k + 2) if max_beads is None else int(max_beads)
    limit = min(limit, free.size)
    target = np.concatenate([np.zeros(k), net_force])
    scale = max(np.linalg.norm(net_force), 1e-300)
    for b in range(1, limit + 1):
        beads = order[:b]
        cols = np.concatenate([[rows[i], rows[i] + 1] for i in beads])
        selection = np.zeros((v.shape[0], 2 * b))
        selection[cols, np.arange(2 * b)] = 1.0
        sum_rows = np.tile(np.eye(2), b)
        constraints = np.vstack([v.T @ selection, sum_rows])
        a_p, *_ = np.linalg.lstsq(constraints, target, rcond=None)
        if np.linalg.norm(constraints @ a_p - target) > feasibility_tol * scale:
            continue
        # Minimise |M^+ B a|^2 over a = a_p + Z c with Z spanning null(constraints).
        # The floppy basis is accurate to ~1e-12, so the constraint rank uses a looser cut.
        _, s, vt = np.linalg.svd(constraints)
        rank = int(np.count_nonzero(s > 1e-9 * s[0]))
        z = vt[rank:].T
        projected = selection - v @ (v.T @ selection)
        f_cols, _ = solver.min_norm_unchecked(projected)
        if z.shape[1]:
            c, *_ = np.linalg.lstsq(f_cols @ z, -(f_cols @ a_p), rcond=None)
            a = a_p + z @ c
        else:
            a = a_p
        applied = np.zeros((n_beads, 2))
        applied[beads] = a.reshape(b, 2)
        return ClusterForce(
            applied=applied,
            beads=beads,
            bead_forces=a.reshape(b, 2),
            net_force=net_force,
            n_beads=b,
            floppy_mode_count=k,
            radius=float(dist[np.isin(free, beads)].max()),
        )
    raise InconsistentLoadError(
        f"no cluster of up to {limit} beads around bead {centre_bead} can carry net force "
        f"{net_force.tolist()} in the image of M ({k} floppy modes)"
    )
