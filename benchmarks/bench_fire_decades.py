"""Where one relaxation's FIRE steps go: steps to each force tolerance (benchmarks/README.md).

Run as ``python benchmarks/bench_fire_decades.py [N] [PHI_END]``. One random bidisperse (1.4)
start of N beads (default 2,048) is relaxed at phi = 0.86 to max |F| < 1e-13, decompressed
affinely to PHI_END (default 0.845, still jammed), and relaxed again from that same start to
max |F| < 1e-5, 1e-7, 1e-9, 1e-11 and 1e-13 in turn; each line gives the FIRE steps, the energy
and the contacts (overlap > 1e-12) of the relaxed state.
"""

import sys

import numpy as np

from isostatic.packs import _fire


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 2048
    phi_end = float(sys.argv[2]) if len(sys.argv) > 2 else 0.845
    phi = 0.86
    radii = np.ones(n)
    radii[n // 2 :] = 1.4
    radii /= 2 * radii.mean()
    box = np.sqrt(np.pi * np.sum(radii**2) / phi)
    x = np.random.default_rng(5).uniform(0, box, (n, 2))
    dt_max = 0.35 * 2 / 2.4
    _fire.fire_minimise(x, radii, box, 1e-13, 0.2 * dt_max, dt_max, 3_000_000, 0.1)
    scale = np.sqrt(phi / phi_end)
    start, box = x * scale, box * scale
    for tol in (1e-5, 1e-7, 1e-9, 1e-11, 1e-13):
        y = start.copy()
        _, steps, _, energy, _ = _fire.fire_minimise(
            y, radii, box, tol, 0.2 * dt_max, dt_max, 3_000_000, 0.1
        )
        _, overlap = _fire.overlapping_pairs(y, radii, box)
        print(f"tol {tol:g}: steps {steps} E {energy:.3e} contacts {int((overlap > 1e-12).sum())}")


if __name__ == "__main__":
    main()
