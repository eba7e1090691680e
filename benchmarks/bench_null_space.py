"""Null-space count of a non-square M: ``null_space_dimension`` (gram first) vs the sparse route.

    python benchmarks/bench_null_space.py [--repeats R] [--dense-max 2N]

Networks (issue 29): perturbed diagonal lattices (``lattice("diagonal", rows, columns,
beta=0.1)``) with 60 extra contacts between nearby free beads (``tests/networks.py``
``hyperstatic``): M is 2N x (2N + 60), 60 states of self-stress, a crowded low spectrum. Per
size: ``null_space_dimension(net)`` (since the ``gram`` method: tried first on a non-square M)
and ``rank_analysis(net, method="sparse")`` (what ``null_space_dimension`` ran before: ``auto``
on a non-square M), best and median of ``R`` runs, wall and process CPU seconds; the dense SVD
count where ``2N <= --dense-max``. Writes ``benchmarks/results/bench_null_space.json`` and
``bench_null_space.png`` (time vs 2N) with the command, machine (``lscpu``), date and load.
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

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))

import isostatic as iso  # noqa: E402
from isostatic.mechanics.rank import _counting_analysis, rank_analysis  # noqa: E402
from isostatic.packs import lattice  # noqa: E402
from networks import hyperstatic  # noqa: E402

OUT = ROOT / "benchmarks" / "results"
SHAPES = ((30, 17), (60, 17), (60, 34), (120, 34))  # 2N = 1,020 / 2,040 / 4,080 / 8,160


def machine() -> dict:
    """lscpu head, load average and date: the conditions of the timing."""
    try:
        lscpu = subprocess.run(["lscpu"], capture_output=True, text=True, check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        lscpu = ""
    return {
        "lscpu": lscpu.splitlines()[:12],
        "load_average_start": os.getloadavg(),
        "date_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
        "command": " ".join([Path(sys.executable).name, *sys.argv]),
        "numpy": np.__version__,
    }


def timed(fn, repeats: int) -> dict:
    """Best and median wall and CPU seconds of ``repeats`` calls, and the last result."""
    wall, cpu, result = [], [], None
    for _ in range(repeats):
        w, c = time.perf_counter(), time.process_time()
        result = fn()
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
    return {
        "wall_best_s": min(wall),
        "wall_median_s": statistics.median(wall),
        "cpu_best_s": min(cpu),
        "cpu_median_s": statistics.median(cpu),
        "result": result,
    }


def one(rows: int, columns: int, repeats: int, dense_max: int) -> dict:
    net = hyperstatic(lattice("diagonal", rows=rows, columns=columns, beta=0.1, seed=1), 60, 1)
    m = iso.contact_matrix(net)
    new = timed(lambda: iso.null_space_dimension(net), repeats)
    sparse = timed(lambda: rank_analysis(m, method="sparse").null_space_dimension, repeats)
    row = {
        "two_n": int(m.shape[0]),
        "matrix": list(m.shape),
        "method_used": _counting_analysis(net, "auto").method,
        "null_space_dimension": new.pop("result"),
        "sparse_null_space_dimension": sparse.pop("result"),
        "null_space_dimension_timing": new,
        "sparse_timing": sparse,
    }
    if m.shape[0] <= dense_max:
        row["dense_null_space_dimension"] = rank_analysis(m, method="dense").null_space_dimension
    return row


def plot(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    x = [r["two_n"] for r in rows]
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for key, label in (
        ("sparse_timing", "before: rank_analysis sparse (auto route)"),
        ("null_space_dimension_timing", "null_space_dimension (gram first)"),
    ):
        ax.loglog(x, [r[key]["cpu_best_s"] for r in rows], "o-", label=label)
    ax.axhline(0.5, color="grey", ls=":", label="target 0.5 s at 2N ~ 4,000")
    ax.set_xlabel("2N (rows of M; M has 60 more columns)")
    ax.set_ylabel("CPU seconds (best of runs)")
    ax.set_title("null-space count, perturbed diagonal lattice + 60 contacts", fontsize=9)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--dense-max", type=int, default=2100)
    args = parser.parse_args()
    out = {"machine": machine(), "sizes": []}
    for rows, columns in SHAPES:
        row = one(rows, columns, args.repeats, args.dense_max)
        out["sizes"].append(row)
        t_new, t_old = row["null_space_dimension_timing"], row["sparse_timing"]
        print(
            f"2N={row['two_n']:5d} M {row['matrix'][0]}x{row['matrix'][1]}: "
            f"null_space_dimension ({row['method_used']}) {t_new['cpu_best_s']:.3f} s CPU "
            f"({t_new['wall_best_s']:.3f} s wall), sparse {t_old['cpu_best_s']:.3f} s CPU "
            f"({t_old['wall_best_s']:.3f} s wall), "
            f"x{t_old['cpu_best_s'] / t_new['cpu_best_s']:.1f};"
            f" dims {row['null_space_dimension']} / {row['sparse_null_space_dimension']}"
            f" / dense {row.get('dense_null_space_dimension', '-')}",
            flush=True,
        )
    out["machine"]["load_average_end"] = os.getloadavg()
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_null_space.json").write_text(json.dumps(out, indent=2))
    plot(out["sizes"], OUT / "bench_null_space.png")


if __name__ == "__main__":
    main()
