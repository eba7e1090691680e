"""Isostatic lattices on a fixed floor, with Gaussian positional disorder (paper Sec. VI).

Three lattices of the paper's Fig. IsostaticLattices and an open-line variant, all with bond
length 1 (one mean bead diameter) and equal radii 0.5:

``"diagonal"``
    The square lattice rotated by 45 degrees: every bond makes 45 degrees with the vertical.
    A row is one horizontal layer of beads, ``1/sqrt(2)`` high; a column is ``sqrt(2)`` wide and
    holds one bead per row.
``"kagome_horizontal"``
    Kagome lattice with horizontal bonds (angles with the vertical: 90 and 30 degrees). A row is
    one unit cell, ``sqrt(3)`` high: a straight horizontal line of beads (spacing 1) and, above
    it, a layer of beads (spacing 2) joining it to the next line. A column is 2 wide; a cell
    holds 3 beads.
``"kagome_horizontal_open"``
    The horizontal-bond kagome lattice with one bead of every horizontal line fixed (see
    "Closed lines and the open-line variant" below): no closed periodic line of bonds.
``"kagome_vertical"``
    The same lattice turned by 90 degrees: vertical struts (angles 0 and 60 degrees). A row is 1
    high: one bead on every strut and, half a diameter above, a bead between every other pair
    of struts. A column is ``2 sqrt(3)`` wide (two struts); a cell holds 3 beads.

The pack is periodic in x (the box is a whole number of columns wide, so bonds wrap) and rests
on a floor of fixed beads: the lattice sites just below the bottom row that are bonded to it.
Contacts are exactly the lattice bonds with at least one free end; fixed beads are never bonded
to each other. Every lattice site has exactly two bonds going down (or, for a horizontal bond,
to the right), so the number of contacts is exactly 2 x (number of free beads) and the contact
matrix M is square (except for ``kagome_horizontal_open``, hyperstatic by ``2 rows - 1``).

The paper adds floors to its lattices as in its Fig. AddFloor: a horizontal layer of a doubly
periodic lattice becomes the top of the pack and, at the same time, the floor the bottom row
rests on. The fixed floor here is that construction with the floor beads as separate copies
(independently perturbed) of a layer of the same type as the top layer (exactly so for the
kagome_horizontal lattice, and for the others when ``rows`` is even).

Coordination Z (contacts per bead, fixed floor beads counted as neighbours):

========================  =====  ===========  ===========================  ===========
kind                      bulk   bottom row   top surface                  floor beads
========================  =====  ===========  ===========================  ===========
diagonal                  4      4            2 (top row)                  2
kagome_horizontal         4      4 (line)     2 (top inter-line layer)     2
kagome_vertical           4      4 (struts)   3 (top struts), 2 (top       1 (struts),
                                              in-between beads)            2 (others)
========================  =====  ===========  ===========================  ===========

Null modes found with dense SVD rank checks on small lattices (see ``tests/test_lattices.py``);
``info["null_modes_beta0"]`` states them for the built lattice:

* diagonal: M has full rank at beta = 0 (it is block-triangular row by row: the two downward
  bonds of each bead are independent) and at beta > 0.
* kagome_horizontal at beta = 0: nullity = rows. Each periodic horizontal line of bonds carries a
  state of self-stress (uniform tension along the ring) and, M being square, there is one floppy
  mode per line as well. Positional disorder (beta > 0) removes them: full rank.
* kagome_vertical: M has full rank at beta = 0 and at beta > 0. Its straight lines of bonds
  (the struts and the lines at 60 degrees) all run from the floor to the free top, so none
  closes on itself and none can hold a self-stress.

Conditioning (dense SVD, ``sigma_min / sigma_max`` of M, beta = 0.2, N = 2340, seeds 1 and 2):
diagonal 5.8e-4; kagome_vertical 1.9e-6 and 8.5e-6; kagome_horizontal 5.0e-10 and 1.4e-9. The
near-null pair of the horizontal-bond kagome lattice is a floppy mode localised at the free top
and a self-stress localised at the floor; ``sigma_min`` falls roughly exponentially with the
height of the pack, with large scatter between realisations (15 columns, seed 1: 8e-5, 3e-7,
2.5e-9 at 6, 12, 18 rows; 8 columns: 9e-7 at 12 rows, 2e-5 at 14) and faster for larger beta
(beta = 0.5: below 1e-16, i.e. numerically singular, from 12 rows). A unit point force on the
top bead of the N = 2340, beta = 0.2 pack gives contact forces up to ~2e6 (SuperLU residual
2e-9). Putting the straight lines on top instead (a line layer at the top, resting the bottom
in-between layer on a fixed line) changes none of this. Solvers must check residuals.

Closed lines and the open-line variant ``"kagome_horizontal_open"``
----------------------------------------------------------------
Mechanism (issue 11). Solving M f = F from the free top down, M of the horizontal-bond kagome
lattice is block-triangular: each periodic horizontal line of n beads is one block, and going
round the ring its force balance closes with the factor ``1 - prod_j a_j`` (``a_j`` set by the
kink geometry at bead j). With disorder the product is a random multiplicative walk: at
beta = 0.2 a load is amplified by a median factor ~1.7 per line on its way down and sigma_min /
sigma_max of M falls roughly exponentially with the height (1e-3.4 at 4 rows, 1e-10 at 30).
The forces are then heavy-tailed across realisations: the per-realisation magnitudes
``sum |G_y| dx`` at depth 5 have a Hill tail exponent of about 1 (issue 11: ~0.8 over 450-1,800
realisations; here 1.33 +- 0.40, k = 11, over 6 packs x 20 forcings, the top 1 % carrying 16 %
of the total, max |f| up to 7e7 and median 2e5 per unit force), so the mean profile is ruled by a
few realisations and its "cones" sit at 65-78 degrees (here the per-depth angles jump between 26
and 68 degrees), while the bin-wise median shows cones at 27-31 degrees (here 29.4 +- 2.9 from
depths 3-12). The floor is not the
cause: the forces in the top rows are the same (to 1e-10) on a floor cut from a doubly periodic
lattice.

``"kagome_horizontal_open"`` opens every line: its first bead (x = 0 at beta = 0) is fixed,
i.e. pinned to the ground like a wall post, so no closed ring of free beads remains. Counting:
``N_free = 3 rows columns - rows`` and ``n = 6 rows columns - 1`` contacts (the bottom pinned
bead's bond to its floor bead joins two fixed beads and is dropped), so M (2 N_free x n) has
``2 rows - 1`` more columns than rows; it has full row rank (tested), every load is balanceable
and the forces are the min-norm solution (the paper's choice for hyperstatic M). The pinned
column is a rigid wall: forcings are restricted to the middle half of the width away from it,
``info["forcing_x_range"] = (W/4, 3W/4)``, which keeps 30-degree cones off the wall to depth
~22 on the paper's 52-wide pack. Measured (beta = 0.2, N = 2340, 20 packs x 20 forcings, bins
0.5): phi = 29.3 +- 1.3 (mean profile, depth 5), 30.9 +- 1.3 (median profile), 29.86 +- 0.27
from the peaks at depths 3-12 (chi2/dof 0.18; per depth 28.7-30.3), paper 30 +- 3; Hill tail
exponent 3.05 +- 0.68 (k = 20), top 1 % of realisations carry 6 % of sum |G|; max |f| <= 15.5
(median 2.0) per unit force.

Units: lengths in mean bead diameters (bond length 1, radii 0.5, so ``2 * mean(radii) == 1``).
"""

