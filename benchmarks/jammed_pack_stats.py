"""Pack statistics of two versions of the jammed builder on the same seeds (issue 29).

Run as ``python benchmarks/jammed_pack_stats.py OUT.json OLD_FILE NEW_FILE --n 512 --seeds 0 9``
where OLD_FILE and NEW_FILE are copies of ``src/isostatic/packs/jammed.py`` (e.g. ``git show
REV:src/isostatic/packs/jammed.py > /tmp/old.py``). Builds ``jammed(N, 1.4, seed)`` for each
integer seed with both and records, per pack, the status, packing fraction (all beads and
backbone), pressure, contact number ``Z = 2 n / N'`` of the returned beads and rattler fraction,
so that a change of protocol can be checked not to move the downstream physics.
"""

import argparse
import json
import time

import numpy as np
from _module_under_test import load_module

_load = load_module


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("out")
    p.add_argument("old")
    p.add_argument("new")
    p.add_argument("--n", type=int, default=512)
    p.add_argument("--seeds", type=int, nargs=2, default=[0, 9])
    a = p.parse_args()
    result = {}
    for label, path in (("old", a.old), ("new", a.new)):
        jm = _load(path, f"jm_{label}")
        jm.jammed(32, 1.4, 0)
        rows = []
        for seed in range(a.seeds[0], a.seeds[1] + 1):
            c0 = time.process_time()
            info = jm.jammed(a.n, 1.4, seed).info
            rows.append(
                dict(
                    seed=seed,
                    status=info["status"],
                    cpu_s=time.process_time() - c0,
                    minimisations=info["minimisations"],
                    phi=info["phi"],
                    phi_backbone=info["phi_backbone"],
                    pressure=info["pressure"],
                    z=2.0 * info["contacts"] / max(info["nonrattlers"], 1),
                    rattler_fraction=info["rattlers"] / a.n,
                )
            )
            print(label, rows[-1], flush=True)
        keys = ("phi", "phi_backbone", "pressure", "z", "rattler_fraction", "cpu_s")
        summary = {
            k: dict(mean=float(np.mean([r[k] for r in rows])),
                    sd=float(np.std([r[k] for r in rows], ddof=1)))
            for k in keys
        }  # fmt: skip
        result[label] = dict(module=path, rows=rows, summary=summary)
    with open(a.out, "w") as fh:
        json.dump(result, fh, indent=1)
    for k in result["old"]["summary"]:
        o, n = result["old"]["summary"][k], result["new"]["summary"][k]
        print(f"{k:18s} old {o['mean']:.6g} +- {o['sd']:.2g}  new {n['mean']:.6g} +- {n['sd']:.2g}")


if __name__ == "__main__":
    main()
