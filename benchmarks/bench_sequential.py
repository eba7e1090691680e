"""Build time of sequential-deposition packs against N; fits the scaling exponent.

Run as ``python benchmarks/bench_sequential.py``. Prints a table and writes
``benchmarks/results/bench_sequential.json``. Times are the best of a few repeats on one core
after numba compilation (a warm-up build); on a shared machine they include contention.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from isostatic.packs.sequential import sequential

SIZES = (250, 500, 1000, 2000, 4000, 8000)
REPEATS = 3
SERIES = (
    # (label, alpha, dispersity, width rule)
    ("square bidisperse 1.4", 1.4, "bidisperse", "square"),
    ("width 40 bidisperse 1.4", 1.4, "bidisperse", 40.0),
    ("square polydisperse 6.0", 6.0, "polydisperse", "square"),
)


def _width(rule, n_beads):
    # About one bead per unit area, so width sqrt(N) gives a roughly square pack.
    return max(12.0, float(np.sqrt(n_beads))) if rule == "square" else float(rule)


def main() -> None:
    sequential(50, 12.0, 1.4, seed=0)  # compile (or load the numba cache)
    rows = []
    for label, alpha, dispersity, rule in SERIES:
        times = []
        for n_beads in SIZES:
            width = _width(rule, n_beads)
            best = np.inf
            for rep in range(REPEATS):
                t0 = time.perf_counter()
                net = sequential(n_beads, width, alpha, dispersity, seed=rep)
                best = min(best, time.perf_counter() - t0)
            times.append(best)
            rows.append(
                dict(
                    series=label,
                    n_beads=n_beads,
                    width=width,
                    alpha=alpha,
                    dispersity=dispersity,
                    time_s=best,
                    packing_fraction=net.info["packing_fraction"],
                    max_exposed_beads=net.info["max_exposed_beads"],
                    fallbacks=net.info["n_fallback_placements"],
                )
            )
            print(
                f"{label:26s} N={n_beads:5d} width={width:6.1f} time={best:8.4f} s "
                f"phi={net.info['packing_fraction']:.4f} exposed={net.info['max_exposed_beads']}"
            )
        slope = float(np.polyfit(np.log(SIZES), np.log(times), 1)[0])
        rows.append(dict(series=label, scaling_exponent=slope))
        print(f"{label:26s} scaling exponent (time ~ N^p): p = {slope:.2f}")
    out = Path(__file__).parent / "results" / "bench_sequential.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = dict(
        benchmark="bench_sequential",
        python=platform.python_version(),
        machine=platform.machine(),
        cpu_count=os.cpu_count(),
        repeats=REPEATS,
        note="best of repeats, one core, after compilation; machine shared with other jobs",
    )
    out.write_text(json.dumps(dict(meta=meta, results=rows), indent=2))
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
