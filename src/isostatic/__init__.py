"""isostatic: force propagation in isostatic granular packs.

The public API is re-exported here; see the README for the conventions (lengths in mean bead
diameters, forces per unit applied force, f > 0 compressive).
"""

from .errors import (
    ConfigError,
    ConvergenceError,
    ForceBalanceError,
    InconsistentLoadError,
    IsostaticError,
    NetworkValidationError,
    RankDeterminationError,
)
from .network import ContactNetwork, minimum_image
from .rigidity import applied_vector, bead_rows, contact_matrix, dynamical_matrix

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "ContactNetwork",
    "ConvergenceError",
    "ForceBalanceError",
    "InconsistentLoadError",
    "IsostaticError",
    "NetworkValidationError",
    "RankDeterminationError",
    "__version__",
    "applied_vector",
    "bead_rows",
    "contact_matrix",
    "dynamical_matrix",
    "minimum_image",
]
