"""Whole jammed packs, timed and fingerprinted, to A/B two checkouts (benchmarks/README.md).

Run as ``python benchmarks/bench_jammed_builds.py OUT.json N SEED [SEED ...]`` with the package
under test first on ``PYTHONPATH`` (e.g. ``PYTHONPATH=/tmp/old/src`` for a worktree of an older
commit) and a cache directory of its own (``XDG_CACHE_HOME``), pinned to one core. Builds
``jammed(N, 1.4, seed)`` for each integer seed and writes, per seed, the CPU seconds
(``time.process_time``), the status, the bead count, the number of relaxations and FIRE steps,
and a SHA-256 of the positions and radii. Compare two such files with ``--compare A.json
B.json``: it prints per seed whether the packs are identical to the bit, and the CPU ratio B / A.
"""

from __future__ import annotations

import hashlib
import json
import sys
import time

import numpy as np


def build(n: int, seeds: list[int]) -> dict[str, dict]:
    import isostatic as iso

    out = {}
    for seed in seeds:
        start = time.process_time()
        pack = iso.jammed(n, 1.4, seed=seed)
        cpu = time.process_time() - start
        digest = hashlib.sha256(np.ascontiguousarray(pack.positions).tobytes())
        digest.update(np.ascontiguousarray(pack.radii).tobytes())
        info = pack.info
        out[str(seed)] = {
            "cpu_s": cpu,
            "status": info.get("status"),
            "n_beads": int(pack.n_beads),
            "relaxations": info.get("minimisations"),
            "fire_steps": info.get("minimiser_steps"),
            "sha256": digest.hexdigest(),
        }
        print(seed, out[str(seed)], flush=True)
    return out


def compare(path_a: str, path_b: str) -> None:
    a, b = (json.load(open(p))["packs"] for p in (path_a, path_b))
    for seed in sorted(set(a) & set(b), key=int):
        same = a[seed]["sha256"] == b[seed]["sha256"]
        ratio = b[seed]["cpu_s"] / a[seed]["cpu_s"]
        print(f"seed {seed}: identical {same}, CPU {a[seed]['cpu_s']:.1f} -> "
              f"{b[seed]['cpu_s']:.1f} s, ratio {ratio:.2f}")  # fmt: skip


def main() -> None:
    if sys.argv[1] == "--compare":
        compare(sys.argv[2], sys.argv[3])
        return
    out, n, seeds = sys.argv[1], int(sys.argv[2]), [int(s) for s in sys.argv[3:]]
    import isostatic

    record = {"n_beads": n, "package": isostatic.__file__, "packs": build(n, seeds)}
    with open(out, "w") as fh:
        json.dump(record, fh, indent=1)


if __name__ == "__main__":
    main()
