"""isostatic: force propagation in isostatic granular packs (the physics library).

The public API is re-exported here; see the README for the conventions (lengths in mean bead
diameters, forces per unit applied force, f > 0 compressive, stress compression-positive).

Layout (each subpackage one subject; nothing here opens files, logs, or imports zarr, Dask or
matplotlib):

- :mod:`isostatic.network`: :class:`ContactNetwork`, the one data type.
- :mod:`isostatic.mechanics`: the contact matrix M, D = M M^T, force solvers, ranks and null
  spaces, cluster forces.
- :mod:`isostatic.observables`: what is measured on a solved network: responses G and depth
  profiles, light cones, the noise function, stress, contact angles, moduli, null-space
  statistics, the density of states.
- :mod:`isostatic.floors`: floor cuts, hard ceilings, floor paths, annealed floors.
- :mod:`isostatic.packs`: pack builders (sequential, jammed, lattices) and pack transformations.
- :mod:`isostatic.statistics`: small fitting helpers (power laws, exponentials, Poisson).

:mod:`isostatic.plotting` (figures) and :mod:`isostatic.workflow` (config, stores, jobs) sit on
top and are not imported here. ``import isostatic`` stays light (it imports neither NumPy, SciPy
nor numba): every public name is loaded from its submodule on first use (PEP 562), so
``from isostatic import solve_forces`` costs SciPy and ``isostatic.sequential`` costs numba, only
when asked for. The numba kernels cache their machine code in a user cache directory (see
:mod:`isostatic.packs._jit`), never in the source tree.
"""

import importlib
from importlib.metadata import version as _version
from typing import TYPE_CHECKING

from isostatic.errors import (
    ConfigError,
    ConvergenceError,
    ForceBalanceError,
    InconsistentLoadError,
    InvalidArgumentError,
    IsostaticError,
    NetworkValidationError,
    RankDeterminationError,
    SingularMatrixError,
)

if TYPE_CHECKING:  # what type checkers and IDEs see; at run time these load on first use
    from isostatic.floors.annealing import AnnealResult, FloorChoice, anneal_floor, choose_floor
    from isostatic.floors.cuts import (
        floor_cut,
        hard_ceiling,
        top_surface_beads,
        with_floor_and_ceiling,
    )
    from isostatic.floors.null_count import FloorNullCounter
    from isostatic.floors.paths import floor_from_path
    from isostatic.mechanics.cluster_forces import ClusterForce, cluster_force
    from isostatic.mechanics.matrices import (
        applied_vector,
        bead_rows,
        contact_matrix,
        dynamical_matrix,
    )
    from isostatic.mechanics.rank import (
        RANK_RTOL,
        RankAnalysis,
        floppy_mode_count,
        null_space_dimension,
        rank_analysis,
    )
    from isostatic.mechanics.solvers import ForceSolution, ForceSolver, factorize, solve_forces
    from isostatic.network import ContactNetwork, minimum_image
    from isostatic.observables.angles import (
        angle_distribution,
        contact_angles,
        contact_angles_from_beads,
        mean_contact_angle,
        mean_downward_angle,
        size_resolved_angle_distribution,
    )
    from isostatic.observables.elastic_strip import ElasticStrip, elastic_strip
    from isostatic.observables.light_cone import LightCone, light_cone_angle
    from isostatic.observables.moduli import Moduli, effective_moduli, ensemble_moduli
    from isostatic.observables.noise import NoiseFunction, noise_function
    from isostatic.observables.null_space import (
        FloorNullSpace,
        NullSpaceStatistics,
        floor_null_space,
        null_space_statistics,
    )
    from isostatic.observables.null_stress import (
        NullStressFit,
        fit_null_stress,
        sample_locations,
        stress_ratio_sample,
        zero_shear_branches,
    )
    from isostatic.observables.response import (
        DepthProfile,
        average_profiles,
        depth_profile,
        response_vectors,
    )
    from isostatic.observables.spectrum import DensityOfStates, density_of_states
    from isostatic.observables.stress import coarse_grained_stress, region_average_stress
    from isostatic.packs import jammed, lattice, nearest_neighbour_contacts, sequential
    from isostatic.packs.contact_swaps import swap_contacts
    from isostatic.statistics import PowerLawFit, fit_power_law

__version__ = _version("isostatic")  # single-sourced: pyproject.toml

