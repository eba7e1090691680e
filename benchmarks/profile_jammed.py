"""Where the time of ``isostatic.packs.jammed`` goes: minimisations, FIRE steps, rebuilds, stages.

Run as ``taskset -c 1 python benchmarks/profile_jammed.py [--sizes 1024 2048 4096] [--packs 2]``
(one core). Every pack is built with ``trace=True``; each minimisation records its stage (1: swell
to the pressure window, 2: the contact-count bisection), FIRE steps, pair-list rebuilds and wall
time (wall, and CPU time of the process, which the other jobs on a shared machine
disturb far less). Prints a Markdown table and writes ``benchmarks/results/profile_jammed.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from isostatic.packs.jammed import jammed


def profile_pack(n: int, seed, **kwargs) -> dict:
    t0, c0 = time.perf_counter(), time.process_time()
    net = jammed(n, 1.4, seed, trace=True, **kwargs)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    tr = net.info["trace"]
    out = dict(n_beads=n, wall_s=wall, cpu_s=cpu, status=net.info["status"])
    out["reason"] = net.info["reason"]
    out["excess"] = net.info["excess"]
    out["phi"] = net.info["phi"]
    out["pressure"] = net.info["pressure"]
    out["rattler_fraction"] = net.info["rattlers"] / n
    for stage in (0, 1, 2):
        rows = [t for t in tr if t[6] == stage]
        out[f"stage{stage}"] = dict(
            minimisations=len(rows),
            steps=int(sum(t[5] for t in rows)),
            rebuilds=int(sum(t[7] for t in rows)),
            fire_s=float(sum(t[8] for t in rows)),
            max_steps=int(max((t[5] for t in rows), default=0)),
        )
    out["fire_s"] = sum(out[f"stage{k}"]["fire_s"] for k in (0, 1, 2))
    out["steps"] = int(net.info["minimiser_steps"])
    out["minimisations"] = int(net.info["minimisations"])
    out["restarts"] = int(net.info.get("restarts", 0))
    out["trace"] = [list(t) for t in tr]
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="+", default=[1024, 2048, 4096])
    parser.add_argument("--packs", type=int, default=2)
    parser.add_argument(
        "--first", type=int, default=0, help="first pack index (continue a stopped run)"
    )
    parser.add_argument("--seed", type=int, default=2012)
    parser.add_argument("--out", default="profile_jammed.json")
    args = parser.parse_args()
    jammed(32, 1.4, 0)  # compile the kernels outside the timings
    results = []
    for n in args.sizes:
        for k in range(args.first, args.first + args.packs):
            r = profile_pack(n, np.random.SeedSequence([args.seed, n, k]))
            r["pack"] = k
            results.append(r)
            _write(args.out, results)  # after every pack: a stopped run keeps what it did
            s1, s2 = r["stage1"], r["stage2"]
            print(
                f"N={n} pack {k}: {r['wall_s']:.1f} s (cpu {r['cpu_s']:.1f} s) {r['status']} "
                f"excess={r['excess']:+d} "
                f"restarts={r['restarts']} ({r['stage0']['steps']} steps after jolts) "
                f"| stage 1: {s1['minimisations']} min, {s1['steps']} steps, "
                f"{s1['rebuilds']} rebuilds, {s1['fire_s']:.1f} s "
                f"| stage 2: {s2['minimisations']} min, {s2['steps']} steps, "
                f"{s2['rebuilds']} rebuilds, {s2['fire_s']:.1f} s | {r['reason']}",
                flush=True,
            )
    print()
    print(
        "| N | pack | wall s | CPU s | stage 1 min / steps / rebuilds / s "
        "| stage 2 min / steps / rebuilds / s | restarts (steps) | us per bead-step | status |"
    )
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for r in results:
        s1, s2 = r["stage1"], r["stage2"]
        steps = r["steps"]
        us = 1e6 * r["cpu_s"] / max(steps, 1) / r["n_beads"]
        print(
            f"| {r['n_beads']} | {r['pack']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} "
            f"| {s1['minimisations']} / {s1['steps']} / {s1['rebuilds']} / {s1['fire_s']:.1f} "
            f"| {s2['minimisations']} / {s2['steps']} / {s2['rebuilds']} / {s2['fire_s']:.1f} "
            f"| {r['restarts']} ({r['stage0']['steps']}) | {us:.3f} "
            f"| {r['status']} {r['excess']:+d} |"
        )
    print(f"wrote {_write(args.out, results)}")


def _write(name: str, results: list[dict]) -> Path:
    out = Path(__file__).parent / "results" / name
    out.parent.mkdir(parents=True, exist_ok=True)
    text = json.dumps(
        dict(benchmark="profile_jammed", machine=platform.platform(), results=results), indent=1
    )
    tmp = out.with_suffix(".tmp")
    tmp.write_text(text)
    tmp.replace(out)
    return out


if __name__ == "__main__":
    main()
