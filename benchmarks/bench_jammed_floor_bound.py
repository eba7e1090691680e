"""Why a stage-2 search ends at the accept window's floor: the contact network of the branch.

Run as ``python benchmarks/bench_jammed_floor_bound.py MODULE_FILE N K OUT.txt`` where
MODULE_FILE is a copy of ``src/isostatic/packs/jammed.py`` (e.g. the release's, whose searches
run down to the floor). Builds ``jammed(N, 1.4, SeedSequence([2012, N, K]))`` (K >= 1000: the
integer seed K), keeps the positions of every jammed stage-2 state up to the first restart, and
writes, for every pair of those states with the same counted contacts (same pair keys, rattlers
removed): both pressures, the predicted pressure of the network's first lost contact (the
library's ``_opening_pressure``: each overlap extrapolated linearly in phi to
``contact_overlap``), and the spread of the per-contact overlap ratios against the pressure
ratio (equal on a network whose forces scale with P).
"""

import sys

import numpy as np
from _module_under_test import load_module

_load = load_module


class _Done(Exception):
    pass


def main() -> None:
    module, n, k, out = sys.argv[1], int(sys.argv[2]), int(sys.argv[3]), sys.argv[4]
    jm = _load(module)
    from isostatic.packs import _fire
    from isostatic.packs.jammed import _opening_pressure  # the library's (a release may lack it)

    states = []
    relax = jm._Protocol.relax

    def keep(self, phi, stage, p_decision=None):
        ev = relax(self, phi, stage, p_decision)
        if stage == 2 and ev.jammed:
            co = self.kw["contact_overlap"]
            pairs, overlap = _fire.overlapping_pairs(self.x, self.radii, self.box)
            counted = overlap > co
            alive = jm.remove_rattlers(self.n_beads, pairs[counted])
            counted &= alive[pairs[:, 0]] & alive[pairs[:, 1]]
            keys = pairs[counted, 0].astype(np.int64) * self.n_beads + pairs[counted, 1]
            order = np.argsort(keys)
            states.append((ev, keys[order], overlap[counted][order], co))
        return ev

    def stop(self, ev, slope):
        raise _Done

    jm._Protocol.relax = keep
    jm._Protocol.restart = stop
    seed = k if k >= 1000 else np.random.SeedSequence([2012, n, k])
    try:
        net = jm.jammed(n, 1.4, seed)
        status = net.info["status"]
    except _Done:
        status = "first restart"
    lines = [f"{module} N={n} K={k}: {status}; jammed stage-2 states up to it:"]
    for i, (ev, _, _, _) in enumerate(states):
        lines.append(f"  {i}: phi={ev.phi:.12f} P={ev.pressure:.3e} excess={ev.excess:+d} "
                     f"contacts={ev.contacts} nonrattlers={ev.nonrattlers} "
                     f"ambiguous={ev.ambiguous}")  # fmt: skip
    lines.append("pairs of states with the same contacts (excess > 0):")
    for i, (a, ka, oa, co) in enumerate(states):
        for j in range(i):
            b, kb, ob, _ = states[j]
            if a.excess > 0 and np.array_equal(ka, kb):
                p_open = _opening_pressure(a, oa, b, ob, co)
                hi, lo = (oa, ob) if a.phi > b.phi else (ob, oa)
                ratio = lo / hi
                p_ratio = min(a.pressure, b.pressure) / max(a.pressure, b.pressure)
                lines.append(f"  {j},{i}: P {b.pressure:.2e} / {a.pressure:.2e} -> first lost "
                             f"contact at P={p_open:.2e}; overlap ratios {ratio.min():.3f}-"
                             f"{ratio.max():.3f} (P ratio {p_ratio:.3f})")  # fmt: skip
    text = "\n".join(lines) + "\n"
    print(text)
    with open(out, "w") as fh:
        fh.write(text)


if __name__ == "__main__":
    main()
