"""Timings of the response, stress and spectrum kernels.

Runs ``coarse_grained_stress`` for n ~ 10^4 contacts and P = 10^3 points (w = 1 and the paper's
w = 4), ``response_vectors`` + ``depth_profile`` for 100 stacked loads, ``region_average_stress``
and ``density_of_states`` for 2N up to 2000. Networks are perturbed periodic triangular lattices
(geometry only matters here); forces are random. Prints a table and writes
``benchmarks/results/response_stress.json``. Timings are wall-clock best-of-3 on a shared machine.
"""

from __future__ import annotations

import json
import os
import platform
import time
from pathlib import Path

# One BLAS thread: on this shared 2-core machine threaded LAPACK was 3-6x slower under load.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import numpy as np

from isostatic import ContactNetwork
from isostatic.observables.response import depth_profile, response_vectors
from isostatic.observables.spectrum import density_of_states
from isostatic.observables.stress import coarse_grained_stress, region_average_stress

H3 = np.sqrt(3.0) / 2


def triangular(width: int, rows: int, seed: int) -> ContactNetwork:
    pos = np.array(
        [(c + 0.5 * (r % 2), H3 * r) for r in range(rows) for c in range(width)], dtype=float
    )
    pos += 0.05 * np.random.default_rng(seed).normal(size=pos.shape)
    contacts = []
    for r in range(rows):
        for c in range(width):
            i = r * width + c
            contacts.append((i, r * width + (c + 1) % width))
            for cu in (c - 1, c) if r % 2 == 0 else (c, c + 1):
                contacts.append((i, ((r + 1) % rows) * width + cu % width))
    return ContactNetwork(
        pos,
        np.full(len(pos), 0.5),
        np.array(contacts),
        box=(float(width), H3 * rows),
        periodic=(True, True),
    )


def best_of(fn, repeat: int = 3) -> float:
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    rng = np.random.default_rng(2012)
    rows_out = []

    net = triangular(58, 58, seed=1)  # N = 3364, n = 10092
    f = rng.normal(size=net.n_contacts)
    pts = rng.uniform(0, 1, size=(1000, 2)) * np.array(net.box)
    for w in (1.0, 4.0):
        t = best_of(lambda w=w: coarse_grained_stress(net, f, pts, w))
        rows_out.append(
            {"kernel": "coarse_grained_stress", "n": net.n_contacts, "P": 1000, "w": w, "s": t}
        )
    f10 = rng.normal(size=(10, net.n_contacts))
    t = best_of(lambda: coarse_grained_stress(net, f10, pts, 4.0))
    rows_out.append(
        {"kernel": "coarse_grained_stress k=10", "n": net.n_contacts, "P": 1000, "w": 4.0, "s": t}
    )
    t = best_of(lambda: region_average_stress(net, f10, (5, 45, 5, 25), weighting="segment"))
    rows_out.append({"kernel": "region_average_stress segment k=10", "n": net.n_contacts, "s": t})

    f100 = rng.normal(size=(100, net.n_contacts))
    F = np.tile([0.0, -1.0], (100, 1))

    def profile():
        G, loc = response_vectors(net, f100, F)
        return depth_profile(net, G, loc, (29.0, 40.0), 5.0, bin_width=0.5, strip_height=1.0)

    t = best_of(profile)
    rows_out.append({"kernel": "response_vectors+depth_profile k=100", "n": net.n_contacts, "s": t})

    for width in (16, 22, 32):
        small = triangular(width, width, seed=2)
        t = best_of(lambda small=small: density_of_states(small, bins=50), repeat=1)
        rows_out.append({"kernel": "density_of_states", "2N": 2 * small.n_beads, "s": t})

    print(f"{'kernel':42s} {'size':>22s} {'time (s)':>10s}")
    for row in rows_out:
        size = ", ".join(f"{k}={v}" for k, v in row.items() if k not in ("kernel", "s"))
        print(f"{row['kernel']:42s} {size:>22s} {row['s']:10.4f}")
    out = Path(__file__).parent / "results" / "response_stress.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            {
                "benchmark": "response_stress",
                "machine": platform.platform(),
                "note": "best of 3 (1 for density_of_states), wall clock, shared 2-core machine, "
                f"OPENBLAS_NUM_THREADS={os.environ.get('OPENBLAS_NUM_THREADS')}",
                "rows": rows_out,
            },
            indent=2,
        )
    )


if __name__ == "__main__":
    main()
