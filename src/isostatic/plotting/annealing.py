"""Figures of the annealed floors (paper Sec. IV.C, App. B; issues 6 and 12).

Every function draws into Axes (a new figure when ``ax`` is None) and returns them; the caller
saves (:func:`isostatic.workflow.figures.save_figure`). The ``study`` arguments are
:class:`isostatic.experiments.annealing.AnnealingStudy` objects (read through their attributes
and methods only, so this module does not import the experiments); ``responses`` is its
``responses`` mapping and ``rows`` plain per-N records.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np
from matplotlib.axes import Axes

from isostatic.plotting._figure import panels

__all__ = [
    "plot_annealed_noise",
    "plot_annealed_profiles",
    "plot_annealed_responses",
    "plot_annealing",
    "plot_energy_history",
    "plot_search_success",
    "plot_straight_floor_probability",
    "plot_zero_floors_per_pack",
]


def _log2_axis(ax: Axes, sizes: Sequence[int]) -> None:
    ax.set_xscale("log", base=2)
    if len(sizes):
        ax.set_xticks(list(sizes), [str(n) for n in sizes])
    ax.minorticks_off()
    ax.set_xlabel("N (beads requested)")


def plot_energy_history(study: Any, *, ax: Axes | None = None) -> Axes:
    """Median (quartile band) of dim null M of the current floor against the step, per N."""
    ax = panels(ax, 1, 1, figsize=(5.0, 4.0), name="plot_energy_history")[0, 0]
    for n in study.sizes:
        hist = [r.energies for r in study.runs if r.n_beads == n and not r.failure]
        if not hist:
            continue
        # Runs stopped early (stop_after_zero) are padded with NaN beyond their last step.
        e = np.full((len(hist), max(len(h) for h in hist)), np.nan)
        for i, h in enumerate(hist):
            e[i, : len(h)] = h
        steps = np.arange(e.shape[1])
        q25, med, q75 = np.nanpercentile(e, [25, 50, 75], axis=0)
        (line,) = ax.plot(steps, med, label=f"N = {n} ({len(hist)} runs)")
        ax.fill_between(steps, q25, q75, color=line.get_color(), alpha=0.15)
    failed = [r for r in study.runs if r.failure]
    if failed and len(failed) == len(study.runs):
        # Say why the panels are empty instead of drawing nothing.
        reasons = sorted({str(r.failure)[:90] for r in failed})
        ax.text(0.02, 0.98, f"every run failed ({len(failed)}):\n" + "\n".join(reasons[:3]),
                transform=ax.transAxes, ha="left", va="top", fontsize=7, wrap=True)  # fmt: skip
    ax.set_xlabel("annealing step")
    ax.set_ylabel("dim null M of the current floor\n(median; band: quartiles)")
    ax.set_title("energy history", fontsize=10)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return ax


def plot_search_success(
    rows: Sequence[Mapping[str, float]], *, ax: Axes | None = None, title: str = ""
) -> Axes:
    """Fraction of starts reaching a zero floor (left) and successes per core-minute (right).

    Parameters
    ----------
    rows : sequence of mapping
        One per N with ``n_beads``, ``starts``, ``fraction`` (of starts with a zero floor) and
        ``per_core_minute`` (successful starts per CPU minute); optional ``label`` groups rows
        into lines (e.g. one per search variant).
    """
    ax = panels(ax, 1, 1, figsize=(5.5, 4.0), name="plot_search_success")[0, 0]
    right = ax.twinx()
    labels = list(dict.fromkeys(str(r.get("label", "")) for r in rows))
    sizes = sorted({int(r["n_beads"]) for r in rows})
    for q, label in enumerate(labels):
        sel = sorted((r for r in rows if str(r.get("label", "")) == label),
                     key=lambda r: r["n_beads"])  # fmt: skip
        n = np.array([r["n_beads"] for r in sel], dtype=np.float64)
        f = np.array([r["fraction"] for r in sel], dtype=np.float64)
        c = np.array([max(int(r["starts"]), 1) for r in sel], dtype=np.float64)
        err = np.sqrt(np.clip(f * (1 - f), 0, None) / c)
        colour = f"C{q}"
        name = f"{label} fraction of starts" if label else "fraction of starts"
        ax.errorbar(n, f, yerr=err, marker="o", capsize=3, color=colour, label=name)
        rate = np.array([r["per_core_minute"] for r in sel], dtype=np.float64)
        right.plot(n, np.where(rate > 0, rate, np.nan), "s--", color=colour, alpha=0.6,
                   label=f"{label} per core-minute" if label else "per core-minute")  # fmt: skip
        for r in sel:
            ax.annotate(f"{int(r['starts'])}", (r["n_beads"], r["fraction"]), fontsize=7,
                        textcoords="offset points", xytext=(3, 4), color=colour)  # fmt: skip
    _log2_axis(ax, sizes)
    ax.set_ylim(-0.05, 1.05)
    ax.set_ylabel("fraction of starts reaching dim null M = 0\n(circles; bars: binomial s.e.)")
    rates = [float(r["per_core_minute"]) for r in rows]
    if any(math.isfinite(v) and v > 0 for v in rates):
        right.set_yscale("log")
    else:  # no start succeeded: a log axis would have no positive data to scale
        right.set_ylim(0.0, 1.0)
        right.text(0.98, 0.95, "no successful start", transform=ax.transAxes, ha="right",
                   va="top", fontsize=7)  # fmt: skip
    right.set_ylabel("successful starts per core-minute (squares)")
    handles = ax.get_legend_handles_labels()[0] + right.get_legend_handles_labels()[0]
    ax.legend(handles=handles, fontsize=7, loc="lower left")
    ax.set_title(title or "annealed zero-null floors against N", fontsize=10)
    return ax


def plot_zero_floors_per_pack(study: Any, *, ax: Axes | None = None) -> Axes:
    """Distinct zero-null floors found per pack, with App. B's estimate E_0 of how many exist."""
    ax = panels(ax, 1, 1, figsize=(5.0, 4.0), name="plot_zero_floors_per_pack")[0, 0]
    sizes = study.sizes
    estimates = []
    for n in sizes:
        per_pack = np.array(study.zero_floors_per_pack(n), dtype=np.float64)
        if per_pack.size:
            spread = 1.0 + 0.04 * (np.arange(per_pack.size) - 0.5 * (per_pack.size - 1))
            ax.scatter(n * spread, np.maximum(per_pack, 0.5), color="C0", alpha=0.7, s=18)
            ax.plot(n, max(float(np.median(per_pack)), 0.5), "k_", markersize=16)
        b = study.appendix_b(n)
        if "E0_estimate" in b:
            estimates.append((n, b["E0_estimate"]))
    if estimates:
        n_e, e0 = zip(*estimates, strict=True)
        ax.plot(n_e, e0, "r^--", label=r"App. B: $E_0 = 3\sqrt{2/\pi l}\,2^l(1-\alpha)^l$")
        ax.legend(fontsize=8)
    ax.set_yscale("log")
    _log2_axis(ax, sizes)
    ax.set_ylabel("distinct zero-null floors found per pack\n(0 drawn at 0.5; bar: median)")
    ax.set_title("zero floors found vs. estimated to exist", fontsize=10)
    return ax


