"""Responses and null-space counts up to N = 16,384 (issue 16): time and peak memory.

    python benchmarks/bench_large.py            # all sizes, one fresh process per size
    python benchmarks/bench_large.py --one N    # one size (used internally)

Per size, in a fresh process (so ru_maxrss is that size's peak): a sequential bidisperse 1.4
pack of N beads in a square box; `ForceSolver` auto (its decision and time) and `ForceSolver`
lu (factorisation); 20 point-force solves at the top beads with lu (residual, backward error,
forward-error bound, largest force) and how many of them auto refuses; the exact null-space
count of M (`rank_analysis`, auto: the LU rank method for these square M). Peak memory:
`resource.getrusage(RUSAGE_SELF).ru_maxrss`
(whole process, including SuperLU's C allocations) and tracemalloc's Python peak. Results go to
benchmarks/results/large_scaling.json and the chart benchmarks/results/large_scaling.png with the
fitted scaling exponents over N = 512-16,384. Isotropic packs are not built at these sizes
(jamming 16,384 beads takes hours here; see the jamming section of benchmarks/README.md).
"""

from __future__ import annotations

import json
import math
import os
import resource
import subprocess
import sys
import time
import tracemalloc
from pathlib import Path

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402

SIZES = (512, 1024, 2048, 4096, 8192, 16384)
OUT = Path(__file__).parent / "results"


def one(n: int) -> dict:
    from isostatic import ForceSolver, rank_analysis
    from isostatic.errors import InconsistentLoadError
    from isostatic.mechanics.rank import structural_rank
    from isostatic.packs import minimum_width, sequential

    sequential(64, minimum_width(1.4), 1.4, seed=0)  # compile the numba kernels first
    tracemalloc.start()
    t0 = time.perf_counter()
    pack = sequential(n, max(math.sqrt(n), minimum_width(1.4)), 1.4, seed=n)
    t_build = time.perf_counter() - t0
    # auto: LU accepted when its condition estimate is < 1e10, else the LU rank decides.
    t0 = time.perf_counter()
    auto = ForceSolver(pack)
    t_auto = time.perf_counter() - t0
    # lu explicitly: the unique forces of the (invertible) M, accepted on backward error.
    t0 = time.perf_counter()
    lu = ForceSolver(pack, method="lu")
    t_factor = time.perf_counter() - t0
    free = np.flatnonzero(~pack.fixed)
    top = free[np.argsort(pack.positions[free, 1])[-20:]]
    loads = np.zeros((20, pack.n_beads, 2))
    loads[np.arange(20), top, 1] = -1.0
    t0 = time.perf_counter()
    sols = [lu.solve(load) for load in loads]
    t_solve = (time.perf_counter() - t0) / 20
    refused = 0
    for load in loads:  # what auto does with the same loads (refused when M counts as singular)
        try:
            auto.solve(load)
        except InconsistentLoadError:
            refused += 1
    t0 = time.perf_counter()
    rank = rank_analysis(pack)  # auto: the lu method for these square M
    t_rank = time.perf_counter() - t0
    _, py_peak = tracemalloc.get_traced_memory()
    fmax = np.array([s.max_abs_force for s in sols])
    return {
        "n_beads": n,
        "height": float(pack.positions[:, 1].max()),
        "structural_rank_full": bool(structural_rank(lu.matrix) == lu.matrix.shape[0]),
        "auto_method": auto.method,
        "auto_s": t_auto,
        "auto_refused_loads": refused,
        "build_s": t_build,
        "factor_s": t_factor,
        "solve_s_per_load": t_solve,
        "max_residual": float(max(s.residual for s in sols)),
        "max_backward_error": float(max(s.backward_error for s in sols)),
        "max_forward_error_bound": float(max(s.forward_error_bound for s in sols)),
        "lu_condition_estimate": float(lu.condition_estimate),
        "median_max_force": float(np.median(fmax)),
        "max_max_force": float(fmax.max()),
        "rank_s": t_rank,
        "rank_method": rank.method,
        "null_dim": int(rank.null_space_dimension),
        "floppy": int(rank.floppy_mode_count),
        "rank_ambiguous": bool(rank.ambiguous),
        "s_min_nonzero_over_s_max": float(rank.s_min_nonzero / rank.s_max),
        "peak_rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024,
        "python_peak_mb": py_peak / 2**20,
    }


def exponent(ns, ts) -> float:
    return float(np.polyfit(np.log(ns), np.log(ts), 1)[0])


def main() -> None:
    rows = []
    for n in SIZES:
        out = subprocess.run(
            [sys.executable, __file__, "--one", str(n)], capture_output=True, text=True, check=True
        )
        rows.append(json.loads(out.stdout.strip().splitlines()[-1]))
        print(rows[-1], flush=True)
    ns = [r["n_beads"] for r in rows]
    fits = {k: exponent(ns, [r[k] for r in rows])
            for k in ("build_s", "auto_s", "factor_s", "solve_s_per_load", "rank_s",
                      "peak_rss_mb")}  # fmt: skip
    OUT.mkdir(exist_ok=True)
    (OUT / "large_scaling.json").write_text(json.dumps({"rows": rows, "exponents": fits}, indent=1))
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b, c) = plt.subplots(1, 3, figsize=(15, 4))
    for key, label in (("build_s", "build pack"), ("auto_s", "ForceSolver auto"),
                       ("factor_s", "factorise M (LU)"), ("solve_s_per_load", "solve, per load"),
                       ("rank_s", "exact null-space count (LU rank)")):  # fmt: skip
        a.loglog(ns, [r[key] for r in rows], "o-", label=f"{label} (N^{fits[key]:.2f})")
    a.set(xlabel="N (beads)", ylabel="time (s, one core)", title="sequential packs, one core")
    a.legend(fontsize=8)
    rss = f"peak RSS (N^{fits['peak_rss_mb']:.2f})"
    b.loglog(ns, [r["peak_rss_mb"] for r in rows], "o-", label=rss)
    b.loglog(ns, [r["python_peak_mb"] for r in rows], "s--", label="tracemalloc Python peak")
    b.set(xlabel="N (beads)", ylabel="memory (MB)", title="peak memory per size (fresh process)")
    b.legend(fontsize=8)
    c.semilogy([r["height"] for r in rows], [r["median_max_force"] for r in rows], "o-",
               label="median over 20 top point loads")  # fmt: skip
    c.semilogy([r["height"] for r in rows], [r["max_max_force"] for r in rows], "s--",
               label="largest")  # fmt: skip
    c.set(xlabel="pack height (d)", ylabel="max |f| per unit load",
          title="multiplicative force growth (lu solves)")  # fmt: skip
    c.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(OUT / "large_scaling.png", dpi=110)
    print(json.dumps(fits))


if __name__ == "__main__":
    if len(sys.argv) == 3 and sys.argv[1] == "--one":
        print(json.dumps(one(int(sys.argv[2]))))
    else:
        main()
