"""Pack builders: each returns a :class:`~isostatic.network.ContactNetwork` with its build
metadata in ``info``.

- :func:`sequential`: sequential deposition onto a bumpy fixed floor (paper Sec. III).
- :func:`jammed`: isotropic packs jammed by the O'Hern protocol, rattlers removed (Sec. IV.A).
- :func:`lattice`: diagonal and kagome isostatic lattices with Gaussian disorder (Sec. VI).
"""

from .jammed import jammed
from .lattices import LATTICE_KINDS, lattice, lattice_shape
from .sequential import minimum_width, sequential

__all__ = ["LATTICE_KINDS", "jammed", "lattice", "lattice_shape", "minimum_width", "sequential"]
