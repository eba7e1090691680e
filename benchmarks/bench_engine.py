"""Engine speed: point-force solves per second after one factorisation, and null-space counting.

Run: ``python benchmarks/bench_engine.py [--quick]``. Prints a table and writes
``benchmarks/results/bench_engine.json``. Timings are medians of repeated runs on one core
(BLAS limited to one thread through threadpoolctl when available, else OMP/OPENBLAS variables).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.linalg as sla  # noqa: E402

import isostatic as iso  # noqa: E402
from isostatic.mechanics.rank import rank_analysis  # noqa: E402
from isostatic.mechanics.solvers import ForceSolver  # noqa: E402
from isostatic.packs.sequential import sequential  # noqa: E402


def _median_time(fn, repeats):
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def point_force_solves(n_beads: int, repeats: int, n_loads: int = 1000) -> dict:
    net = sequential(n_beads, width=float(np.sqrt(n_beads)), alpha=1.4, seed=1)
    free = net.free_beads()
    rng = np.random.default_rng(0)
    beads = rng.choice(free, n_loads)
    loads = np.zeros((n_loads, net.n_beads, 2))
    loads[np.arange(n_loads), beads, 1] = -1.0
    factor = _median_time(lambda: ForceSolver(net), repeats)
    solver = ForceSolver(net)
    batch = _median_time(lambda: solver.solve(loads), repeats)
    one_by_one = _median_time(lambda: [solver.solve(loads[k]) for k in range(50)], repeats) / 50
    m = iso.contact_matrix(net).toarray()
    rhs = iso.applied_vector(net, loads[0])
    dense = _median_time(lambda: np.linalg.lstsq(m, rhs, rcond=None), max(1, repeats // 2))
    return {
        "n_beads": net.n_beads,
        "n_free": int(free.size),
        "matrix": list(m.shape),
        "method": solver.method,
        "factor_s": factor,
        "batched_solves_per_s": n_loads / batch,
        "single_solves_per_s": 1.0 / one_by_one,
        "dense_lstsq_s": dense,
        "speedup_vs_dense_lstsq_single": dense / one_by_one,
    }


def null_space_count(n_beads: int, repeats: int, dense: bool) -> dict:
    net = sequential(n_beads, width=float(np.sqrt(n_beads)), alpha=1.4, seed=2)
    m = iso.contact_matrix(net)
    result = {"n_beads": net.n_beads, "matrix": list(m.shape)}
    result["sparse_s"] = _median_time(lambda: rank_analysis(m, method="sparse"), repeats)
    result["null_space_dimension"] = rank_analysis(m, method="sparse").null_space_dimension
    if dense:
        a = m.toarray()
        result["dense_svd_s"] = _median_time(lambda: sla.svdvals(a), 1)
        result["dense_null_space_dimension"] = rank_analysis(m, method="dense").null_space_dimension
        result["speedup_vs_dense_svd"] = result["dense_svd_s"] / result["sparse_s"]
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="fewer repeats, no 8000-row SVD")
    args = parser.parse_args()
    repeats = 3 if args.quick else 7
    out = {
        "machine": f"{platform.node()} {platform.processor() or platform.machine()}, "
        f"{os.cpu_count()} cores",
        "date": time.strftime("%Y-%m-%d"),
        "numpy": np.__version__,
        "point_force": point_force_solves(2000, repeats),
        "null_space": [
            null_space_count(n, repeats, dense=(n <= 2000 or not args.quick))
            for n in (1000, 2000, 4000)
        ],
    }
    pf = out["point_force"]
    print(
        f"point forces, N={pf['n_free']} ({pf['matrix'][0]}x{pf['matrix'][1]}, {pf['method']}):"
        f" factor {pf['factor_s'] * 1e3:.1f} ms, {pf['batched_solves_per_s']:.0f} solves/s"
        f" batched, {pf['single_solves_per_s']:.0f} solves/s one by one,"
        f" dense lstsq {pf['dense_lstsq_s']:.2f} s/solve"
        f" (x{pf['speedup_vs_dense_lstsq_single']:.0f})"
    )
    for row in out["null_space"]:
        extra = ""
        if "dense_svd_s" in row:
            extra = (
                f", dense SVD {row['dense_svd_s']:.2f} s (x{row['speedup_vs_dense_svd']:.0f}),"
                f" agree={row['dense_null_space_dimension'] == row['null_space_dimension']}"
            )
        print(
            f"null space, M {row['matrix'][0]}x{row['matrix'][1]}: sparse "
            f"{row['sparse_s'] * 1e3:.0f} ms, dim {row['null_space_dimension']}{extra}"
        )
    path = Path(__file__).parent / "results" / "bench_engine.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