from __future__ import annotations

import dataclasses
import math
import numbers

import numpy as np
from scipy.spatial import cKDTree

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork, minimum_image
from isostatic.seeding import as_generator

__all__ = ["LATTICE_KINDS", "lattice", "lattice_shape"]

RADIUS = 0.5
"""Bead radius (mean diameters): all beads are equal, so the mean diameter is exactly 1."""

_SQRT2 = math.sqrt(2.0)
_SQRT3 = math.sqrt(3.0)


@dataclasses.dataclass(frozen=True)
class _Geometry:
    row_height: float  # height of one row (mean diameters)
    column_width: float  # width of one column (mean diameters)
    beads_per_cell: int  # free beads per (row, column)
    min_columns: int  # fewest columns for which no two bonds join the same pair of beads
    null_modes_beta0: str
    conditioning: str  # measured sigma_min / sigma_max of M at beta = 0.2, N = 2340


_GEOMETRY = {
    "diagonal": _Geometry(
        row_height=1.0 / _SQRT2,
        column_width=_SQRT2,
        beads_per_cell=1,
        min_columns=2,
        null_modes_beta0="none: M is square and of full rank (block-triangular by rows)",
        conditioning="well conditioned: sigma_min/sigma_max ~ 6e-4 at beta=0.2, N=2340",
    ),
    "kagome_horizontal": _Geometry(
        row_height=_SQRT3,
        column_width=2.0,
        beads_per_cell=3,
        min_columns=2,
        null_modes_beta0=(
            "nullity = rows: one state of self-stress (uniform tension) on each periodic "
            "horizontal line of bonds, and as many floppy modes; removed by beta > 0"
        ),
        conditioning=(
            "ill conditioned at beta > 0: sigma_min/sigma_max ~ 1e-9 at beta=0.2, N=2340 "
            "(floppy mode at the top, self-stress at the floor, exponential in height; "
            "numerically singular for beta=0.5 from 12 rows); check residuals"
        ),
    ),
    "kagome_horizontal_open": _Geometry(
        row_height=_SQRT3,
        column_width=2.0,
        beads_per_cell=3,
        min_columns=2,
        null_modes_beta0=(
            "no floppy mode; 2 rows - 1 states of self-stress (hyperstatic: one bead per line "
            "pinned), min-norm forces"
        ),
        conditioning=(
            "open lines: no closed ring amplifies a load; min-norm forces, max |f| <= ~20 at "
            "beta=0.2, N=2340 (see the module docstring)"
        ),
    ),
    "kagome_vertical": _Geometry(
        row_height=1.0,
        column_width=2.0 * _SQRT3,
        beads_per_cell=3,
        min_columns=1,
        null_modes_beta0=(
            "none: M is square and of full rank (every straight line of bonds runs from the "
            "floor to the free top, so none holds a self-stress)"
        ),
        conditioning="sigma_min/sigma_max ~ 2e-6..9e-6 at beta=0.2, N=2340",
    ),
}

