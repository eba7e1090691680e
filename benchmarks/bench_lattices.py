"""Timings of the lattice builder and the contact-angle statistics.

Run as ``python benchmarks/bench_lattices.py``; prints a table and writes
``benchmarks/results/bench_lattices.json``. Timings are best of ``REPEAT`` wall-clock runs on
whatever else the machine is doing. As a by-product it records, for each lattice at the paper's
size (N = 2340, beta = 0.2), the relative residual of a sparse-LU solve of M f = F for a unit
downward force on a bead near the top: a cheap check of how well conditioned M is.
"""

from __future__ import annotations

import json
import pathlib
import platform
import time

import numpy as np
import scipy.sparse.linalg as spla

from isostatic.mechanics.matrices import applied_vector, contact_matrix
from isostatic.observables.angles import angle_distribution, mean_contact_angle, mean_downward_angle
from isostatic.packs.lattices import LATTICE_KINDS, lattice

REPEAT = 3
OUT = pathlib.Path(__file__).parent / "results" / "bench_lattices.json"


def best_of(fn, repeat=REPEAT):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), value


def point_force_residual(net):
    m = contact_matrix(net)
    free = np.flatnonzero(~net.fixed)
    top = free[np.argmax(net.positions[free, 1])]
    load = np.zeros((net.n_beads, 2))
    load[top, 1] = -1.0
    rhs = applied_vector(net, load)
    f = spla.splu(m.tocsc()).solve(rhs)
    return float(np.linalg.norm(m @ f - rhs) / np.linalg.norm(rhs)), float(np.abs(f).max())


def main():
    rows = []
    for kind in LATTICE_KINDS:
        for n in (2340, 20000, 100000):
            t, net = best_of(lambda kind=kind, n=n: lattice(kind, n, 0.2, seed=1))
            rows.append({"task": f"lattice {kind}", "N": net.info["n_free"], "seconds": t})
        net = lattice(kind, 2340, 0.2, seed=1)
        residual, fmax = point_force_residual(net)
        rows.append(
            {
                "task": f"splu point force {kind}",
                "N": net.info["n_free"],
                "seconds": best_of(lambda net=net: point_force_residual(net), 1)[0],
                "relative_residual": residual,
                "max_abs_force": fmax,
            }
        )
    packs = [lattice("kagome_horizontal", 2340, 0.2, seed=s) for s in range(100)]
    t, _ = best_of(lambda: angle_distribution(packs, bins=90))
    rows.append({"task": "angle_distribution 100 packs", "N": 2340, "seconds": t})
    t, _ = best_of(lambda: mean_contact_angle(packs))
    rows.append({"task": "mean_contact_angle 100 packs", "N": 2340, "seconds": t})
    t, _ = best_of(lambda: mean_downward_angle(packs, beads="all"))
    rows.append({"task": "mean_downward_angle 100 packs", "N": 2340, "seconds": t})

    print(f"{'task':<42} {'N':>7} {'seconds':>9}  extra")
    for r in rows:
        extra = ""
        if "relative_residual" in r:
            extra = f"residual {r['relative_residual']:.1e}, max|f| {r['max_abs_force']:.2g}"
        print(f"{r['task']:<42} {r['N']:>7} {r['seconds']:>9.4f}  {extra}")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(
        json.dumps(
            {
                "benchmark": "bench_lattices",
                "python": platform.python_version(),
                "numpy": np.__version__,
                "repeat": REPEAT,
                "note": "wall clock, best of repeat, 2-core machine shared with other jobs",
                "rows": rows,
            },
            indent=2,
        )
    )
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
