"""Boundaries of contact networks: floor cut, hard ceiling, hyperstatic comparison packs
(paper Sec. IV.A, Fig. AddFloor; Sec. V, Fig. HardTopContours).

Every operation returns a new :class:`~isostatic.network.ContactNetwork` with the same beads in
the same order; boundaries are expressed only through ``fixed`` (no force-balance rows) and
``end_active`` (a contact end left out of one bead's force balance), so the rigidity and force
code needs no special cases.

Floor cut (Fig. AddFloor)
-------------------------
A horizontal line ``y = height`` crosses a pack periodic in x and y. The beads it crosses
(``|y_i - height| < r_i``, minimum image along y) are the *boundary beads*. A boundary bead's
force balance leaves out its contacts with non-boundary beads above the line, while those beads
keep the contact: the boundary bead is their floor. Contacts between two boundary beads and
between a boundary bead and beads below the line are unchanged, so the boundary layer is at the
same time the top of the pack (it rests on the beads just below the line). M keeps its 2N rows
and n columns; only the entries of the cut ends become zero.

Hard ceiling
------------
The boundary beads of a floor-cut pack absorb any force (``fixed``): they are a rigid floor and,
through the periodic y axis, a rigid ceiling on top of the pack. A sequential pack (fixed floor
beads, free top) gets a ceiling of the same kind: its top surface layer is fixed (see
:func:`top_surface_beads`).
"""

from __future__ import annotations

import math

import numpy as np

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
        raise ValueError(f"columns must be >= 3; got columns={columns}")
    if rows < 4 or rows % 2:
        raise ValueError(f"rows must be even and >= 4; got rows={rows}")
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