LATTICE_KINDS = tuple(_GEOMETRY)
"""The accepted values of ``kind``."""


# ---------------------------------------------------------------------------- sizing
def _check_count(name: str, value: object, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}; got {value!r}")
    if value < minimum:
        raise InvalidArgumentError(f"{name} must be an integer >= {minimum}; got {value!r}")
    return int(value)


def _check_kind(kind: object) -> _Geometry:
    if not isinstance(kind, str) or kind not in _GEOMETRY:
        raise InvalidArgumentError(f"kind must be one of {list(LATTICE_KINDS)}; got {kind!r}")
    return _GEOMETRY[kind]


def lattice_shape(kind: str, n_beads: int) -> tuple[int, int]:
    """Rows and columns giving about ``n_beads`` free beads in a roughly square pack.

    Rule: with row height h, column width w and b free beads per (row, column),
    ``columns = max(min_columns, round(sqrt(n_beads h / (b w))))`` makes the pack as wide as it
    is high, then ``rows = max(1, round(n_beads / (b columns)))``. The actual number of free beads
    is ``b * rows * columns``. For ``n_beads = 2340`` (the paper's size) both kagome
    orientations come out exactly: 30 rows x 26 columns (horizontal bonds, 52 x 51.96) and
    52 rows x 15 columns (vertical bonds, 51.96 x 52).

    Parameters
    ----------
    kind : str
        One of :data:`LATTICE_KINDS`.
    n_beads : int
        Target number of free beads, >= 1.

    Returns
    -------
    (rows, columns) : tuple of int
    """
    geom = _check_kind(kind)
    n_beads = _check_count("n_beads", n_beads, 1)
    ratio = geom.row_height / (geom.beads_per_cell * geom.column_width)
    columns = max(geom.min_columns, round(math.sqrt(n_beads * ratio)))
    rows = max(1, round(n_beads / (geom.beads_per_cell * columns)))
    return rows, columns


