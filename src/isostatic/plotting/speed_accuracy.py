"""Charts of the speed/accuracy studies (issue "speed/accuracy study"; no paper figure).

* :func:`plot_solver_comparison` (chart 1): error and force-balance residual of every
  :class:`~isostatic.mechanics.solvers.ForceSolver` method against its time per right-hand side
  and its factorisation time;
* :func:`plot_rank_comparison`: time of the sparse and dense null-space counts against the
  number of equations;
* :func:`plot_ensemble_size` (chart 2): light-cone angle, its error and the noise function
  against the number of realisations, and the error against compute cost;
* :func:`plot_pack_building` (chart 3): build time, success fraction and packing-fraction
  spread of the jammed-pack builder against its minimiser settings.

The inputs are the records of :mod:`isostatic.experiments.solver_study`, the ensemble-size study
and :mod:`isostatic.experiments.pack_building` (duck-typed: only the attributes named in each
docstring are read). Times in seconds.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D

from isostatic.plotting._figure import panels

__all__ = [
    "plot_ensemble_size",
    "plot_pack_building",
    "plot_rank_comparison",
    "plot_solver_comparison",
]


def plot_solver_comparison(
    records: Sequence[Any], *, axes: Sequence[Axes] | None = None
) -> np.ndarray:
    """Log-log chart, a point per method and pack: error in f and force-balance residual against
    the wall time per right-hand side, and the error against the factorisation time.

    Parameters
    ----------
    records : sequence of SolverRecord
        Read: ``method``, ``label`` (network), ``status`` (only ``"ok"`` is drawn),
        ``seconds_per_rhs``, ``factor_seconds`` (s), ``error`` (relative error in f against the
        reference) and ``residual`` (|Mf - F| / |F|). Values below 1e-17 are drawn at 1e-17
        (log axes). Panel k holds one collection per drawn record with the offset
        ``(seconds_per_rhs, error)``, ``(seconds_per_rhs, residual)`` and
        ``(factor_seconds, error)`` (the last only for a positive factorisation time).
    axes : three Axes, optional
        A new figure when None; the legend of methods and networks goes below the panels.

    Returns
    -------
    ndarray of Axes, shape (3,)
    """
    all_axes = panels(axes, 1, 3, figsize=(16, 5), name="plot_solver_comparison")[0]
    axes = all_axes[:2]
    methods = sorted({r.method for r in records})
    markers = dict(zip(methods, "osD^v<>ph*", strict=False))
    labels = sorted({r.label for r in records})
    colours = matplotlib.colormaps["viridis"](np.linspace(0, 0.9, max(1, len(labels))))
    for r in records:
        if r.status != "ok":
            continue
        colour = colours[labels.index(r.label)]
        for ax, y in zip(axes, (r.error, r.residual), strict=True):
            ax.scatter(
                r.seconds_per_rhs,
                max(y, 1e-17),
                marker=markers[r.method],
                color=colour,
                s=90 if r.method == "auto" else 40,
                facecolors="none" if r.method == "auto" else colour,
                linewidths=1.5,
            )
        if np.isfinite(r.factor_seconds) and r.factor_seconds > 0:
            all_axes[2].scatter(
                r.factor_seconds,
                max(r.error, 1e-17),
                marker=markers[r.method],
                color=colour,
                s=90 if r.method == "auto" else 40,
                facecolors="none" if r.method == "auto" else colour,
                linewidths=1.5,
            )
    ax = all_axes[2]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("wall time of the factorisation (s; iterative: set-up only)")
    ax.set_ylabel("relative error in f vs reference")
    ax.set_title("accuracy against factorisation cost")
    ax.grid(True, which="major", alpha=0.3)
    for ax, name in zip(
        axes, ("relative error in f vs reference", "relative residual |Mf-F|/|F|"), strict=True
    ):
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("wall time per right-hand side (s)")
        ax.set_ylabel(name)
        ax.grid(True, which="major", alpha=0.3)
    handles = [
        Line2D(
            [],
            [],
            marker=markers[m],
            ls="",
            color="k",
            markerfacecolor="none" if m == "auto" else "k",
            label=m,
        )
        for m in methods
    ]
    handles += [
        Line2D([], [], marker="s", ls="", color=c, label=lab)
        for lab, c in zip(labels, colours, strict=False)
    ]
    all_axes[0].figure.legend(handles=handles, fontsize=7, loc="outside lower center", ncol=7)
    axes[0].set_title("accuracy (open circle: auto)")
    axes[1].set_title("force balance")
    return all_axes


def plot_rank_comparison(records: Sequence[Any], *, ax: Axes | None = None) -> Axes:
    """Time of the sparse and dense null-space counts against the number of equations.

    Parameters
    ----------
    records : sequence of RankRecord
        Read: ``n_equations``, ``sparse_seconds``, ``dense_seconds`` (NaN: not run) and
        ``agree`` (sparse and dense counts equal; a disagreement is annotated in red, as
        "sparse did not converge" when ``sparse_status``, if present, is not "ok"). Drawn as
        the lines ``(n_equations, sparse_seconds)`` and ``(n_equations, dense_seconds)``.
    ax : Axes, optional
        A new figure when None.

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(6, 4.5), name="plot_rank_comparison")[0, 0]
    m = np.array([r.n_equations for r in records])
    ax.loglog(m, [r.sparse_seconds for r in records], "o", label="sparse (shift-invert block)")
    dense = [(r.n_equations, r.dense_seconds) for r in records if np.isfinite(r.dense_seconds)]
    if dense:
        ax.loglog(*zip(*dense, strict=True), "s", label="dense SVD (LAPACK)")
    for r in records:
        if not r.agree:
            failed = getattr(r, "sparse_status", "ok") != "ok"
            text = "sparse did not converge" if failed else "disagree"
            ax.annotate(text, (r.n_equations, r.sparse_seconds), color="red")
    ax.set_xlabel("rows of M (2 N free beads)")
    ax.set_ylabel("wall time (s)")
    ax.set_title("null-space dimension of M: sparse vs dense")
    ax.legend()
    ax.grid(True, which="major", alpha=0.3)
    return ax


