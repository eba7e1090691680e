"""Annealed floors of the isotropic packs (issue 6, "Annealed floors"; paper Sec. IV.C).

For every doubly periodic isotropic pack and a few starting heights, :func:`anneal_floor`
anneals a floor path minimising dim null M. Per run the study records the start energy (dim null
M of the shortest once-wrapping start path at that height), the best energy, the number of
distinct zero-null-space floors, the acceptance rate and the wall time. For every pack with at
least one zero-null-space floor, :func:`choose_floor` picks among them (distinct floors of all
the pack's runs) by the lowest eigenvalues of D = M M^T against sequential packs of the same
size (``sequential(N, sqrt(N), 1.4)``, ``n_reference`` of them), and the chosen floor's null
space is verified to be 0 by a dense SVD (:func:`isostatic.mechanics.rank.rank_analysis`,
``method="dense"``).

Heights are given as fractions of the box height L_y (size independent); the run at fraction h
starts at ``y = h L_y``. Each run is seeded with
``derive_rng(seed, "annealing", N, pack, height_index)``; the reference sequential packs with
``derive_rng(seed, "annealing-reference", N, r)``. A run or a choice that fails records its
reason (``failure``) and never contributes numbers.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["plot_annealing"]


def plot_annealing(study: Any, path: str | os.PathLike) -> None:
    """Energy history per N, fraction of starts reaching zero, zero floors per pack; PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (ax0, ax1, ax2) = plt.subplots(1, 3, figsize=(15, 4))
    sizes = study.sizes
    for n in sizes:
        hist = [r.energies for r in study.runs if r.n_beads == n and not r.failure]
        if not hist:
            continue
        e = np.array(hist, dtype=np.float64)
        med = np.median(e, axis=0)
        q25, q75 = np.percentile(e, [25, 75], axis=0)
        steps = np.arange(e.shape[1])
        (line,) = ax0.plot(steps, med, label=f"N = {n} ({len(hist)} runs)")
        ax0.fill_between(steps, q25, q75, color=line.get_color(), alpha=0.15, step=None)
    ax0.set_xlabel("annealing step")
    ax0.set_ylabel("dim null M of current floor\n(median over runs; band: quartiles)")
    ax0.set_title("energy history")
    ax0.legend()
    fracs, counts = (
        zip(*(study.zero_fraction(n) for n in sizes), strict=True) if sizes else ((), ())
    )
    if sizes:
        err = [math.sqrt(f * (1 - f) / c) if c else 0.0 for f, c in zip(fracs, counts, strict=True)]
        ax1.errorbar(sizes, fracs, yerr=err, marker="o", capsize=3)
        for n, f, c in zip(sizes, fracs, counts, strict=True):
            ax1.annotate(f"{c} starts", (n, f), textcoords="offset points", xytext=(4, 6))
    ax1.set_xscale("log", base=2)
    ax1.set_xticks(sizes, [str(n) for n in sizes])
    ax1.minorticks_off()
    ax1.set_ylim(-0.05, 1.05)
    ax1.set_xlabel("N (beads)")
    ax1.set_ylabel(
        "fraction of (pack, height) starts\nreaching dim null M = 0 (bars: binomial s.e.)"
    )
    ax1.set_title(f"zero-null-space floors ({study.parameters.get('steps')} steps)")
    for n in sizes:
        per_pack = np.array(study.zero_floors_per_pack(n), dtype=np.float64)
        if not per_pack.size:
            continue
        jitter = 1.0 + 0.04 * (np.arange(per_pack.size) - 0.5 * (per_pack.size - 1))
        ax2.scatter(n * jitter, np.maximum(per_pack, 0.5), color="C0", alpha=0.7, s=18)
        ax2.plot(n, max(float(np.median(per_pack)), 0.5), "k_", markersize=16)
        found = int(np.count_nonzero(per_pack))
        ax2.annotate(
            f"{found}/{per_pack.size} packs",
            (n, max(float(per_pack.max()), 0.5)),
            textcoords="offset points",
            xytext=(-14, 8),
            fontsize=8,
        )
    ax2.set_xscale("log", base=2)
    ax2.set_yscale("log")
    tops = [max(study.zero_floors_per_pack(n), default=0) for n in sizes]
    ax2.set_ylim(0.3, 5.0 * max([1.0, *tops]))  # room for the annotations
    if sizes:
        ax2.set_xticks(sizes, [str(n) for n in sizes])
    ax2.minorticks_off()
    ax2.set_xlabel("N (beads)")
    ax2.set_ylabel(
        "distinct zero-null floors found per pack\n(all starts; 0 drawn at 0.5; bar: median)"
    )
    ax2.set_title("zero floors found per pack\n(App. B: the number that exist grows with N)")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