def plot_straight_floor_probability(study: Any, *, ax: Axes | None = None) -> Axes:
    """Measured P(straight floor has no null vector) against (1 - alpha)^l and exp(-alpha l)."""
    ax = panels(ax, 1, 1, figsize=(5.0, 4.0), name="plot_straight_floor_probability")[0, 0]
    rows = [(n, study.appendix_b(n)) for n in study.sizes]
    rows = [(n, b) for n, b in rows if b.get("straight_floors", 0) > 0]
    if rows:
        n = np.array([r[0] for r in rows], dtype=np.float64)
        meas = np.array([r[1]["p_no_null_measured"] for r in rows])
        cnt = np.array([r[1]["straight_floors"] for r in rows], dtype=np.float64)
        err = np.sqrt(np.clip(meas * (1 - meas), 0, None) / cnt)
        ax.errorbar(n, np.maximum(meas, 1e-4), yerr=err, fmt="o", capsize=3,
                    label="measured (0 drawn at 1e-4)")  # fmt: skip
        ax.plot(n, [r[1]["p_no_null_binomial"] for r in rows], "r^--",
                label=r"$(1-\alpha)^l$, $l = L_x$")  # fmt: skip
        ax.plot(n, [r[1]["p_no_null_poisson"] for r in rows], "gv:",
                label=r"Poisson $e^{-\alpha l}$")  # fmt: skip
        ax.legend(fontsize=8)
    ax.set_yscale("log")
    _log2_axis(ax, study.sizes)
    ax.set_ylabel("P(straight floor has no null vector)")
    ax.set_title(r"App. B: no null vector, $\alpha$ measured per N", fontsize=10)
    return ax


