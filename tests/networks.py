"""Random contact networks with known rigidity for the engine tests.

Positions are random (beads need not touch: M depends only on the contact directions), so these
networks exercise the linear algebra generically; the pack builders have their own tests.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from isostatic import ContactNetwork, applied_vector, contact_matrix

_S2, _S3 = np.sqrt(2.0), np.sqrt(3.0)

#: The paper's Eqn. SampleM for the three-bead example (rows x, y per bead; columns A..F).
PAPER_M = 0.5 * np.array(
    [
        [-1, 1, 0, 0, 0, 0],
        [-_S3, -_S3, 0, 0, 0, 0],
        [1, 0, 2, -1, 0, 0],
        [_S3, 0, 0, -_S3, -2, 0],
        [0, -1, -2, 0, 0, _S2],
        [0, _S3, 0, 0, 0, -_S2],
    ]
)
#: The paper's contact forces of a unit downward force on bead 1.
PAPER_F = np.array([1 / _S3, 1 / _S3, (3 - _S3) / 6, 1, (1 - _S3) / 2, 1 / _S2])


def three_bead_network() -> ContactNetwork:
    """The paper's Fig. SampleComputation: three beads of diameter 1 on a rough floor.

    Floor contacts are contacts with fixed floor beads placed one diameter away in the
    direction of each contact (D: 30 degrees from the vertical, E: straight down, F: 45 degrees).
    """
    b1, b2, b3 = np.array([0.0, 0.0]), np.array([-0.5, -_S3 / 2]), np.array([0.5, -_S3 / 2])
    floor_d = b2 + np.array([-0.5, -_S3 / 2])
    floor_e = b2 + np.array([0.0, -1.0])
    floor_f = b3 + np.array([_S2 / 2, -_S2 / 2])
    positions = np.array([b1, b2, b3, floor_d, floor_e, floor_f])
    contacts = np.array([[0, 1], [0, 2], [1, 2], [1, 3], [1, 4], [2, 5]])  # A..F
    fixed = np.array([False, False, False, True, True, True])
    return ContactNetwork(positions, np.full(6, 0.5), contacts, fixed=fixed)


def henneberg(n_free: int, seed: int, *, width: float | None = None) -> ContactNetwork:
    """Isostatic network on a fixed floor: each free bead, in height order, joins two earlier ones.

    A Henneberg type-I construction on a pinned base, so M is square and (generically) of full
    rank. Periodic in x with a box of width ``width`` (default ``sqrt(n_free)``).
    """
    rng = np.random.default_rng(seed)
    width = float(width or max(4.0, np.sqrt(n_free)))
    n_floor = max(3, int(width))
    floor = np.column_stack([np.arange(n_floor) * width / n_floor, np.zeros(n_floor)])
    height = n_free / width
    free = np.column_stack(
        [rng.uniform(0, width, n_free), np.sort(rng.uniform(0.5, height + 0.5, n_free))]
    )
    pos = np.vstack([floor, free])
    contacts = []
    for k in range(n_free):
        i = n_floor + k
        d = pos[:i] - pos[i]
        d[:, 0] -= width * np.round(d[:, 0] / width)
        dist = np.hypot(d[:, 0], d[:, 1])
        below = np.flatnonzero(d[:, 1] < 0)
        near = below[np.argsort(dist[below])[:6]]
        # Of the nearest supports below, take the pair whose bonds are closest to orthogonal,
        # which keeps M well conditioned (random nearest pairs are often nearly collinear).
        best, pair = -1.0, None
        for p in range(len(near)):
            for q in range(p + 1, len(near)):
                u, v = d[near[p]] / dist[near[p]], d[near[q]] / dist[near[q]]
                score = 1.0 - abs(u @ v)
                if score > best:
                    best, pair = score, (int(near[p]), int(near[q]))
        contacts += [(i, pair[0]), (i, pair[1])]
    fixed = np.zeros(len(pos), bool)
    fixed[:n_floor] = True
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.5),
        np.array(contacts),
        box=(width, height + 1.0),
        periodic=(True, False),
        fixed=fixed,
    )


def hyperstatic(base: ContactNetwork, n_extra: int, seed: int) -> ContactNetwork:
    """``base`` plus ``n_extra`` extra contacts between nearby free beads (Delaunay edges)."""
    rng = np.random.default_rng(seed)
    tri = Delaunay(base.positions)
    edges = set()
    for simplex in tri.simplices:
        for a in range(3):
            i, j = sorted((int(simplex[a]), int(simplex[(a + 1) % 3])))
            edges.add((i, j))
    have = {tuple(sorted(c)) for c in base.contacts.tolist()}
    fixed = base.fixed
    candidates = sorted(e for e in edges - have if not (fixed[e[0]] and fixed[e[1]]))
    pick = rng.choice(len(candidates), size=min(n_extra, len(candidates)), replace=False)
    extra = np.array([candidates[p] for p in np.sort(pick)]).reshape(-1, 2)
    return base.replace(contacts=np.vstack([base.contacts, extra]), end_active=None)


def remove_contacts(base: ContactNetwork, n_remove: int, seed: int) -> ContactNetwork:
    """``base`` with ``n_remove`` random contacts deleted: at least that many floppy modes."""
    rng = np.random.default_rng(seed)
    keep = np.sort(rng.choice(base.n_contacts, base.n_contacts - n_remove, replace=False))
    return base.replace(contacts=base.contacts[keep], end_active=None)


def dense_min_norm(network: ContactNetwork, rhs: np.ndarray, rtol: float = 1e-10) -> np.ndarray:
    """Independent min-norm solution by a dense pseudo-inverse (numpy SVD)."""
    from isostatic import contact_matrix

    a = contact_matrix(network).toarray()
    return np.linalg.pinv(a, rcond=rtol) @ rhs


def dense_forces(network: ContactNetwork, applied: np.ndarray) -> np.ndarray:
    """Independent dense least-squares solve of M f = F for loads ``applied`` (N, 2) or
    (k, N, 2); checks the residual and returns f of shape (n,) or (k, n)."""
    m = contact_matrix(network).toarray()
    rhs = applied_vector(network, applied)
    f, *_ = np.linalg.lstsq(m, rhs, rcond=None)
    assert np.max(np.abs(m @ f - rhs)) < 1e-10
    return f.T if f.ndim == 2 else f
