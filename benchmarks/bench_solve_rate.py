"""Point-force solve rate: 1,000 stacked unit loads per call, every solve residual-checked.

    python benchmarks/bench_solve_rate.py --label after [--repeats R]
    PYTHONPATH=<old tree>/src python benchmarks/bench_solve_rate.py --label before

Sequential bidisperse 1.4 packs (square boxes, width sqrt(N)) of N_free = 520-4,160 free beads,
``ForceSolver`` auto (LU for these square M) factorised once; ``solver.solve(loads)`` with 1,000
unit downward point loads on random free beads (``applied_vector``, scale check, LU solve,
residual and backward-error check of every load, as a response job does). Rate = 1,000 / best
(and median) of ``R`` calls, wall and process CPU. Results are merged under ``--label`` into
``benchmarks/results/bench_solve_rate.json`` (command, machine, date, load per label), and
``bench_solve_rate.png`` plots every label's CPU rate against N_free.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

import isostatic as iso  # noqa: E402
from isostatic.mechanics.solvers import ForceSolver  # noqa: E402
from isostatic.packs.sequential import sequential  # noqa: E402

OUT = Path(__file__).resolve().parent / "results"
SIZES = (520, 1040, 2080, 4160)
N_LOADS = 1000


def machine() -> dict:
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        lscpu = ""
    return {
        "lscpu": lscpu.splitlines()[:12],
        "load_average_start": os.getloadavg(),
        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "isostatic": str(Path(iso.__file__).parent),
        "numpy": np.__version__,
    }


def one(n_free: int, repeats: int) -> dict:
    net = sequential(n_free, width=float(np.sqrt(n_free)), alpha=1.4, seed=1)
    free = net.free_beads()
    beads = np.random.default_rng(0).choice(free, N_LOADS)
    loads = np.zeros((N_LOADS, net.n_beads, 2))
    loads[np.arange(N_LOADS), beads, 1] = -1.0
    solver = ForceSolver(net)
    wall, cpu = [], []
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        sol = solver.solve(loads)
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return {
        "n_free": int(free.size),
        "matrix": list(solver.matrix.shape),
        "method": solver.method,
        "max_residual": float(np.max(sol.residual)),
        "max_backward_error": float(np.max(sol.backward_error)),
        "rate_cpu_best_per_s": N_LOADS / min(cpu),
        "rate_cpu_median_per_s": N_LOADS / statistics.median(cpu),
        "rate_wall_best_per_s": N_LOADS / min(wall),
        "rate_wall_median_per_s": N_LOADS / statistics.median(wall),
    }


def plot(results: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.5, 4))
    for label, block in results.items():
        rows = block["sizes"]
        ax.loglog(
            [r["n_free"] for r in rows], [r["rate_cpu_best_per_s"] for r in rows], "o-", label=label
        )
    ax.axhline(2000, color="grey", ls=":", label="target 2,000/s at N ~ 2,000")
    ax.set_xlabel("N free beads (sequential, bidisperse 1.4)")
    ax.set_ylabel("checked point-force solves per CPU second")
    ax.set_title("1,000 stacked loads per call, ForceSolver auto (LU)", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--label", default="current")
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    block = {"machine": machine(), "sizes": []}
    for n in SIZES:
        row = one(n, args.repeats)
        block["sizes"].append(row)
        print(
            f"[{args.label}] N_free={row['n_free']} M {row['matrix'][0]}x{row['matrix'][1]} "
            f"({row['method']}): {row['rate_cpu_best_per_s']:.0f}/s CPU best, "
            f"{row['rate_wall_best_per_s']:.0f}/s wall best, "
            f"{row['rate_wall_median_per_s']:.0f}/s wall median; "
            f"max residual {row['max_residual']:.2g}",
            flush=True,
        )
    block["machine"]["load_average_end"] = os.getloadavg()
    OUT.mkdir(exist_ok=True)
    path = OUT / "bench_solve_rate.json"
    results = json.loads(path.read_text()) if path.exists() else {}
    results[args.label] = block
    path.write_text(json.dumps(results, indent=2))
    plot(results, OUT / "bench_solve_rate.png")


if __name__ == "__main__":
    main()
