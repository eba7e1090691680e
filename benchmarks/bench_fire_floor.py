"""How far FIRE converges: the force floor of one version of the kernel (benchmarks/README.md).

Run as ``python benchmarks/bench_fire_floor.py FIRE_FILE [N] [PHI]`` with FIRE_FILE a copy of
``src/isostatic/packs/_fire.py`` at the commit under test (``git show c8eb648:src/isostatic/
packs/_fire.py > /tmp/fire_absolute.py`` for the kernel on absolute positions). Minimises one
random bidisperse-1.4 pack (mean diameter 1, ``default_rng(1)``) at packing fraction PHI
(default 0.86, well above jamming) with ``force_tol`` 1e-13, 1e-14, 1e-15 and 3e-16 and a budget
of 3 M FIRE steps, and prints one JSON row per tolerance: status (0 converged, 1 step budget,
2 stalled), steps, the kernel's max |F|, the residual recomputed from the returned absolute
positions, CPU seconds.
"""

import importlib.util
import json
import sys
import time

import numpy as np

spec = importlib.util.spec_from_file_location("fire_under_test", sys.argv[1])
fire = importlib.util.module_from_spec(spec)
spec.loader.exec_module(fire)
n = int(sys.argv[2]) if len(sys.argv) > 2 else 1024
phi = float(sys.argv[3]) if len(sys.argv) > 3 else 0.86
rng = np.random.default_rng(1)
radii = np.where(np.arange(n) < n // 2, 0.5 / 1.2, 0.7 / 1.2)
box = float(np.sqrt(np.pi * np.sum(radii**2) / phi))
x0 = rng.uniform(0, box, size=(n, 2))
dt_max = 0.35 * 2 / 2.4
for ftol in (1e-13, 1e-14, 1e-15, 3e-16):
    x = x0.copy()
    c0 = time.process_time()
    status, steps, fmax, energy, _ = fire.fire_minimise(
        x, radii, box, ftol, 0.2 * dt_max, dt_max, 3_000_000, 0.1, 0.0
    )
    cpu = time.process_time() - c0
    pairs, _ = fire.overlapping_pairs(x, radii, box)
    resid = float(np.max(np.hypot(*fire.pair_forces(x, radii, box, pairs).T)))
    row = dict(
        n=n,
        phi=phi,
        box=box,
        force_tol=ftol,
        status=int(status),
        steps=int(steps),
        max_force=float(fmax),
        absolute_residual=resid,
        cpu_s=round(cpu, 2),
    )
    print(json.dumps(row), flush=True)
