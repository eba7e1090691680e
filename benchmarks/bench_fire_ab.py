"""A/B of two versions of the FIRE kernel on one random start (issue 29; benchmarks/README.md).

Run as ``python benchmarks/bench_fire_ab.py OLD_FIRE.py NEW_FIRE.py N PHI REPS``, where the files
are copies of ``src/isostatic/packs/_fire.py`` (e.g. ``git show 766e66f:src/isostatic/packs/_fire.py
> /tmp/old_fire.py``). Minimises one random bidisperse (1.4) start at packing fraction PHI to
max |F| < 1e-13 with each kernel, checks that both return the same status, step count and
positions bit for bit, then times REPS alternating runs of each (CPU s, ``time.process_time``)
and prints the median ratio new / old.
"""

import importlib.util
import os
import shutil
import sys
import tempfile
import time

import numpy as np


def _load(path, name, tmp):
    # A private copy and numba cache: a kernel cached under this script's module name must not
    # shadow the package's own cache entry for the same file.
    copy = os.path.join(tmp, f"{name}.py")
    shutil.copyfile(path, copy)
    spec = importlib.util.spec_from_file_location(name, copy)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # numba's cache re-imports the module by name
    spec.loader.exec_module(module)
    return module._fire_minimise


def main() -> None:
    old_path, new_path, n, phi, reps = sys.argv[1:6]
    n, phi, reps = int(n), float(phi), int(reps)
    tmp = tempfile.mkdtemp(prefix="fire_ab_")
    os.environ["XDG_CACHE_HOME"] = tmp
    kernels = (_load(old_path, "fire_old", tmp), _load(new_path, "fire_new", tmp))
    radii = np.ones(n)
    radii[n // 2 :] = 1.4
    radii /= 2 * radii.mean()
    box = np.sqrt(np.pi * np.sum(radii**2) / phi)
    x0 = np.random.default_rng(5).uniform(0, box, (n, 2))
    dt_max = 0.35 * 2 / 2.4

    def run(kernel):
        x = x0.copy()
        c0 = time.process_time()
        out = kernel(x, radii, box, 1e-13, 0.2 * dt_max, dt_max, 3_000_000, 0.1, 0.0)
        return out, x, time.process_time() - c0

    (ra, xa, _), (rb, xb, _) = run(kernels[0]), run(kernels[1])
    print(f"N={n} phi={phi}: identical {ra == rb and np.array_equal(xa, xb)}, steps {ra[1]}")
    times = ([], [])
    for _ in range(reps):
        for k in (0, 1):
            times[k].append(run(kernels[k])[2])
    old, new = np.median(times[0]), np.median(times[1])
    print(f"  old {np.round(times[0], 3)} median {old:.3f} s")
    print(f"  new {np.round(times[1], 3)} median {new:.3f} s  ratio {new / old:.3f}")


if __name__ == "__main__":
    main()