# ---------------------------------------------------------------------------- sites
def _sites(kind: str, rows: int, columns: int) -> tuple[np.ndarray, np.ndarray, float]:
    """Ideal free sites (row by row, left to right), candidate floor sites, box width."""
    if kind == "diagonal":
        width = columns * _SQRT2
        c = np.arange(columns)
        free = [
            np.column_stack([(c + 0.5 * (r % 2)) * _SQRT2, np.full(columns, r / _SQRT2)])
            for r in range(rows)
        ]
        floor = np.column_stack([(c + 0.5) * _SQRT2, np.full(columns, -1.0 / _SQRT2)])
    elif kind in ("kagome_horizontal", "kagome_horizontal_open"):
        width = 2.0 * columns
        j = np.arange(2 * columns, dtype=np.float64)
        m = np.arange(columns)
        free = []
        for k in range(rows):
            y = k * _SQRT3
            free.append(np.column_stack([j, np.full(j.size, y)]))
            x_mid = np.mod(2.0 * m + k + 0.5, width)
            free.append(np.column_stack([x_mid, np.full(columns, y + 0.5 * _SQRT3)]))
        floor = np.column_stack([np.mod(2.0 * m - 0.5, width), np.full(columns, -0.5 * _SQRT3)])
    elif kind == "kagome_vertical":
        width = 2.0 * _SQRT3 * columns
        s = np.arange(2 * columns)
        strut_x = s * _SQRT3
        free = []
        for k in range(rows):
            free.append(np.column_stack([strut_x, np.full(s.size, float(k))]))
            # In-between column s holds beads at y = 1/2 + (s mod 2) + 2m: the parity
            # alternates so that every strut bead has one in-between neighbour above and one
            # below.
            mid = s[s % 2 == k % 2]
            free.append(np.column_stack([(mid + 0.5) * _SQRT3, np.full(mid.size, k + 0.5)]))
        mid = s[s % 2 == 1]
        floor = np.vstack(
            [
                np.column_stack([strut_x, np.full(s.size, -1.0)]),
                np.column_stack([(mid + 0.5) * _SQRT3, np.full(mid.size, -0.5)]),
            ]
        )
    else:  # pragma: no cover - kind is validated before
        raise AssertionError(kind)
    return np.vstack(free), floor, width


