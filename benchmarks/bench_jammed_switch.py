"""A/B of one module switch of ``isostatic.packs.jammed`` on the same seeds (benchmarks/README.md).

Run as ``python benchmarks/bench_jammed_switch.py SWITCH N K0 K1 VALUE [VALUE ...]``: for each
seed ``SeedSequence([2012, N, k])``, K0 <= k < K1, the pack is built once per VALUE of the
module constant SWITCH (e.g. ``_FRESH_RESTART 0 1``), and one line per seed prints each build's
status, FIRE minimisations, FIRE steps (exact and deterministic), restarts and CPU seconds
(``time.process_time``, which carries the machine's contention). A switch that is not in
``jammed.py`` (an experiment kept as a patch under ``benchmarks/results/``) must be applied to
the source first.
"""

import importlib
import sys
import time

import numpy as np

jm = importlib.import_module("isostatic.packs.jammed")


def main() -> None:
    switch, n, k0, k1, *values = sys.argv[1:]
    n, k0, k1 = int(n), int(k0), int(k1)
    if not hasattr(jm, switch):
        raise SystemExit(f"isostatic.packs.jammed has no switch {switch}")
    for k in range(k0, k1):
        cells = []
        for value in values:
            setattr(jm, switch, type(getattr(jm, switch))(float(value)))
            c0 = time.process_time()
            info = jm.jammed(n, 1.4, np.random.SeedSequence([2012, n, k])).info
            cpu = time.process_time() - c0
            cells.append(
                f"{switch}={value}: {info['status']} min={info['minimisations']} "
                f"steps={info['minimiser_steps']} rs={info['restarts']} cpu={cpu:.2f} "
                f"phi={info['phi']:.6f}"
            )
        print(n, k, " | ".join(cells), flush=True)


if __name__ == "__main__":
    main()
