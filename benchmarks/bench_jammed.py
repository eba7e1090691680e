"""Time the O'Hern jammed-pack builder: median build time per N, scaling exponent, success rate.

Run as ``python benchmarks/bench_jammed.py [--sizes 128 256 ...] [--packs 5]``. Prints a table
and writes ``benchmarks/results/bench_jammed.json``. Target: N = 1,024 jammed to the isostatic
count in a median of at most 20 s on one core. Times include contention from whatever else runs
on the machine; CPU time of the process, FIRE steps per pack and microseconds per bead-step are
recorded as well because they are less sensitive to it, with scaling exponents of each.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import numpy as np

from isostatic.packs.jammed import jammed


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[128, 256, 512, 1024, 2048, 4096])
    parser.add_argument("--packs", type=int, default=5, help="packs per size (fewer above 2048)")
    parser.add_argument("--seed", type=int, default=2012)
    parser.add_argument("--all-packs", action="store_true", help="--packs at every size")
    parser.add_argument("--out", default="bench_jammed.json")
    args = parser.parse_args()

    jammed(32, 1.4, 0)  # compile (or load) the numba kernels outside the timings
    rows = []
    for n in args.sizes:
        n_packs = args.packs if n <= 2048 or args.all_packs else max(2, args.packs // 2)
        runs = []
        for k in range(n_packs):
            t0, c0 = time.perf_counter(), time.process_time()
            net = jammed(n, 1.4, np.random.SeedSequence([args.seed, n, k]))
            wall, cpu = time.perf_counter() - t0, time.process_time() - c0
            info = net.info
            runs.append(
                dict(
                    seed_index=k,
                    time_s=wall,
                    cpu_s=cpu,
                    restarts=info.get("restarts", 0),
                    status=info["status"],
                    reason=info["reason"],
                    excess=info["excess"],
                    phi=info["phi"],
                    pressure=info["pressure"],
                    rattler_fraction=info["rattlers"] / n,
                    minimisations=info["minimisations"],
                    steps=info["minimiser_steps"],
                )
            )
            print(
                f"  N={n:5d} pack {k}: {wall:7.2f} s (cpu {cpu:7.2f} s) {info['status']:9s} "
                f"excess={info['excess']:+d} phi={info['phi']:.4f} P={info['pressure']:.1e} "
                f"min={info['minimisations']} steps={info['minimiser_steps']} {info['reason']}",
                flush=True,
            )
        times = np.array([r["time_s"] for r in runs])
        cpus = np.array([r["cpu_s"] for r in runs])
        steps = np.array([r["steps"] for r in runs])
        rows.append(
            dict(
                n_beads=n,
                packs=n_packs,
                median_time_s=float(np.median(times)),
                median_cpu_s=float(np.median(cpus)),
                median_bead_steps=float(np.median(steps) * n),
                min_time_s=float(times.min()),
                max_time_s=float(times.max()),
                median_steps=float(np.median(steps)),
                us_per_bead_step=float(1e6 * np.sum(times) / np.sum(steps) / n),
                success_rate=float(np.mean([r["status"] == "isostatic" for r in runs])),
                mean_phi=float(np.mean([r["phi"] for r in runs])),
                runs=runs,
            )
        )
    sizes = np.array([r["n_beads"] for r in rows], dtype=float)
    medians = np.array([r["median_time_s"] for r in rows])
    cpu_medians = np.array([r["median_cpu_s"] for r in rows])
    bead_steps = np.array([r["median_bead_steps"] for r in rows])

    def slope(values):
        return float(np.polyfit(np.log(sizes), np.log(values), 1)[0]) if len(rows) > 1 else None

    exponent = slope(medians)
    cpu_exponent = slope(cpu_medians)
    steps_exponent = slope(bead_steps)

    print()
    print(
        "| N | packs | median s | median CPU s | min s | max s | median steps | us/bead/step "
        "| success | phi |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in rows:
        print(
            f"| {r['n_beads']} | {r['packs']} | {r['median_time_s']:.2f} "
            f"| {r['median_cpu_s']:.2f} | {r['min_time_s']:.2f} "
            f"| {r['max_time_s']:.2f} | {r['median_steps']:.0f} | {r['us_per_bead_step']:.3f} "
            f"| {r['success_rate']:.2f} | {r['mean_phi']:.4f} |"
        )
    if exponent is not None:
        print(
            f"scaling exponent of the median time over N = {sizes.min():.0f}..{sizes.max():.0f}:"
            f" {exponent:.2f} (CPU time {cpu_exponent:.2f}, bead-steps {steps_exponent:.2f})"
        )
    out = Path(__file__).parent / "results" / args.out
    out.parent.mkdir(parents=True, exist_ok=True)
    load = os.getloadavg() if hasattr(os, "getloadavg") else None
    out.write_text(
        json.dumps(
            dict(
                benchmark="bench_jammed",
                alpha=1.4,
                target="paper",
                rows=rows,
                scaling_exponent=exponent,
                cpu_scaling_exponent=cpu_exponent,
                bead_steps_scaling_exponent=steps_exponent,
                load_average_at_end=load,
                machine=platform.platform(),
                python=platform.python_version(),
                note="wall times under contention from other jobs on a shared 2-core machine",
            ),
            indent=2,
        )
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
