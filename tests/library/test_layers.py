"""The library layer stays light and free of workflow machinery (issue 10)."""

import subprocess
import sys

HEAVY = ("numba", "dask", "distributed", "zarr", "matplotlib", "snakemake")
# scipy.stats alone took half of `import isostatic` (~1 s of 2 s); these load on first use.
LAZY_SCIPY = ("scipy.stats", "scipy.optimize", "scipy.spatial")


def test_import_isostatic_loads_no_heavy_package():
    code = (
        "import sys, isostatic\n"
        f"print(','.join(m for m in {HEAVY + LAZY_SCIPY!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_builders_load_on_first_use():
    code = (
        "import sys, isostatic\n"
        "assert 'numba' not in sys.modules\n"
        "f = isostatic.sequential\n"
        "assert 'numba' in sys.modules and callable(f)\n"
        "from isostatic.packs import jammed, sequential\n"
        "assert callable(jammed) and callable(sequential)\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_public_api_names_the_physics():
    import isostatic

    for name in (
        "floor_cut",
        "hard_ceiling",
        "effective_moduli",
        "null_space_statistics",
        "anneal_floor",
        "cluster_force",
        "light_cone_angle",
        "noise_function",
        "coarse_grained_stress",
        "density_of_states",
    ):
        assert name in isostatic.__all__ and callable(getattr(isostatic, name))