def _colours(studies):
    seq = [s for s in studies if s.family != "lattice"]
    lat = [s for s in studies if s.family == "lattice"]
    out = {}
    viridis = matplotlib.colormaps["viridis"](np.linspace(0, 0.85, max(1, len(seq))))
    for s, c in zip(seq, viridis, strict=False):
        out[s.label] = (c, "o", "-")
    for s, c in zip(lat, ("C3", "C1", "C6", "C5"), strict=False):
        out[s.label] = (c, "s", "--")
    return out


def plot_ensemble_size(studies: Sequence[Any], *, axes: Any = None) -> np.ndarray:
    """Four panels: phi(R), its error against R, c(N_R), and the error against compute cost.

    Parameters
    ----------
    studies : sequence of EnsembleSizeStudy
        Read: ``label`` ("family/point"), ``family`` (lattices drawn with squares and dashes),
        ``n_realisations``, ``resolution`` (bin resolution of phi, degrees), ``fit_a`` (a of
        the fit ``a R^-1/2``, NaN when none), ``noise`` (mapping with ``N_R``, ``c_mean``,
        ``c_std`` lists) and ``subsets``, each with ``n_realisations`` R, ``phi_mean`` and
        ``phi_spread`` (degrees), ``pack_bootstrap_std`` (degrees) and ``cost``
        (core-seconds). The first panel draws the line ``(R, phi_mean)`` per study.
    axes : 2 x 2 Axes, optional
        A new figure when None.

    Returns
    -------
    ndarray of Axes, shape (2, 2)
    """
    axes = panels(axes, 2, 2, figsize=(12.5, 9.5), name="plot_ensemble_size")
    style = _colours(studies)
    ax_phi, ax_err, ax_c, ax_cost = axes.ravel()
    any_cost = False
    for s in studies:
        colour, marker, ls = style[s.label]
        short = s.label.split("/", 1)[-1]
        r = np.array([x.n_realisations for x in s.subsets])
        phi = np.array([x.phi_mean for x in s.subsets])
        spread = np.array([x.phi_spread for x in s.subsets])
        err = np.array([x.pack_bootstrap_std for x in s.subsets])
        cost = np.array([x.cost for x in s.subsets])
        ax_phi.errorbar(r, phi, yerr=np.nan_to_num(spread), color=colour, marker=marker, ms=4,
                        ls=ls, lw=1, capsize=2, label=short)  # fmt: skip
        ok = np.isfinite(err) & (err > 0)
        ax_err.loglog(r[ok], err[ok], marker=marker, color=colour, ls="", ms=5)
        if math.isfinite(s.fit_a):
            rr = np.geomspace(r.min(), r.max(), 20)
            total = np.hypot(s.fit_a / np.sqrt(rr), s.resolution)
            ax_err.loglog(rr, s.fit_a / np.sqrt(rr), color=colour, ls=ls, lw=1)
            ax_err.loglog(rr, total, color=colour, ls=":", lw=0.8)
        ok_c = np.isfinite(cost) & ok
        if np.any(ok_c):
            any_cost = True
            ax_cost.loglog(cost[ok_c], np.hypot(err[ok_c], s.resolution), marker=marker,
                           color=colour, ls=ls, lw=1, ms=4)  # fmt: skip
        if s.noise.get("N_R"):
            ax_c.errorbar(s.noise["N_R"], s.noise["c_mean"], yerr=s.noise["c_std"], color=colour,
                          marker=marker, ms=4, ls=ls, lw=1, capsize=2)  # fmt: skip
    if studies:
        n = np.geomspace(1, max(s.n_realisations for s in studies) / 2, 20)
        ax_c.loglog(n, 1.0 * n**-0.5, "k:", lw=1, label=r"$N_R^{-1/2}$")
        handles, labels = ax_phi.get_legend_handles_labels()
        handles.append(ax_c.get_lines()[-1])
        labels.append(r"$N_R^{-1/2}$")
        ax_c.legend(handles, labels, fontsize=7, ncol=2, loc="lower left")
        for t in (1.0, 2.0):
            ax_cost.axhline(t, color="0.5", lw=0.8, ls="-.")
            ax_cost.text(ax_cost.get_xlim()[0], t * 1.04, f" {t:g} deg", fontsize=8, color="0.4")
        res = np.median([s.resolution for s in studies])
        ax_err.axhline(res, color="0.5", lw=0.8, ls="-.")
        ax_err.text(ax_err.get_xlim()[0] * 1.1 if ax_err.get_xlim()[0] > 0 else 1, res * 1.08,
                    f"bin resolution ~{res:.2f} deg", fontsize=8, color="0.4")  # fmt: skip
    ax_phi.set_xscale("log")
    ax_phi.set_xlabel("realisations R (nested random subsets of whole packs)")
    ax_phi.set_ylabel(r"light-cone angle $\phi$ (deg); bars: spread over draws")
    ax_phi.set_title("light-cone angle against ensemble size")
    ax_err.set_xlabel("realisations R")
    ax_err.set_ylabel(r"statistical error of $\phi$ (deg, bootstrap over packs)")
    ax_err.set_title(r"error: points, fit $aR^{-1/2}$ (lines), with resolution (dotted)")
    ax_c.set_xscale("log")
    ax_c.set_yscale("log")
    ax_c.set_xlabel(r"$N_R$ (realisations per average)")
    ax_c.set_ylabel(r"noise function $c(N_R)$ (dimensionless)")
    ax_c.set_title(r"noise function of the $G_y$ profiles")
    ax_cost.set_xlabel("compute cost of the subset (core-seconds: builds + solves)")
    ax_cost.set_ylabel(r"total error of $\phi$ (deg, with bin resolution)")
    ax_cost.set_title("accuracy against compute cost")
    if not any_cost:
        ax_cost.text(0.5, 0.5, "no compute cost known\n(no build times or benchmark files)",
                     ha="center", va="center", transform=ax_cost.transAxes)  # fmt: skip
    for ax in axes.ravel():
        ax.grid(True, which="major", alpha=0.3)
    return axes


