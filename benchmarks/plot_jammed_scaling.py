"""Chart the jamming cost against N from recorded runs (benchmarks/README.md, issue 16).

Reads the per-pack rows of ``benchmarks/results/jammed_displacement_fire/lost_branch_*.json``
(``bench_jammed_search.py`` output: one row per pack with its trace, one trace row per FIRE
relaxation: phi, P, contacts, non-rattlers, excess, steps, stage, ...) and draws

(a) FIRE bead-steps per pack (N x steps) against N, the median per size with power-law fits
    over 512-4,096 and 512-8,192, and the issue's N^1.5 target drawn through the N = 512 median;
(b) the pressure at which each isostatic pack was accepted (it has exactly 2 N' contacts)
    against N, with its power-law fit;
(c) FIRE steps per relaxation of a jammed state against N (median and quartiles), and the
    number of relaxations per pack;
(d) the same steps against the relaxed state's pressure, one colour per N.

Together they split the cost per pack into N (per step) x steps per relaxation x relaxations
per pack (benchmarks/README.md, "Why the exponent is ~2"). Writes
``benchmarks/results/jammed_scaling.png`` and prints the fitted exponents (least squares over
the medians per size; benchmarks/README.md's tables quote the end-point ratios).

Usage: ``python benchmarks/plot_jammed_scaling.py``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parent / "results"
RUNS = RESULTS / "jammed_displacement_fire"
FILES = ("lost_branch_512_2048.json", "lost_branch_4096.json", "lost_branch_8192.json")
# Optional: more N = 8,192 seeds with the same builder (2026-12-24, k = 5-9), and the softest
# mode of accepted packs (bench_jammed_softest_mode.py).
MORE = ("current_8192_k5to9.json",)
SOFTEST = RUNS / "softest_mode.json"


def load_rows() -> list[dict]:
    rows = []
    for name in FILES:
        rows += json.loads((RUNS / name).read_text())
    for name in MORE:
        if (RUNS / name).exists():
            rows += json.loads((RUNS / name).read_text())
    return rows


def fit(x, y) -> float:
    """Slope of log y against log x (least squares)."""
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def medians(rows, key, sizes):
    return np.array([np.median([key(r) for r in rows if r["n"] == n]) for n in sizes])


def main() -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = load_rows()
    sizes = np.array(sorted({r["n"] for r in rows}))
    colours = dict(zip(sizes, plt.cm.viridis(np.linspace(0.0, 0.9, sizes.size)), strict=True))
    fig, ((a, b), (c, d)) = plt.subplots(2, 2, figsize=(13, 9.5))

    # (a) cost per pack
    bead_steps = medians(rows, lambda r: r["n"] * r["steps"], sizes)
    small = sizes <= 4096
    e4096 = fit(sizes[small], bead_steps[small])
    e8192 = fit(sizes, bead_steps)
    for r in rows:
        iso = r["status"] == "isostatic"
        a.loglog(r["n"], r["n"] * r["steps"], "o", ms=4, color=colours[r["n"]],
                 mfc=colours[r["n"]] if iso else "none", alpha=0.7)  # fmt: skip
    a.loglog(sizes, bead_steps, "k-", lw=1.5,
             label=f"median: fit N^{e4096:.2f} (512-4,096), N^{e8192:.2f} (512-8,192)")  # fmt: skip
    a.loglog(sizes, bead_steps[0] * (sizes / sizes[0]) ** 1.5, "r--", lw=1,
             label="issue target N^1.5 (through the 512 median)")  # fmt: skip
    a.loglog(sizes, bead_steps[0] * (sizes / sizes[0]) ** 2, ":", color="grey", lw=1, label="N^2")
    a.set(xlabel="N (beads)", ylabel="FIRE bead-steps per pack (N x steps)",
          title="(a) jamming cost per pack (open: gave up)")  # fmt: skip
    a.legend(fontsize=7.5, loc="upper left")

    # (b) pressure at the isostatic count
    iso = [r for r in rows if r["status"] == "isostatic"]
    n_iso = np.array([r["n"] for r in iso], dtype=float)
    p_iso = np.array([r["pressure"] for r in iso])
    e_p = fit(n_iso, p_iso)
    for r in iso:
        b.loglog(r["n"], r["pressure"], "o", ms=4, color=colours[r["n"]], alpha=0.7)
    p_med = np.array([np.median(p_iso[n_iso == n]) for n in sizes])
    b.loglog(sizes, p_med, "k-", lw=1.5, label=f"median; fit over packs: N^{e_p:.2f}")
    b.loglog(sizes, p_med[0] * (sizes / sizes[0]) ** -2.0, ":", color="grey", lw=1,
             label="N^-2 (excess ~ N P^1/2 < 1)")  # fmt: skip
    b.set(xlabel="N (beads)", ylabel="pressure at 2 N' contacts (eps / d^2)",
          title="(b) where the target count lies")  # fmt: skip
    b.legend(fontsize=7.5, loc="lower left")

    # Jammed states: a contact network (trace field 2) and a pressure above the unjammed
    # residue (~1e-11 in these runs); field 1 is P, field 5 the FIRE steps.
    def jammed_relaxations(n):
        return np.array([(t[1], t[5]) for r in rows if r["n"] == n for t in r["trace"]
                         if t[2] > 0 and t[1] > 1e-10])  # fmt: skip

    # (c) steps per jammed relaxation against N, relaxations per pack
    q = np.array([np.percentile(jammed_relaxations(n)[:, 1], (25, 50, 75)) for n in sizes])
    e_relax = fit(sizes, q[:, 1])
    c.fill_between(sizes, q[:, 0], q[:, 2], color="C0", alpha=0.2, label="quartiles")
    c.loglog(sizes, q[:, 1], "o-", color="C0",
             label=f"median FIRE steps per jammed relaxation: N^{e_relax:.2f}")  # fmt: skip
    per_pack = medians(rows, lambda r: len(r["trace"]), sizes)
    c.loglog(sizes, per_pack, "s--", color="C1", label="median relaxations per pack")
    c.loglog(sizes, q[0, 1] * (sizes / sizes[0]) ** 0.5, ":", color="r", lw=1,
             label="N^0.5 (what N^1.5 per pack would need)")  # fmt: skip
    e_soft = None
    if SOFTEST.exists():
        soft = [r for r in json.loads(SOFTEST.read_text()) if r["status"] == "isostatic"]
        n_s = np.array(sorted({r["n"] for r in soft}))
        inv = np.array([np.median([1 / r["s_min"] for r in soft if r["n"] == n]) for n in n_s])
        e_soft = fit(n_s, inv)
        ref = q[0, 1] / np.interp(sizes[0], n_s, inv)
        c.loglog(n_s, inv * ref, "^-", color="C2",
                 label=f"1 / omega_min of D = M M^T (scaled): N^{e_soft:.2f}")  # fmt: skip
    c.set(
        xlabel="N (beads)", ylabel="count", title="(c) steps per relaxation, relaxations per pack"
    )
    c.legend(fontsize=7.5, loc="upper left")

    # (d) steps per relaxation against its pressure, one colour per N
    slopes = {}
    for n in sizes:
        p, st = jammed_relaxations(n).T
        window = (p > 1e-9) & (p < 1e-4)
        slopes[int(n)] = fit(p[window], st[window])
        d.loglog(p, st, ".", ms=3, color=colours[n], alpha=0.5,
                 label=f"N = {n:,}: fit P^{slopes[int(n)]:.2f} (1e-9 < P < 1e-4)")  # fmt: skip
    d.set(xlabel="pressure of the relaxed state (eps / d^2)", ylabel="FIRE steps of the relaxation",
          title="(d) one point per relaxation of a jammed state")  # fmt: skip
    d.legend(fontsize=7, loc="upper right")
    fig.suptitle("jammed packs, bidisperse 1.4, seeds SeedSequence([2012, N, k]); builder of "
                 "2026-12-15 (displacement FIRE, lost-branch rule)\nruns of 2026-12-15, N = 8,192 "
                 "k = 5-9 and the softest modes of 2026-12-24", fontsize=9)  # fmt: skip
    fig.tight_layout()
    out = RESULTS / "jammed_scaling.png"
    fig.savefig(out, dpi=110)
    print(json.dumps({"bead_steps_512_4096": e4096, "bead_steps_512_8192": e8192,
                      "pressure_at_target": e_p, "steps_per_relaxation": e_relax,
                      "inverse_omega_min": e_soft,
                      "relaxations_per_pack": per_pack.tolist(),
                      "steps_vs_pressure": slopes}))  # fmt: skip
    print(out)


if __name__ == "__main__":
    main()
