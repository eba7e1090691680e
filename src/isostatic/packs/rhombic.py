"""Rhombic isostatic lattices: the diagonal lattice with its bond angle as a parameter.

Every free bead rests on two beads of the row below, its two bonds making the angle ``theta``
with the vertical (``theta = 45`` degrees is :func:`isostatic.packs.lattices.lattice`'s
``"diagonal"`` kind). The lattice is the diagonal one stretched affinely: x by
``sqrt(2) sin(theta)`` and y by ``sqrt(2) cos(theta)``, so the bonds keep length 1 (one mean bead
diameter, radii 0.5), the contact list is the same and M stays square and of full rank (block
triangular row by row). Gaussian disorder ``beta * R`` is then added to every bead, as for the
other lattices.

Why: the paper's claim that the light-cone angle phi is set by the preferred contact angle
``<theta>`` needs packs whose ``<theta>`` can be moved on purpose over a wide range; for this
lattice ``<theta> = theta`` (to the disorder) and the ideal lattice carries a point load down its
two bond lines, so ``phi = theta`` exactly at ``beta = 0``.

This is a bond network, not a pack of hard disks: outside 30-60 degrees, beads that are not bonded
overlap (same-row neighbours are ``2 sin(theta)`` apart, beads two rows apart ``2 cos(theta)``).
As for the disordered lattices of the paper, overlaps are ignored: the contacts stay the bonds.
"""

from __future__ import annotations

import math
import numbers

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork
from isostatic.packs.lattices import RADIUS, lattice
from isostatic.seeding import as_generator

__all__ = ["RHOMBIC_ANGLE_RANGE", "rhombic_lattice", "rhombic_shape"]

#: Bond angles (degrees from the vertical) the builder accepts. Near 0 the rows are one bond
#: apart and a column is thinner than the disorder; near 90 the rows collapse onto each other.
RHOMBIC_ANGLE_RANGE = (10.0, 80.0)


def _check_angle(bond_angle: object) -> float:
    lo, hi = RHOMBIC_ANGLE_RANGE
    if isinstance(bond_angle, bool) or not isinstance(bond_angle, numbers.Real):
        raise InvalidArgumentError(f"bond_angle must be a number in degrees; got {bond_angle!r}")
    if not (lo <= float(bond_angle) <= hi):
        raise InvalidArgumentError(
            f"bond_angle must lie in [{lo:g}, {hi:g}] degrees; got bond_angle={bond_angle!r}"
        )
    return float(bond_angle)


def rhombic_shape(bond_angle: float, n_beads: int, width: float | None = None) -> tuple[int, int]:
    """Rows and columns giving about ``n_beads`` free beads.

    Without ``width`` the pack is roughly square:
    ``columns = max(2, round(sqrt(n_beads cos(theta) / (2 sin(theta)))))`` (row height
    ``cos(theta)``, column width ``2 sin(theta)``, one bead per row and column). With ``width``,
    ``columns = max(2, ceil(width / (2 sin(theta))))``: at large angles a cone reaches
    ``depth tan(theta)`` sideways and must stay inside half the periodic box. Then
    ``rows = max(1, round(n_beads / columns))``; the pack holds ``rows * columns`` free beads.

    Parameters
    ----------
    bond_angle : float
        Bond angle with the vertical, degrees, in :data:`RHOMBIC_ANGLE_RANGE`.
    n_beads : int
        Target number of free beads (>= 1).
    width : float, optional
        Smallest box width (mean diameters).

    Returns
    -------
    (rows, columns) : tuple of int
    """
    t = math.radians(_check_angle(bond_angle))
    if isinstance(n_beads, bool) or not isinstance(n_beads, numbers.Integral) or n_beads < 1:
        raise InvalidArgumentError(f"n_beads must be an integer >= 1; got {n_beads!r}")
    if width is not None:
        if not (isinstance(width, numbers.Real) and math.isfinite(width) and width > 0):
            raise InvalidArgumentError(f"width must be a positive number; got width={width!r}")
        columns = max(2, math.ceil(float(width) / (2.0 * math.sin(t))))
        return max(1, round(n_beads / columns)), columns
    columns = max(2, round(math.sqrt(n_beads * math.cos(t) / (2.0 * math.sin(t)))))
    return max(1, round(n_beads / columns)), columns


