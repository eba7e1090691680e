"""Softest mode of accepted jammed packs against N (issue 16; benchmarks/README.md, "Why one
relaxation costs ~N FIRE steps").

For ``jammed(N, 1.4, SeedSequence([2012, N, k]))``, k = 0 .. K-1, that reach the isostatic count:
the smallest non-zero singular value s_min of the contact matrix M (rattlers removed, the two
global translations excluded as floppy modes), i.e. omega_min = s_min of the dynamical matrix
D = M M^T with unit springs and masses (the pre-stress term of the Hessian, of order P, is left
out). A damped-dynamics minimiser such as FIRE needs ~1 / (omega_min dt) steps to relax the
softest mode, so its steps per relaxation can only grow as fast as 1 / s_min.

Usage: ``python benchmarks/bench_jammed_softest_mode.py OUT.json N [N ...] --packs K``
(one process; results of 2026-12-24: ``benchmarks/results/jammed_displacement_fire/
softest_mode.json``).
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import rank_analysis
from isostatic.packs.jammed import jammed


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("out")
    p.add_argument("sizes", type=int, nargs="+")
    p.add_argument("--packs", type=int, default=5)
    a = p.parse_args()
    rows = []
    for n in a.sizes:
        for k in range(a.packs):
            c0 = time.process_time()
            net = jammed(n, 1.4, np.random.SeedSequence([2012, n, k]))
            build = time.process_time() - c0
            row = dict(n=n, k=k, status=net.info["status"], pressure=net.info["pressure"],
                       build_cpu_s=build)  # fmt: skip
            if net.info["status"] == "isostatic":
                m = contact_matrix(net)
                c1 = time.process_time()
                ra = rank_analysis(m)
                row.update(shape=list(m.shape), rank=ra.rank, method=ra.method,
                           s_min=ra.s_min_nonzero, s_max=ra.s_max,
                           floppy=ra.floppy_mode_count, self_stress=ra.null_space_dimension,
                           rank_cpu_s=time.process_time() - c1)  # fmt: skip
            rows.append(row)
            print(json.dumps(row), flush=True)
            with open(a.out, "w") as f:  # after every pack: an interrupted run keeps its rows
                json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
