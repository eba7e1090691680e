"""Before/after driver for one version of the jammed builder (issue 16; benchmarks/README.md).

Run as ``python benchmarks/bench_jammed_search.py MODULE_FILE OUT.json N [N ...] --packs K``
(``--first F``)
where MODULE_FILE is a copy of ``src/isostatic/packs/jammed.py`` at the commit under test, e.g.
``git show de87012:src/isostatic/packs/jammed.py > /tmp/jammed_de87012.py`` (the paper's
reverse-and-halve rule) or the current file. Builds ``jammed(N, 1.4, SeedSequence([2012, N, k]))``
for k = F .. F + K - 1 with ``trace=True`` and writes one JSON row per pack (status, CPU s,
FIRE steps, minimisations, restarts, stage-2 minimisations/steps, relaxations at a phi already
relaxed in stage 2, the full trace). Results of 2026-12-15: ``benchmarks/results/jammed_search/``
(``before*``: de87012; ``after*``: midpoint only; ``rf*``: 0d4e82d, midpoint + half-pressure guess).
"""

import argparse
import importlib.util
import json
import sys
import time
from collections import Counter

import numpy as np

p = argparse.ArgumentParser()
p.add_argument("module")
p.add_argument("out")
p.add_argument("sizes", type=int, nargs="+")
p.add_argument("--packs", type=int, default=6)
p.add_argument("--first", type=int, default=0)
a = p.parse_args()
spec = importlib.util.spec_from_file_location("jm_under_test", a.module)
jm = importlib.util.module_from_spec(spec)
sys.modules["jm_under_test"] = jm
spec.loader.exec_module(jm)
jm.jammed(32, 1.4, 0)
rows = []
for n in a.sizes:
    for k in range(a.first, a.first + a.packs):
        c0 = time.process_time()
        t0 = time.perf_counter()
        net = jm.jammed(n, 1.4, np.random.SeedSequence([2012, n, k]), trace=True)
        cpu = time.process_time() - c0
        wall = time.perf_counter() - t0
        info = net.info
        tr = info["trace"]
        st2 = [t for t in tr if t[6] == 2]
        # repeats: stage-2 minimisations at a phi already relaxed in stage 2 (same branch or not)
        cnt = Counter(round(t[0], 15) for t in st2)
        repeats = sum(v - 1 for v in cnt.values())
        r = dict(
            n=n,
            k=k,
            status=info["status"],
            reason=info["reason"],
            cpu_s=cpu,
            wall_s=wall,
            steps=info["minimiser_steps"],
            minimisations=info["minimisations"],
            restarts=info["restarts"],
            pressure=info["pressure"],
            phi=info["phi"],
            stage2_min=len(st2),
            stage2_steps=sum(t[5] for t in st2),
            stage2_repeats=repeats,
            trace=[list(t) for t in tr],
        )
        rows.append(r)
        print(
            f"N={n} k={k} {r['status']:9s} cpu={cpu:7.2f} steps={r['steps']:8d} "
            f"min={r['minimisations']:3d} "
            f"restarts={r['restarts']} st2 min={len(st2)} steps={r['stage2_steps']} rep={repeats} "
            f"P={r['pressure']:.2e} {r['reason'][:80]}",
            flush=True,
        )
        json.dump(rows, open(a.out, "w"))
