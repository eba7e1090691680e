"""Seed yield and tail of the jammed builder on seeds never used in tuning (issue 29).

Run as ``python benchmarks/bench_jammed_yield.py MODULE_FILE OUT.json --n 4096 --seeds 1000 1019``
where MODULE_FILE is a copy of ``src/isostatic/packs/jammed.py`` (or the file itself). Builds
``jammed(N, 1.4, seed)`` with integer seeds ``first .. last`` one after the other, one process,
and rewrites OUT.json after every pack (so a run stopped at a deadline keeps the finished seeds).
A pack counts as isostatic when ``status == "isostatic"``, its contact count equals the target,
it has no ambiguous pair and its pressure exceeds 1e3 times its force residual (the checks of
``tests/library/test_jammed.py`` that hold at any N; the residual of a large pack is set by the
round-off of absolute positions, above ``2 force_tol``, see the module docstring of
``isostatic.packs.jammed``). CPU seconds are ``time.process_time`` of the build.
"""

import argparse
import json
import time

import numpy as np
from _module_under_test import load_module

_load = load_module


def _row(n, seed, info, cpu):
    ok = (
        info["status"] == "isostatic"
        and info["contacts"] == info["target_contacts"]
        and info["ambiguous_pairs"] == 0
        and info["pressure"] > 1e3 * info["max_force_residual"]
    )
    keys = ("status", "reason", "minimisations", "minimiser_steps", "restarts", "phi",
            "pressure", "contacts", "target_contacts", "nonrattlers", "rattlers", "ambiguous_pairs",
            "max_force_residual", "force_tol")  # fmt: skip
    return dict(n=n, seed=seed, isostatic=bool(ok), cpu_s=cpu, **{k: info[k] for k in keys})


def _summary(rows):
    cpu = np.array([r["cpu_s"] for r in rows])
    rel = np.array([r["minimisations"] for r in rows])
    return dict(
        packs=len(rows),
        isostatic=int(sum(r["isostatic"] for r in rows)),
        cpu_median=float(np.median(cpu)),
        cpu_p90=float(np.percentile(cpu, 90)),
        cpu_worst=float(cpu.max()),
        relaxations_median=float(np.median(rel)),
        relaxations_p90=float(np.percentile(rel, 90)),
        relaxations_worst=int(rel.max()),
    )


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("module")
    p.add_argument("out")
    p.add_argument("--n", type=int, default=4096)
    p.add_argument("--seeds", type=int, nargs=2, default=[1000, 1019])
    a = p.parse_args()
    jm = _load(a.module)
    jm.jammed(32, 1.4, 0)  # compile (or load) the kernels outside the timings
    rows = []
    for seed in range(a.seeds[0], a.seeds[1] + 1):
        c0 = time.process_time()
        net = jm.jammed(a.n, 1.4, seed)
        rows.append(_row(a.n, seed, net.info, time.process_time() - c0))
        r = rows[-1]
        print(
            f"N={a.n} seed={seed} {r['status']:9s} iso={r['isostatic']} cpu={r['cpu_s']:8.1f} "
            f"relax={r['minimisations']:3d} steps={r['minimiser_steps']:8d} "
            f"restarts={r['restarts']} P={r['pressure']:.2e}",
            flush=True,
        )
        out = dict(module=a.module, started=a.seeds, rows=rows, summary=_summary(rows))
        with open(a.out, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
