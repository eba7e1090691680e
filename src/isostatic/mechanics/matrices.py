"""The contact matrix M and the dynamical matrix D = M M^T (paper Sec. II, App. A).

Row layout: two rows per free (not ``fixed``) bead, x then y, in bead order. Column layout: one
column per contact, in contact order. Column c of contact (i, j) holds ``n_ij`` in bead i's rows
and ``-n_ij`` in bead j's rows, so that ``M f = F`` with F the external force on each bead and
``f > 0`` compressive. An end with ``end_active == False`` contributes nothing (floor cut); a
fixed bead has no rows at all.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from isostatic.network import ContactNetwork

__all__ = ["applied_vector", "bead_rows", "contact_matrix", "dynamical_matrix"]


def bead_rows(network: ContactNetwork) -> np.ndarray:
    """Index of each bead's x row in M, shape (N,), int64; -1 for fixed beads.

    The y row of bead i is ``bead_rows(network)[i] + 1``.
    """
    rows = np.full(network.n_beads, -1, dtype=np.int64)
    free = network.free_beads()
    rows[free] = 2 * np.arange(free.size, dtype=np.int64)
    return rows


def contact_matrix(network: ContactNetwork) -> sp.csc_matrix:
    """The contact matrix M, shape (2 N_free, n), float64, CSC.

    Parameters
    ----------
    network : ContactNetwork

    Returns
    -------
    scipy.sparse.csc_matrix, shape (2 * N_free, n)
        Entries are components of unit contact normals (dimensionless).
    """
    normals = network.contact_normals()
    rows_of = bead_rows(network)
    n = network.n_contacts
    row_idx = []
    col_idx = []
    vals = []
    cols = np.arange(n, dtype=np.int64)
    for end, sign in ((0, 1.0), (1, -1.0)):
        r = rows_of[network.contacts[:, end]]
        keep = (r >= 0) & network.end_active[:, end]
        for axis in (0, 1):
            row_idx.append(r[keep] + axis)
            col_idx.append(cols[keep])
            vals.append(sign * normals[keep, axis])
    m = 2 * int(np.count_nonzero(rows_of >= 0))
    matrix = sp.csc_matrix(
        (np.concatenate(vals), (np.concatenate(row_idx), np.concatenate(col_idx))), shape=(m, n)
    )
    matrix.sum_duplicates()
    matrix.sort_indices()
    return matrix


def dynamical_matrix(network: ContactNetwork) -> sp.csr_matrix:
    """The dynamical matrix D = M M^T for unit spring constants, shape (2 N_free, 2 N_free), CSR."""
    m = contact_matrix(network)
    return (m @ m.T).tocsr()


def applied_vector(network: ContactNetwork, applied: np.ndarray) -> np.ndarray:
    """Right-hand side(s) of ``M f = F`` from per-bead forces.

    Parameters
    ----------
    applied : ndarray, shape (N, 2) or (k, N, 2)
        External force on every bead (units of the applied force); zero on every fixed bead.

    Returns
    -------
    ndarray, shape (2 N_free,) or (2 N_free, k)

    Raises
    ------
    NetworkValidationError
        A load of the wrong shape or with non-finite values.
    InvalidArgumentError
        A non-zero force on a fixed bead (the message names the beads): a fixed bead has no
        force-balance rows, so its load would be silently dropped and a load on it alone would
        give zero contact forces (issue 28). Move the load to a free bead (or use
        :func:`~isostatic.mechanics.cluster_forces.cluster_force`).
    """
    from isostatic.errors import InvalidArgumentError, NetworkValidationError

    try:
        a = np.asarray(applied, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise NetworkValidationError(
            f"applied force must be a numeric array of shape (N, 2) or (k, N, 2) ({exc})"
        ) from exc
    n_beads = network.n_beads
    if a.ndim == 2 and a.shape == (n_beads, 2):
        stacked = False
        a = a[None]
    elif a.ndim == 3 and a.shape[1:] == (n_beads, 2):
        stacked = True
    else:
        raise NetworkValidationError(
            f"applied force must have shape (N, 2) = ({n_beads}, 2) or (k, {n_beads}, 2); "
            f"got {a.shape}"
        )
    if not np.all(np.isfinite(a)):
        raise NetworkValidationError("applied force contains non-finite values")
    on_fixed = np.any(a[:, network.fixed, :] != 0.0, axis=2)  # (k, N_fixed)
    if np.any(on_fixed):
        fixed_ids = np.flatnonzero(network.fixed)
        load, which = np.nonzero(on_fixed)
        beads = sorted({int(b) for b in fixed_ids[which]})
        shown = ", ".join(map(str, beads[:10])) + (", ..." if len(beads) > 10 else "")
        where = f" (load {int(load[0])})" if stacked else ""
        raise InvalidArgumentError(
            f"applied force on fixed bead(s) {shown}{where}: a fixed bead has no force-balance "
            "rows, so this load would be dropped; apply it to free beads"
        )
    free = network.free_beads()
    rhs = a[:, free, :].reshape(a.shape[0], 2 * free.size).T
    return np.ascontiguousarray(rhs) if stacked else np.ascontiguousarray(rhs[:, 0])
