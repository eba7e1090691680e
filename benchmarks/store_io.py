"""Timings of ensemble stores and of the ensemble runner's overhead.

Run as ``python benchmarks/store_io.py``; prints a table and writes
``benchmarks/results/store_io.json``. Measures, for P packs of N beads (random positions, 2N
random contacts), ``write_ensemble`` (temporary store, manifest, rename), ``read_ensemble``
(layout check, CRC-32C of every chunk, content hash of every array read, rebuilding and
validating every ContactNetwork), ``read_scalars``, ``verify_store`` (full: decode and hash
everything; layout only) and the number of files; and the runner's cost
per pack for a trivial builder, serially and on a 2-process LocalCluster (start-up included).
Wall-clock best-of-``REPEAT`` on a shared 2-core machine: expect noise from other jobs.
"""

from __future__ import annotations

import json
import platform
import shutil
import sys
import tempfile
import time
from pathlib import Path

import cloudpickle
import numpy as np

from isostatic.network import ContactNetwork
from isostatic.seeding import as_generator
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.build import build_ensemble
from isostatic.workflow.stores import read_ensemble, read_scalars, verify_store, write_ensemble

REPEAT = 3
OUT = Path(__file__).parent / "results" / "store_io.json"
cloudpickle.register_pickle_by_value(sys.modules[__name__])


def random_network(n_beads: int, rng: np.random.Generator, k: int) -> ContactNetwork:
    side = np.sqrt(n_beads)
    pos = rng.uniform(0.0, side, size=(n_beads, 2))
    i = rng.integers(0, n_beads, size=3 * n_beads)
    j = rng.integers(0, n_beads, size=3 * n_beads)
    pairs = np.unique(np.sort(np.stack([i, j], axis=1)[i != j], axis=1), axis=0)[: 2 * n_beads]
    return ContactNetwork(
        positions=pos,
        radii=np.full(n_beads, 0.5),
        contacts=pairs,
        box=(side, side),
        periodic=(True, False),
        fixed=pos[:, 1] < 1.0,
        info={"status": "isostatic", "phi": 0.84, "pressure": 1e-7, "pack": k},
    )


def trivial_builder(parameters, seed) -> ContactNetwork:
    return random_network(int(parameters["n_beads"]), as_generator(seed), 0)


def best_of(fn, repeat=REPEAT):
    times = []
    value = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        value = fn()
        times.append(time.perf_counter() - t0)
    return min(times), value


def main() -> None:
    rng = np.random.default_rng(0)
    rows = []
    tmp = Path(tempfile.mkdtemp(prefix="store_io_"))
    try:
        for n_packs, n_beads in ((100, 1000), (1000, 1000)):
            nets = [random_network(n_beads, rng, k) for k in range(n_packs)]
            attrs = {"family": "bench", "parameters": {"n_beads": n_beads}, "config_seed": 0}
            path = tmp / f"e{n_packs}.zarr"

            def write(nets=nets, attrs=attrs, path=path):
                return write_ensemble(path, nets, attrs=attrs, overwrite=True)

            t_write, _ = best_of(write)
            t_read, back = best_of(lambda path=path: read_ensemble(path))
            t_scalars, _ = best_of(lambda path=path: read_scalars(path))
            t_verify, _ = best_of(lambda path=path: verify_store(path))
            t_layout, _ = best_of(lambda path=path: verify_store(path, data=False))
            assert back[-1].positions.tobytes() == nets[-1].positions.tobytes()
            files = sum(1 for p in path.rglob("*") if p.is_file())
            size = sum(p.stat().st_size for p in path.rglob("*") if p.is_file())
            rows.append(
                {
                    "case": f"store P={n_packs} N={n_beads}",
                    "write_s": t_write,
                    "read_ensemble_s": t_read,
                    "read_scalars_s": t_scalars,
                    "verify_store_s": t_verify,
                    "verify_layout_s": t_layout,
                    "files": files,
                    "megabytes": size / 1e6,
                }
            )
        point = SweepPoint("bench", {"n_beads": 200}, "bench/N200")
        for threads in (1, 2):
            n = 40
            t, _ = best_of(
                lambda threads=threads, n=n: build_ensemble(
                    point, n, 1, threads=threads, builder=trivial_builder, progress=False
                ),
                repeat=1 if threads > 1 else REPEAT,
            )
            rows.append({"case": f"runner {n} trivial packs, threads={threads}", "total_s": t})
    finally:
        shutil.rmtree(tmp, ignore_errors=True)

    print(
        f"{'case':42s} {'write s':>8s} {'read s':>8s} {'scal s':>8s} {'verify s':>8s} "
        f"{'layout s':>8s} {'files':>6s} {'MB':>7s}"
    )
    for r in rows:
        if "write_s" in r:
            print(
                f"{r['case']:42s} {r['write_s']:8.3f} {r['read_ensemble_s']:8.3f} "
                f"{r['read_scalars_s']:8.3f} {r['verify_store_s']:8.3f} "
                f"{r['verify_layout_s']:8.3f} {r['files']:6d} {r['megabytes']:7.2f}"
            )
        else:
            print(f"{r['case']:42s} total {r['total_s']:.3f} s")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(
        json.dumps(
            {"machine": platform.platform(), "python": platform.python_version(), "rows": rows},
            indent=2,
        )
        + "\n"
    )
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