def _bonds(points: np.ndarray, width: float) -> np.ndarray:
    """All pairs at distance 1 (minimum image in x), shape (n, 2), sorted rows ``i < j``."""
    y0 = points[:, 1].min()
    span = points[:, 1].max() - y0
    shifted = np.column_stack([np.mod(points[:, 0], width), points[:, 1] - y0])
    # A y "period" far beyond the pack keeps the tree from wrapping in y.
    tree = cKDTree(shifted, boxsize=[width, 2.0 * span + 4.0])
    pairs = tree.query_pairs(1.0 + 1e-9, output_type="ndarray")
    d = minimum_image(points[pairs[:, 1]] - points[pairs[:, 0]], (width, 1.0), (True, False))
    length = np.hypot(d[:, 0], d[:, 1])
    # Lattice sites are never closer than a bond length; anything else is a construction bug.
    if np.any(np.abs(length - 1.0) > 1e-9):  # pragma: no cover
        raise AssertionError("lattice sites closer than one bond length")
    pairs = np.sort(pairs, axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


# ---------------------------------------------------------------------------- builder
def _lattice_size(kind, geom, n_beads, rows, columns) -> tuple[int, int, str]:
    """Rows, columns and the sizing rule (``"n_beads"`` or ``"rows/columns"``) of a lattice."""
    if n_beads is not None:
        if rows is not None or columns is not None:
            raise InvalidArgumentError(
                "give either n_beads or both rows and columns, not both; got "
                f"n_beads={n_beads!r}, rows={rows!r}, columns={columns!r}"
            )
        rows, columns = lattice_shape(kind, n_beads)
        sizing = "n_beads"
    else:
        if rows is None or columns is None:
            raise InvalidArgumentError(
                "give either n_beads or both rows and columns; got "
                f"n_beads=None, rows={rows!r}, columns={columns!r}"
            )
        rows = _check_count("rows", rows, 1)
        columns = _check_count(f"columns (for kind={kind!r})", columns, geom.min_columns)
        sizing = "rows/columns"
    return rows, columns, sizing


def _bonded_sites(kind: str, rows: int, columns: int):
    """Sites and bonds of a perfect lattice: free beads first, then the floor sites in use.

    Returns ``(points (N, 2), pairs (2 n_free, 2), fixed (N,), n_free, pinned, width)``; for
    ``kagome_horizontal_open`` the pinned first bead of every horizontal line is fixed too.
    """
    free, floor, width = _sites(kind, rows, columns)
    n_free = free.shape[0]
    points = np.vstack([free, floor])
    pairs = _bonds(points, width)
    is_free = np.arange(points.shape[0]) < n_free
    pairs = pairs[is_free[pairs[:, 0]] | is_free[pairs[:, 1]]]
    # Keep only the floor sites that hold up a free bead.
    used_floor = np.unique(pairs[pairs >= n_free])
    keep = np.concatenate([np.arange(n_free), used_floor])
    new_index = np.full(points.shape[0], -1, dtype=np.int64)
    new_index[keep] = np.arange(keep.size)
    pairs = new_index[pairs]
    points = points[keep]
    n_total = points.shape[0]
    fixed = np.arange(n_total) >= n_free
    if pairs.shape[0] != 2 * n_free:  # pragma: no cover - guaranteed by the lattice geometry
        raise AssertionError(f"{pairs.shape[0]} bonds for {n_free} free beads")
    pinned = np.zeros(0, dtype=np.int64)
    if kind == "kagome_horizontal_open":
        # Open every periodic horizontal line: its first bead (x = 0 at beta = 0) becomes a
        # fixed bead, anchored to the floor like a wall post. A bond between two fixed beads
        # carries nothing and is dropped (the bottom line's pinned bead on its floor bead).
        pinned = np.arange(rows, dtype=np.int64) * (3 * columns)
        fixed[pinned] = True
        pairs = pairs[~fixed[pairs].all(axis=1)]
        n_free -= rows

    return points, pairs, fixed, n_free, pinned, width


def _lattice_info(kind, geom, *, rows, columns, sizing, n_beads, n_free, n_total, beta, seed,
                  perturb_fixed, pinned, width) -> dict:  # fmt: skip
    """``info`` of a lattice (see :func:`lattice`)."""
    return {
        "builder": "lattice",
        "kind": kind,
        "rows": rows,
        "columns": columns,
        "sizing": sizing,
        "n_beads_requested": n_beads,
        "n_free": int(n_free),
        "n_fixed": int(n_total - n_free),
        "beta": beta,
        "seed": None if seed is None else repr(seed),
        "perturb_fixed": bool(perturb_fixed),
        "bond_length": 1.0,
        "null_modes_beta0": geom.null_modes_beta0,
        "conditioning": geom.conditioning,
        "pinned_beads": pinned.tolist(),
        # Forcings far from the pinned column keep the cones off it to ~depth 20 at 30 deg.
        "forcing_x_range": (0.25 * width, 0.75 * width) if pinned.size else None,
    }


def _check_images(network: ContactNetwork, ideal, noise, beta, columns) -> None:
    """Refuse a disorder that moves a bond onto another periodic image (``ideal``: bonds at 0)."""
    pairs, width = network.contacts, network.box[0]
    # The network reads bonds by minimum image; a displacement comparable to half the box
    # would silently turn a bond into its periodic neighbour.
    got = network.contact_vectors()
    expected = ideal + (noise[pairs[:, 1]] - noise[pairs[:, 0]])
    if not np.allclose(got, expected, rtol=0.0, atol=1e-9):
        raise InvalidArgumentError(
            f"beta={beta!r} is too large for a box {width:.4g} wide (columns={columns}): "
            "a perturbed bond would be read across the wrong periodic image"
        )


def lattice(
    kind: str,
    n_beads: int | None = None,
    beta: float = 0.0,
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    *,
    rows: int | None = None,
    columns: int | None = None,
    perturb_fixed: bool = True,
) -> ContactNetwork:
    """An isostatic lattice on a fixed floor, periodic in x, with Gaussian disorder.

    Parameters
    ----------
    kind : {"diagonal", "kagome_horizontal", "kagome_vertical"}
        Lattice (see the module docstring for rows, columns and coordination).
    n_beads : int, optional
        Approximate number of free beads; rows and columns follow :func:`lattice_shape`.
        Give either ``n_beads`` or both ``rows`` and ``columns``.
    beta : float, default 0
        Disorder: each bead's x and y move by independent normal deviates of standard
        deviation ``beta * R`` with ``R = 0.5`` the bead radius. ``beta = 0`` gives the
        perfect lattice. Overlaps are ignored, as in the paper: the contacts stay the bonds.
    seed : int, SeedSequence or Generator, optional
        Source of the displacements (through :func:`~isostatic.seeding.as_generator`).
        Required when ``beta > 0``; unused (no draws) when ``beta == 0``.
    rows, columns : int, optional
        Size in rows and columns (keyword only). ``columns >= 2`` for the diagonal and
        horizontal-bond kagome lattices (a narrower periodic box would bond a pair of beads
        twice), ``>= 1`` for the vertical-bond kagome lattice.
    perturb_fixed : bool, default True
        Whether the floor beads are displaced too (the paper perturbs "each bead"). The
        displacements of the free beads are the same either way.

    Returns
    -------
    ContactNetwork
        Free beads first (row by row, bottom to top, left to right), then the floor beads
        (``fixed=True``). Contacts are sorted pairs ``(i, j)``, ``i < j``; there are exactly
        ``2 * n_free`` of them. ``periodic = (True, False)``; ``box = (width, height)`` with
        width a whole number of columns and height the top bead centres' height above the
        floor-bead centres plus one radius (at beta = 0; y is not periodic). The floor-bead
        centres sit at y = 0 at beta = 0. ``info`` records builder, kind, rows, columns,
        n_free, n_fixed, beta, seed, perturb_fixed, the sizing rule used and
        ``null_modes_beta0`` and ``conditioning`` (measured facts, see the module docstring).

    Raises
    ------
    ValueError
        For an unknown ``kind``, ``n_beads < 1``, ``beta < 0`` or non-finite, ``rows`` or
        ``columns`` below their minimum, sizing arguments given inconsistently, a missing seed
        when ``beta > 0``, or a ``beta`` so large that a perturbed bond would be read across the
        wrong periodic image.
    """
    geom = _check_kind(kind)
    if isinstance(beta, bool) or not isinstance(beta, numbers.Real) or not math.isfinite(beta):
        raise InvalidArgumentError(f"beta must be a finite real number >= 0; got {beta!r}")
    if beta < 0:
        raise InvalidArgumentError(f"beta must be >= 0; got {beta!r}")
    beta = float(beta)
    if not isinstance(perturb_fixed, (bool, np.bool_)):
        raise InvalidArgumentError(f"perturb_fixed must be True or False; got {perturb_fixed!r}")
    rows, columns, sizing = _lattice_size(kind, geom, n_beads, rows, columns)
    if beta > 0:
        if seed is None:
            raise InvalidArgumentError(
                f"seed is required when beta > 0 (beta={beta!r}); got seed=None"
            )
        rng = as_generator(seed)
    elif seed is not None:
        as_generator(seed)  # validate it even though no draw is made

    points, pairs, fixed, n_free, pinned, width = _bonded_sites(kind, rows, columns)
    n_total = points.shape[0]
    y_floor = points[fixed, 1].min()
    points[:, 1] -= y_floor
    height = float(points[:, 1].max()) + RADIUS
    ideal = minimum_image(points[pairs[:, 1]] - points[pairs[:, 0]], (width, 1.0), (True, False))

    if beta > 0:
        noise = rng.normal(0.0, beta * RADIUS, size=(n_total, 2))
        if not perturb_fixed:
            noise[fixed] = 0.0
        points = points + noise
    points[:, 0] = np.mod(points[:, 0], width)

    network = ContactNetwork(
        positions=points,
        radii=np.full(n_total, RADIUS),
        contacts=pairs,
        box=(width, height),
        periodic=(True, False),
        fixed=fixed,
        info=_lattice_info(
            kind,
            geom,
            rows=rows,
            columns=columns,
            sizing=sizing,
            n_beads=n_beads,
            n_free=n_free,
            n_total=n_total,
            beta=beta,
            seed=seed,
            perturb_fixed=perturb_fixed,
            pinned=pinned,
            width=width,
        ),
    )
    if beta > 0:
        _check_images(network, ideal, noise, beta, columns)
    return network
