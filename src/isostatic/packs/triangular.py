"""A perfect periodic triangular lattice: the closed-form reference of the moduli (K = sqrt(3)/2,
G = sqrt(3)/4, nu = 1/3 for unit springs).
"""

from __future__ import annotations

import math

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork

__all__ = ["periodic_triangular_lattice"]


def periodic_triangular_lattice(columns: int, rows: int) -> ContactNetwork:
    """A perfect doubly periodic triangular lattice of equal touching disks.

    Parameters
    ----------
    columns : int
        Beads per horizontal row (>= 3).
    rows : int
        Number of rows, even (>= 4) so that the stacking closes periodically.

    Returns
    -------
    ContactNetwork
        ``N = columns * rows`` beads of radius 1/2 (diameter 1, the length unit), row r at
        ``y = (r + 1/2) sqrt(3)/2``, with the odd rows shifted by 1/2 in x; box
        ``(columns, rows sqrt(3)/2)``, periodic in x and y; the ``3 N`` nearest-neighbour
        contacts (Z = 6). Horizontal rows of bead centres lie at heights ``(r + 1/2) sqrt(3)/2``
        so that ``y = 0`` falls between rows.
    """
    columns, rows = int(columns), int(rows)
    if columns < 3:
        raise InvalidArgumentError(f"columns must be >= 3; got columns={columns}")
    if rows < 4 or rows % 2:
        raise InvalidArgumentError(f"rows must be even and >= 4; got rows={rows}")
    h = math.sqrt(3.0) / 2.0
    r_idx, c_idx = np.divmod(np.arange(rows * columns), columns)
    x = c_idx + 0.5 * (r_idx % 2) + 0.25
    y = (r_idx + 0.5) * h
    index = r_idx * columns + c_idx

    def at(rr, cc):
        return np.mod(rr, rows) * columns + np.mod(cc, columns)

    # Even rows: up-left neighbour is column c-1 of the next row; odd rows: column c.
    shift = r_idx % 2
    right = at(r_idx, c_idx + 1)
    up_left = at(r_idx + 1, c_idx - 1 + shift)
    up_right = at(r_idx + 1, c_idx + shift)
    contacts = np.vstack(
        [
            np.column_stack([index, right]),
            np.column_stack([index, up_left]),
            np.column_stack([index, up_right]),
        ]
    )
    return ContactNetwork(
        positions=np.column_stack([x, y]),
        radii=np.full(rows * columns, 0.5),
        contacts=contacts,
        box=(float(columns), rows * h),
        periodic=(True, True),
        info={"builder": "triangular_lattice", "columns": columns, "rows": rows},
    )
