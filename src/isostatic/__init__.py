"""isostatic: force propagation in isostatic granular packs.

The public API is re-exported here; see the README for the conventions (lengths in mean bead
diameters, forces per unit applied force, f > 0 compressive).
"""

from . import packs
from .angles import (
    angle_distribution,
    contact_angles,
    contact_angles_from_beads,
    mean_contact_angle,
    mean_downward_angle,
    size_resolved_angle_distribution,
)
from .cluster import ClusterForce, cluster_force
from .errors import (
    ConfigError,
    ConvergenceError,
    ForceBalanceError,
    InconsistentLoadError,
    IsostaticError,
    NetworkValidationError,
    RankDeterminationError,
)
from .forces import ForceSolution, ForceSolver, factorize, solve_forces
from .network import ContactNetwork, minimum_image
from .rank import (
    RANK_RTOL,
    RankAnalysis,
    floppy_mode_count,
    null_space_dimension,
    rank_analysis,
)
from .response import (
    DepthProfile,
    LightCone,
    NoiseFunction,
    average_profiles,
    depth_profile,
    light_cone_angle,
    noise_function,
    response_vectors,
)
from .rigidity import applied_vector, bead_rows, contact_matrix, dynamical_matrix
from .spectrum import DensityOfStates, density_of_states
from .stress import coarse_grained_stress, region_average_stress

__version__ = "0.1.0"

__all__ = [
    "RANK_RTOL",
    "ClusterForce",
    "ConfigError",
    "ContactNetwork",
    "ConvergenceError",
    "DensityOfStates",
    "DepthProfile",
    "ForceBalanceError",
    "ForceSolution",
    "ForceSolver",
    "InconsistentLoadError",
    "IsostaticError",
    "LightCone",
    "NetworkValidationError",
    "NoiseFunction",
    "RankAnalysis",
    "RankDeterminationError",
    "__version__",
    "angle_distribution",
    "applied_vector",
    "average_profiles",
    "bead_rows",
    "cluster_force",
    "coarse_grained_stress",
    "contact_angles",
    "contact_angles_from_beads",
    "contact_matrix",
    "density_of_states",
    "depth_profile",
    "dynamical_matrix",
    "factorize",
    "floppy_mode_count",
    "light_cone_angle",
    "mean_contact_angle",
    "mean_downward_angle",
    "minimum_image",
    "noise_function",
    "null_space_dimension",
    "packs",
    "rank_analysis",
    "region_average_stress",
    "response_vectors",
    "size_resolved_angle_distribution",
    "solve_forces",
]
