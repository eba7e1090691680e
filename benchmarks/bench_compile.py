"""First-call time of the pack builders' numba kernels with an empty cache (issue 29).

Run as ``taskset -c 1 python benchmarks/bench_compile.py [REPEATS]`` (benchmarks/README.md,
"Kernel compile time"). Each repeat starts a fresh process per kernel with its own empty numba
cache (``XDG_CACHE_HOME`` in a temporary directory) and prints the seconds of the kernel's first
call on a small input, which is almost all compilation: what a fresh install pays once, in its
first build job that needs the kernel.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile

_FIRST_CALL = {
    "FIRE": (
        "import numpy as np\n"
        "from isostatic.packs import _fire\n"
        "x = np.random.default_rng(0).uniform(0, 10, (64, 2))\n"
        "_fire.fire_minimise(x, np.full(64, 0.5), 10.0, 1e-10, 0.05, 0.3, 1000, 0.1)\n"
    ),
    "deposition": (
        "import importlib\n"
        "importlib.import_module('isostatic.packs.sequential').sequential(64, 8.0, 1.4, seed=0)\n"
    ),
}
_TIMED = "import time\nt = time.perf_counter()\n{body}print(round(time.perf_counter() - t, 2))\n"


def first_call_seconds(kernel: str) -> float:
    """Seconds of one kernel's first call in a fresh process with an empty numba cache."""
    with tempfile.TemporaryDirectory(prefix="compile_") as cache:
        env = {**os.environ, "XDG_CACHE_HOME": cache, "NUMBA_CACHE_DIR": ""}
        env.pop("NUMBA_CACHE_DIR")
        out = subprocess.run(
            [sys.executable, "-c", _TIMED.format(body=_FIRST_CALL[kernel])],
            env=env, capture_output=True, text=True, check=True,
        )  # fmt: skip
    return float(out.stdout.split()[-1])


if __name__ == "__main__":
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 3
    for kernel in _FIRST_CALL:
        times = [first_call_seconds(kernel) for _ in range(repeats)]
        print(f"{kernel}: first call {', '.join(f'{t:.2f}' for t in times)} s")
