"""Pack builders and pack transformations; every builder returns a ContactNetwork with its build
metadata in ``info``.

- :func:`sequential`: sequential deposition on a bumpy floor (paper Sec. III).
- :func:`jammed`: isotropic packs jammed by the O'Hern protocol to the isostatic count (Sec. IV.A).
- :func:`lattice`: diagonal and kagome isostatic lattices with Gaussian disorder (Sec. VI).
- :func:`nearest_neighbour_contacts`: hyperstatic comparison packs (Sec. V).
- :func:`periodic_triangular_lattice`: a perfect triangular lattice (closed-form moduli).

Importing this subpackage imports numba (the builders' kernels); ``import isostatic`` does not
import it until a builder is asked for (``isostatic.sequential``, ``isostatic.packs``).
"""

from isostatic.packs.hyperstatic import nearest_neighbour_contacts
from isostatic.packs.jammed import jammed
from isostatic.packs.lattices import LATTICE_KINDS, lattice, lattice_shape
from isostatic.packs.sequential import minimum_width, sequential
from isostatic.packs.triangular import periodic_triangular_lattice

__all__ = [
    "LATTICE_KINDS",
    "jammed",
    "lattice",
    "lattice_shape",
    "minimum_width",
    "nearest_neighbour_contacts",
    "periodic_triangular_lattice",
    "sequential",
]