def rhombic_lattice(
    bond_angle: float,
    n_beads: int,
    beta: float = 0.0,
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    *,
    width: float | None = None,
) -> ContactNetwork:
    """A rhombic isostatic lattice on a fixed floor, periodic in x, with Gaussian disorder.

    Parameters
    ----------
    bond_angle : float
        Angle of every bond with the vertical at ``beta = 0`` (degrees), in
        :data:`RHOMBIC_ANGLE_RANGE`.
    n_beads : int
        Approximate number of free beads (:func:`rhombic_shape`).
    beta : float, default 0
        Each bead's x and y move by independent normal deviates of standard deviation
        ``beta * R``, ``R = 0.5``.
    seed : int, SeedSequence or Generator, optional
        Source of the displacements; required when ``beta > 0``.
    width : float, optional
        Smallest box width (:func:`rhombic_shape`); default a roughly square pack.

    Returns
    -------
    ContactNetwork
        As :func:`~isostatic.packs.lattices.lattice` (free beads row by row, then the floor
        beads, ``2 * n_free`` contacts, periodic in x); ``info["builder"] = "rhombic_lattice"``
        and ``info["bond_angle"]`` the angle in degrees.

    Raises
    ------
    InvalidArgumentError
        A bond angle outside the range, a bad size, ``beta < 0`` or a missing seed for
        ``beta > 0``.
    """
    theta = _check_angle(bond_angle)
    rows, columns = rhombic_shape(theta, n_beads, width)
    if isinstance(beta, bool) or not isinstance(beta, numbers.Real) or not beta >= 0:
        raise InvalidArgumentError(f"beta must be a finite number >= 0; got beta={beta!r}")
    if beta > 0 and seed is None:
        raise InvalidArgumentError(f"seed is required when beta > 0 (beta={beta!r})")
    ideal = lattice("diagonal", rows=rows, columns=columns)
    t = math.radians(theta)
    stretch = np.array([math.sqrt(2.0) * math.sin(t), math.sqrt(2.0) * math.cos(t)])
    points = ideal.positions * stretch
    width = float(ideal.box[0] * stretch[0])
    height = float(points[:, 1].max() + RADIUS)
    noise = np.zeros_like(points)
    if beta > 0:
        noise = as_generator(seed).normal(0.0, beta * RADIUS, size=points.shape)
        points = points + noise
    points[:, 0] = np.mod(points[:, 0], width)
    info = dict(ideal.info)
    info.update(
        builder="rhombic_lattice",
        kind="rhombic",
        bond_angle=theta,
        beta=float(beta),
        seed=None if seed is None else repr(seed),
        n_beads_requested=int(n_beads),
    )
    network = ContactNetwork(
        positions=points,
        radii=ideal.radii,
        contacts=ideal.contacts,
        box=(width, height),
        periodic=(True, False),
        fixed=ideal.fixed,
        info=info,
    )
    # The network reads bonds by minimum image: a displacement comparable to half the box width
    # would silently turn a bond into one to the periodic neighbour.
    c = ideal.contacts
    expected = ideal.contact_vectors() * stretch + (noise[c[:, 1]] - noise[c[:, 0]])
    if not np.allclose(network.contact_vectors(), expected, rtol=0.0, atol=1e-9):
        raise InvalidArgumentError(
            f"beta={beta!r} is too large for bond_angle={theta:g} and {columns} columns: a "
            "perturbed bond would be read across the wrong periodic image"
        )
    return network
