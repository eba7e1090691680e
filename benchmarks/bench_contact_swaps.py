"""Speed of the contact-swap algorithm (issue 15): moves per second at N = 512 and 2,000.

Run: ``python benchmarks/bench_contact_swaps.py [--quick]``. Writes
``benchmarks/results/bench_contact_swaps.json``. A sequential bidisperse 1.4 pack is swapped
toward the flat P(theta) until the 1 % stop rule ends the run; reported are attempted moves per
second (all of them), rank tests per second (the attempts that passed the O(1) distance test and
the degree check and so reached the factorisation update), accepted moves per second, and, for
comparison, the cost of the naive test: a fresh SuperLU factorisation and 1-norm condition
estimate of the new M at every rank test. BLAS is limited to one thread (the solves are
sparse; threads only contend on the shared machine).
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy.sparse.linalg as spla  # noqa: E402

from isostatic.mechanics.matrices import contact_matrix  # noqa: E402
from isostatic.mechanics.solvers import _onenorm_condition  # noqa: E402
from isostatic.packs import minimum_width, sequential  # noqa: E402
from isostatic.packs.contact_swaps import flat_target, swap_contacts  # noqa: E402


def naive_test_seconds(network, repeats: int = 20) -> tuple[float, float]:
    """(wall, CPU) seconds per fresh factorisation + condition estimate of a pack's square M."""
    m = contact_matrix(network).tocsc()
    start, cpu = time.perf_counter(), time.process_time()
    for _ in range(repeats):
        lu = spla.splu(m)
        _onenorm_condition(m, lu.solve)
    return (time.perf_counter() - start) / repeats, (time.process_time() - cpu) / repeats


def run(n_beads: int, seed: int) -> dict:
    width = max(np.sqrt(n_beads), minimum_width(1.4))
    pack = sequential(n_beads, width, 1.4, seed=seed)
    wall, cpu = time.perf_counter(), time.process_time()
    _, rec = swap_contacts(pack, flat_target(45), seed=seed)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    tests = rec.acceptances + rec.rejected_singular  # includes the O(1) degree rejections
    naive, naive_cpu = naive_test_seconds(pack)
    return {
        "n_beads": n_beads,
        "seed": seed,
        "wall_s": wall,
        "cpu_s": cpu,
        "attempts": rec.attempts,
        "acceptances": rec.acceptances,
        "rank_tests": tests,
        "fallback_checks": rec.fallback_checks,
        "refactorisations": rec.refactorisations,
        "initial_distance": rec.initial_distance,
        "final_distance": rec.final_distance,
        "stop_reason": rec.stop_reason,
        "attempts_per_s": rec.attempts / wall,
        "rank_tests_per_s": tests / wall,
        "accepted_per_s": rec.acceptances / wall,
        "naive_test_s": naive,
        "naive_test_cpu_s": naive_cpu,
        "attempts_per_cpu_s": rec.attempts / cpu,
        "rank_tests_per_cpu_s": tests / cpu,
        "speedup_cpu": (tests * naive_cpu) / cpu,
        "naive_run_estimate_s": tests * naive,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--quick", action="store_true", help="one seed per size")
    args = parser.parse_args()
    seeds = [1] if args.quick else [1, 2, 3]
    rows = [run(n, s) for n in (512, 2000) for s in seeds]
    header = (
        "N", "seed", "wall s", "attempts", "accepted", "rank tests", "fallbacks", "attempts/s",
        "tests/s", "accepted/s", "naive s/test", "tests/cpu-s", "cpu speed-up", "D0 -> D",
    )  # fmt: skip
    print(" | ".join(header))
    for r in rows:
        print(
            f"{r['n_beads']} | {r['seed']} | {r['wall_s']:.2f} | {r['attempts']} | "
            f"{r['acceptances']} | {r['rank_tests']} | {r['fallback_checks']} | "
            f"{r['attempts_per_s']:.0f} | {r['rank_tests_per_s']:.0f} | "
            f"{r['accepted_per_s']:.0f} | {r['naive_test_s'] * 1e3:.1f} ms | "
            f"{r['rank_tests_per_cpu_s']:.0f} | {r['speedup_cpu']:.1f}x | "
            f"{r['initial_distance']:.3f} -> {r['final_distance']:.3f}"
        )
    out = Path(__file__).parent / "results" / "bench_contact_swaps.json"
    out.parent.mkdir(exist_ok=True)
    meta = {
        "date": time.strftime("%Y-%m-%d"),
        "machine": platform.platform(),
        "processor": platform.processor(),
        "python": platform.python_version(),
        "load_average": os.getloadavg(),
    }
    out.write_text(json.dumps({"meta": meta, "runs": rows}, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