def plot_annealed_profiles(
    responses: Mapping[str, Mapping], n_beads: int | None = None, *, ax: Axes | None = None
) -> Axes:
    """Mean G_y profile at the response depth, annealed vs straight floors of the same packs."""
    ax = panels(ax, 1, 1, figsize=(5.5, 4.0), name="plot_annealed_profiles")[0, 0]
    keys = sorted(responses, key=int)
    if keys:
        key = str(n_beads) if n_beads is not None else keys[-1]
        entry = responses[key]
        for kind, style in (("straight", "C1--"), ("annealed", "C0-")):
            e = entry.get(kind, {})
            if "mean_Gy" not in e:
                continue
            name = f"{kind} floor ({e['realisations']} realisations, {e['packs']} packs)"
            ax.plot(e["bin_centres"], e["mean_Gy"], style, label=name)
        ax.set_title(f"N = {key}: mean response {entry.get('depth', '?')} d below the force",
                     fontsize=10)  # fmt: skip
        ax.legend(fontsize=8)
    ax.axhline(0.0, color="0.6", lw=0.5)
    ax.set_xlabel("x - x_force (mean diameters)")
    ax.set_ylabel(r"$\langle G_y \rangle$ (per unit force and length)")
    return ax


def plot_annealed_noise(responses: Mapping[str, Mapping], *, ax: Axes | None = None) -> Axes:
    """Noise function c(N_R) of annealed and straight floors per N, with N_R^-1/2 for scale."""
    ax = panels(ax, 1, 1, figsize=(5.0, 4.0), name="plot_annealed_noise")[0, 0]
    for q, key in enumerate(sorted(responses, key=int)):
        for kind, marker, ls in (("annealed", "o", "-"), ("straight", "s", "--")):
            noise = responses[key].get(kind, {}).get("noise")
            if not noise:
                continue
            ax.errorbar(noise["n_realisations"], noise["mean"], yerr=noise["std"], marker=marker,
                        ls=ls, color=f"C{q}", capsize=2, label=f"N = {key}, {kind}")  # fmt: skip
    xs = np.array([1.0, 64.0])
    ax.plot(xs, xs**-0.5, "k:", label=r"$N_R^{-1/2}$")
    ax.set_xscale("log", base=2)
    ax.set_yscale("log")
    ax.set_xlabel("$N_R$ (realisations per average)")
    ax.set_ylabel("c($N_R$) (mean $\\pm$ s.d. over splits)")
    ax.set_title("noise function: annealed vs straight floors", fontsize=10)
    ax.legend(fontsize=7, ncol=2)
    return ax


def plot_annealing(study: Any, *, axes=None) -> np.ndarray:
    """The study's figure: energy history, success against N, zero floors per pack, App. B.

    Returns
    -------
    ndarray of Axes, shape (2, 2)
    """
    grid = panels(axes, 2, 2, figsize=(12.0, 8.5), name="plot_annealing")
    plot_energy_history(study, ax=grid[0, 0])
    rows = []
    for n in study.sizes:
        frac, count = study.zero_fraction(n)
        rate = study.success_per_core_minute(n)
        rows.append(dict(n_beads=n, starts=count, fraction=frac,
                         per_core_minute=0.0 if not math.isfinite(rate) else rate))  # fmt: skip
    steps = study.parameters.get("steps")
    plot_search_success(rows, ax=grid[0, 1], title=f"zero floors ({steps} steps per start)")
    plot_zero_floors_per_pack(study, ax=grid[1, 0])
    plot_straight_floor_probability(study, ax=grid[1, 1])
    return grid


def plot_annealed_responses(responses: Mapping[str, Mapping], *, axes=None) -> np.ndarray:
    """The response figure: mean profiles of the largest N and c(N_R), annealed vs straight.

    Empty panels when ``responses`` is empty (no responses asked for, or no floor chosen).

    Returns
    -------
    ndarray of Axes, shape (1, 2)
    """
    pair = panels(axes, 1, 2, figsize=(11.0, 4.2), name="plot_annealed_responses")
    plot_annealed_profiles(responses, ax=pair[0, 0])
    plot_annealed_noise(responses, ax=pair[0, 1])
    return pair
