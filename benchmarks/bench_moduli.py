"""Timings of the effective-moduli procedure (isostatic.observables.moduli.effective_moduli).

Run as ``python benchmarks/bench_moduli.py``; prints a table and writes
``benchmarks/results/bench_moduli.json``. Timings are best of ``REPEAT`` wall-clock runs (floor
cut, ceiling, factorisation, two solves, stress averages) on whatever else the machine is doing.
Jammed packs (bidisperse 1.4, seed 1) are built once per size (the build time is recorded, not
part of the moduli time). Perfect triangular lattices record the relative error of K, G, nu and
G_shear against the closed forms sqrt(3)/2, sqrt(3)/4, 1/3, sqrt(3)/4.
"""

from __future__ import annotations

import json
import math
import pathlib
import platform
import time

from isostatic.floors.cuts import floor_cut, hard_ceiling
from isostatic.observables.moduli import effective_moduli
from isostatic.packs.jammed import jammed
from isostatic.packs.triangular import periodic_triangular_lattice

REPEAT = 3
OUT = pathlib.Path(__file__).parent / "results" / "bench_moduli.json"
JAMMED_SIZES = (256, 512, 1024)
LATTICE_SIDES = (20, 50, 100)


def best_of(fn, repeat=REPEAT):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), value


def main() -> None:
    rows = []
    for n in JAMMED_SIZES:
        t0 = time.perf_counter()
        net = jammed(n, 1.4, seed=1)
        build = time.perf_counter() - t0
        seconds, m = best_of(lambda net=net: effective_moduli(net))
        rows.append(
            {
                "kind": "jammed",
                "n_beads": net.n_beads,
                "n_contacts": net.n_contacts,
                "build_status": net.info["status"],
                "build_seconds": round(build, 3),
                "moduli_seconds": seconds,
                "method": m.method,
                "status": m.status,
                "K": m.K,
                "G": m.G,
                "nu": m.nu,
                "G_shear": m.G_shear,
                "max_residual": float(max(m.residual)),
            }
        )
    exact = {"K": math.sqrt(3) / 2, "G": math.sqrt(3) / 4, "nu": 1 / 3, "G_shear": math.sqrt(3) / 4}
    for side in LATTICE_SIDES:
        lat = hard_ceiling(floor_cut(periodic_triangular_lattice(side, side), math.sqrt(3) / 4))
        seconds, m = best_of(lambda lat=lat: effective_moduli(lat))
        rows.append(
            {
                "kind": "triangular_lattice",
                "n_beads": lat.n_beads,
                "n_contacts": lat.n_contacts,
                "moduli_seconds": seconds,
                "method": m.method,
                "status": m.status,
                "relative_errors": {k: abs(getattr(m, k) / v - 1) for k, v in exact.items()},
                "max_residual": float(max(m.residual)),
            }
        )
    print(f"{'kind':>20} {'N':>6} {'n':>6} {'seconds':>9} method")
    for r in rows:
        print(
            f"{r['kind']:>20} {r['n_beads']:>6} {r['n_contacts']:>6} "
            f"{r['moduli_seconds']:>9.4f} {r['method']}"
        )
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(
        json.dumps(
            {
                "benchmark": "effective_moduli",
                "repeat": REPEAT,
                "python": platform.python_version(),
                "machine": platform.machine(),
                "rows": rows,
            },
            indent=1,
        )
        + "\n"
    )
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
