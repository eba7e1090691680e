"""Import a copy of a package module from a file path, for A/B benchmarks of module variants.

    from _module_under_test import load_module   # in a script run as python benchmarks/x.py
    jm = load_module("/tmp/jam/v7.py")           # a variant of isostatic/packs/jammed.py
"""

import importlib.util
import sys


def load_module(path, name="jm_under_test"):
    """The module at ``path`` imported as ``name`` (registered in ``sys.modules``: numba's
    cache re-imports a module by name)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module