#: Public names loaded on first use: submodule -> names (must match the TYPE_CHECKING block;
#: tests/test_packaging.py checks it).
_LAZY_NAMES: dict[str, tuple[str, ...]] = {
    "isostatic.floors.annealing": (
        "AnnealResult",
        "FloorChoice",
        "anneal_floor",
        "choose_floor",
    ),
    "isostatic.floors.cuts": (
        "floor_cut",
        "hard_ceiling",
        "top_surface_beads",
        "with_floor_and_ceiling",
    ),
    "isostatic.floors.null_count": ("FloorNullCounter",),
    "isostatic.floors.paths": ("floor_from_path",),
    "isostatic.mechanics.cluster_forces": (
        "ClusterForce",
        "cluster_force",
    ),
    "isostatic.mechanics.matrices": (
        "applied_vector",
        "bead_rows",
        "contact_matrix",
        "dynamical_matrix",
    ),
    "isostatic.mechanics.rank": (
        "RANK_RTOL",
        "RankAnalysis",
        "floppy_mode_count",
        "null_space_dimension",
        "rank_analysis",
    ),
    "isostatic.mechanics.solvers": (
        "ForceSolution",
        "ForceSolver",
        "factorize",
        "solve_forces",
    ),
    "isostatic.network": (
        "ContactNetwork",
        "minimum_image",
    ),
    "isostatic.observables.angles": (
        "angle_distribution",
        "contact_angles",
        "contact_angles_from_beads",
        "mean_contact_angle",
        "mean_downward_angle",
        "size_resolved_angle_distribution",
    ),
    "isostatic.observables.elastic_strip": (
        "ElasticStrip",
        "elastic_strip",
    ),
    "isostatic.observables.light_cone": (
        "LightCone",
        "light_cone_angle",
    ),
    "isostatic.observables.moduli": (
        "Moduli",
        "effective_moduli",
        "ensemble_moduli",
    ),
    "isostatic.observables.noise": (
        "NoiseFunction",
        "noise_function",
    ),
    "isostatic.observables.null_space": (
        "FloorNullSpace",
        "NullSpaceStatistics",
        "floor_null_space",
        "null_space_statistics",
    ),
    "isostatic.observables.null_stress": (
        "NullStressFit",
        "fit_null_stress",
        "sample_locations",
        "stress_ratio_sample",
        "zero_shear_branches",
    ),
    "isostatic.observables.response": (
        "DepthProfile",
        "average_profiles",
        "depth_profile",
        "response_vectors",
    ),
    "isostatic.observables.spectrum": (
        "DensityOfStates",
        "density_of_states",
    ),
    "isostatic.observables.stress": (
        "coarse_grained_stress",
        "region_average_stress",
    ),
    "isostatic.statistics": (
        "PowerLawFit",
        "fit_power_law",
    ),
    "isostatic.packs": (
        "jammed",
        "lattice",
        "nearest_neighbour_contacts",
        "sequential",
    ),
    "isostatic.packs.contact_swaps": ("swap_contacts",),
}
_LAZY: dict[str, str] = {name: module for module, names in _LAZY_NAMES.items() for name in names}
#: Library subpackages reachable as attributes (``isostatic.mechanics``) without an import.
_SUBMODULES = frozenset(
    {
        "floors",
        "forcing",
        "mechanics",
        "network",
        "observables",
        "packs",
        "resampling",
        "seeding",
        "statistics",
    }
)


def __getattr__(name: str):
    """Load a public name (or a library subpackage) from its submodule on first use."""
    if name in _SUBMODULES:
        value = importlib.import_module(f"isostatic.{name}")
    elif name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    else:
        raise AttributeError(f"module 'isostatic' has no attribute {name!r}")
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


__all__ = [
    "RANK_RTOL",
    "AnnealResult",
    "ClusterForce",
    "ConfigError",
    "ContactNetwork",
    "ConvergenceError",
    "DensityOfStates",
    "DepthProfile",
    "ElasticStrip",
    "FloorChoice",
    "FloorNullCounter",
    "FloorNullSpace",
    "ForceBalanceError",
    "ForceSolution",
    "ForceSolver",
    "InconsistentLoadError",
    "InvalidArgumentError",
    "IsostaticError",
    "LightCone",
    "Moduli",
    "NetworkValidationError",
    "NoiseFunction",
    "NullSpaceStatistics",
    "NullStressFit",
    "PowerLawFit",
    "RankAnalysis",
    "RankDeterminationError",
    "SingularMatrixError",
    "__version__",
    "angle_distribution",
    "anneal_floor",
    "applied_vector",
    "average_profiles",
    "bead_rows",
    "choose_floor",
    "cluster_force",
    "coarse_grained_stress",
    "contact_angles",
    "contact_angles_from_beads",
    "contact_matrix",
    "density_of_states",
    "depth_profile",
    "dynamical_matrix",
    "effective_moduli",
    "elastic_strip",
    "ensemble_moduli",
    "factorize",
    "fit_null_stress",
    "fit_power_law",
    "floor_cut",
    "floor_from_path",
    "floor_null_space",
    "floppy_mode_count",
    "hard_ceiling",
    "jammed",
    "lattice",
    "light_cone_angle",
    "mean_contact_angle",
    "mean_downward_angle",
    "minimum_image",
    "nearest_neighbour_contacts",
    "noise_function",
    "null_space_dimension",
    "null_space_statistics",
    "packs",
    "rank_analysis",
    "region_average_stress",
    "response_vectors",
    "sample_locations",
    "sequential",
    "size_resolved_angle_distribution",
    "solve_forces",
    "stress_ratio_sample",
    "swap_contacts",
    "top_surface_beads",
    "with_floor_and_ceiling",
    "zero_shear_branches",
]