def plot_pack_building(summaries: Sequence[Any], *, axes: Any = None) -> np.ndarray:
    """Two rows (force_tol scan, dphi_min scan) x three panels: build time, success fraction,
    phi_J (spread over packs, and the paired deviation from the reference).

    Parameters
    ----------
    summaries : sequence of PackBuildingSummary
        Read: ``n_beads``, ``scan`` (``"force_tol"``, ``"dphi_min"`` or ``"reference"``, the
        default settings, which belongs to both rows), ``force_tol``, ``dphi_min``,
        ``cpu_time_median`` (s), ``success_fraction``, ``phi_std`` and
        ``phi_paired_deviation``. Row 0 draws, per N, the line ``(force_tol,
        cpu_time_median)`` in its first panel (sorted by the scanned setting).
    axes : 2 x 3 Axes, optional
        A new figure when None.

    Returns
    -------
    ndarray of Axes, shape (2, 3)
    """
    axes = panels(axes, 2, 3, figsize=(14, 8.5), name="plot_pack_building")
    sizes = sorted({s.n_beads for s in summaries})
    colours = {n: f"C{i}" for i, n in enumerate(sizes)}
    for row, (scan, xname, xlabel) in enumerate(
        (("force_tol", "force_tol", "FIRE force tolerance max|F_i| (eps/d)"),
         ("dphi_min", "dphi_min", "smallest packing-fraction step dphi_min"))
    ):  # fmt: skip
        ax_t, ax_s, ax_p = axes[row]
        for n in sizes:
            mine = [s for s in summaries if s.n_beads == n and s.scan in (scan, "reference")]
            rows = sorted(mine, key=lambda s: getattr(s, xname))
            if not rows:
                continue
            xv = np.array([getattr(s, xname) for s in rows])
            c = colours[n]
            ax_t.loglog(xv, [s.cpu_time_median for s in rows], "o-", color=c, label=f"N={n}")
            ax_s.semilogx(xv, [s.success_fraction for s in rows], "o-", color=c, label=f"N={n}")
            ax_p.semilogy(xv, [s.phi_std for s in rows], "o-", color=c,
                          label=f"N={n}: std over packs")  # fmt: skip
            dev = np.array([s.phi_paired_deviation for s in rows])
            ok = np.isfinite(dev) & (dev > 0)
            ax_p.semilogy(xv[ok], dev[ok], "s--", color=c, mfc="none",
                          label=f"N={n}: median |phi - phi(default)|, same seeds")  # fmt: skip
            if not np.any(ok):
                ax_p.text(0.03, 0.30 + 0.07 * sizes.index(n),
                          f"N={n}: every isostatic pack identical to the default (deviation 0)",
                          transform=ax_p.transAxes, fontsize=8, color=c)  # fmt: skip
            ref = [s for s in rows if s.scan == "reference"]
            if ref:
                for ax in (ax_t, ax_s, ax_p):
                    ax.axvline(getattr(ref[0], xname), color="0.7", lw=0.8, ls=":")
        ax_p.set_xscale("log")
        ax_t.set_xlabel(xlabel)
        ax_s.set_xlabel(xlabel)
        ax_p.set_xlabel(xlabel)
        ax_t.set_ylabel("median CPU time per pack build (s)")
        ax_s.set_ylabel("fraction of packs reaching the isostatic count")
        ax_s.set_ylim(-0.05, 1.05)
        ax_p.set_ylabel(r"$\phi_J$ (packing fraction at acceptance): spread, deviation")
        other = "dphi_min" if scan == "force_tol" else "force_tol"
        ax_t.set_title(f"scan of {scan} ({other} at default; dotted: default)", fontsize=10)
        for ax in (ax_t, ax_s, ax_p):
            ax.grid(True, which="major", alpha=0.3)
            ax.legend(fontsize=8)
    axes[0, 0].figure.suptitle(
        "Jammed pack building: cost and outcome against the minimiser settings "
        "(same pack seeds for every setting)",
        fontsize=11,
    )
    return axes
