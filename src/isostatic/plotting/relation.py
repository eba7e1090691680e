"""Relation figures: phi against <theta> across families, and every phi estimator of each row.

* :func:`plot_relation`: rows with their pack-bootstrap errors, the fitted line ``a + b x`` with
  its errors, and the identity line for reference;
* :func:`plot_phi_estimators`: phi of every estimator per row, so that a reader sees how much
  the answer depends on the estimator;
* :func:`plot_sqrt_eta_vs_tan_phi`: the null-stress law sqrt(eta) = tan(phi) at every row, eta
  from the point loads and from the uniform top load, with the fits.

Angles in degrees; every error bar is a bootstrap over packs, phi's with the bin resolution in
quadrature (said in the axis labels).
"""

from __future__ import annotations

import itertools
from collections.abc import Mapping, Sequence

import numpy as np
from matplotlib.axes import Axes

from isostatic.experiments.relation import RelationFit
from isostatic.experiments.relation_study import HEADLINE_FIT, RelationRow, RelationStudy
from isostatic.experiments.relation_tables import off_fit_points
from isostatic.plotting._figure import panels

__all__ = ["plot_no_relation", "plot_phi_estimators", "plot_relation", "plot_sqrt_eta_vs_tan_phi"]

_MARKERS = {"rhombic": "s", "sequential": "o", "swapped": "^", "lattice": "D"}
_FAMILY_LABELS = {"rhombic": "rhombic lattices", "lattice": "lattice sweep points"}


def plot_relation(
    fit: RelationFit,
    families: Sequence[str],
    *,
    xlabel: str = r"$\langle\theta\rangle$ (deg)",
    ylabel: str = r"$\varphi$ (deg)",
    identity: bool = True,
    flagged: Sequence[tuple[float, float, float]] = (),
    others: Sequence[tuple[float, float, float]] = (),
    ax: Axes | None = None,
) -> Axes:
    """Rows of a relation with the fitted line.

    Parameters
    ----------
    fit : RelationFit
        From :func:`isostatic.experiments.relation.fit_relation`.
    families : sequence of str, length rows
        Family of each row (marker and legend).
    xlabel, ylabel : str
        Axis labels; the resampling unit of the error bars is appended.
    identity : bool
        Draw ``y = x`` (the claim "phi is set by <theta>").
    flagged : sequence of (x, y, y_error)
        Rows left out of the fit (unresolved: no measurable cone), drawn as open grey markers.
    others : sequence of (x, y, y_error)
        Rows left out because their x is read by another rule (the kagome lattices' windowed
        ``<theta>``), drawn as open diamonds.
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(5.2, 5.8), name="plot_relation")[0, 0]
    families = list(families)
    for fam in dict.fromkeys(families):
        m = np.array([f == fam for f in families])
        ax.errorbar(
            fit.x[m], fit.y[m], xerr=fit.x_error[m], yerr=fit.y_error[m],
            fmt=_MARKERS.get(fam, "o"), ms=5, capsize=2, label=_FAMILY_LABELS.get(fam, fam),
        )  # fmt: skip
    if len(flagged):
        fx, fy, fe = (np.asarray(v, dtype=float) for v in zip(*flagged, strict=True))
        ax.errorbar(fx, fy, yerr=fe, fmt="o", mfc="none", color="grey", ms=5, capsize=2,
                    label="unresolved (not fitted)")  # fmt: skip
    if len(others):
        ox, oy, oe = (np.asarray(v, dtype=float) for v in zip(*others, strict=True))
        ax.errorbar(ox, oy, yerr=oe, fmt="D", mfc="none", color="C4", ms=5, capsize=2,
                    label="kagome lattices (<theta> by the angle window; not fitted)")  # fmt: skip
    finite = np.isfinite(fit.x)
    lo, hi = np.min(fit.x[finite]) - 3.0, np.max(fit.x[finite]) + 3.0
    xs = np.linspace(lo, hi, 50)
    ax.plot(
        xs, fit.a + fit.b * xs, "k-", lw=1,
        label=(
            f"fit: {fit.a:.1f} ± {fit.a_error:.1f} + ({fit.b:.2f} ± {fit.b_error:.2f}) x\n"
            f"chi2/dof {fit.chi2_dof:.2g}, errors x {fit.error_scale:.2g}"
        ),
    )  # fmt: skip
    if identity:
        ax.plot(xs, xs, ":", color="grey", lw=1, label="y = x")
    ax.set_xlabel(f"{xlabel} (error: bootstrap over {fit.error_unit})")
    # The relation study weighs each row's phi by its table error: bootstrap and bin resolution.
    ax.set_ylabel(f"{ylabel} (error: bootstrap over {fit.error_unit}\nwith the bin resolution)")
    ax.set_title(fit.name, fontsize=10)
    ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.14))
    return ax


def plot_phi_estimators(
    rows: Sequence[RelationRow],
    estimators: Sequence[str],
    *,
    ax: Axes | None = None,
) -> Axes:
    """phi of every estimator for each row (rows along x, one marker per estimator).

    Parameters
    ----------
    rows : sequence of RelationRow
    estimators : sequence of str
        Estimator names (keys of ``row.phi.estimates``).
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(
        ax, 1, 1, figsize=(max(5.0, 0.7 * len(rows) + 2.0), 4.0), name="plot_phi_estimators"
    )[0, 0]
    x = np.arange(len(rows), dtype=float)
    width = 0.8 / max(1, len(estimators))
    for k, name in enumerate(estimators):
        est = [r.phi.estimates[name] for r in rows]
        err = [np.hypot(e.error, r.phi.resolution[name]) for e, r in zip(est, rows, strict=True)]
        ax.errorbar(
            x + (k - 0.5 * (len(estimators) - 1)) * width, [e.estimate for e in est], yerr=err,
            fmt="o", ms=4, capsize=1.5, label=name,
        )  # fmt: skip
    headline = [r.headline for r in rows]
    ax.set_xticks(x, [f"{r.label}\n[{h}]" for r, h in zip(rows, headline, strict=True)])
    ax.tick_params(axis="x", labelsize=6, rotation=60)
    ax.set_ylabel(r"$\varphi$ (deg)" "\n(error: bootstrap over packs + bins)", fontsize=8)
    ax.set_title("Light-cone angle by estimator ([headline estimator] under each row)", fontsize=9)
    ax.legend(fontsize=6, ncol=2)
    return ax


def plot_no_relation(reason: str, *, ax: Axes | None = None) -> Axes:
    """An empty relation panel that says why there is no fit (never a blank figure)."""
    ax = panels(ax, 1, 1, figsize=(5.2, 3.0), name="plot_no_relation")[0, 0]
    ax.text(0.5, 0.5, f"no relation fitted:\n{reason}", ha="center", va="center", wrap=True,
            fontsize=8, transform=ax.transAxes)  # fmt: skip
    ax.set_axis_off()
    return ax


def _clip_off_scale(ax: Axes, records: Sequence[Mapping], *, top: float) -> None:
    """y from 0 to ``top``: a row whose sqrt(eta) lies above (a heavy-tailed eta, e.g. of a
    nearly singular lattice) is drawn as an arrow at the top edge with its value written, so
    that it neither hides nor squashes the others."""
    ax.set_ylim(0.0, top)
    xmax = ax.get_xlim()[1]
    k = 0
    for r in records:
        for method, (_, colour, _) in _ETA_STYLE.items():
            y, t = r[f"sqrt_eta_{method}"], r["tan_phi"]
            if np.isfinite(y) and np.isfinite(t) and y > top:
                unmeasured = "" if r.get(f"measured_{method}", True) else ", not measured"
                ax.annotate(
                    f"{str(r['label']).split('/')[-1]} ({method}): "
                    f"{y:.3g} ± {r[f'sqrt_eta_{method}_error']:.2g}{unmeasured}",
                    (t, top), xytext=(min(max(t, 0.3 * xmax), 0.7 * xmax), top * (0.93 - 0.05 * k)),
                    color=colour, fontsize=6, ha="center",
                    arrowprops={"arrowstyle": "->", "color": colour},
                )  # fmt: skip
                k += 1


_ETA_STYLE = {"point": ("o", "C0", "point loads"), "uniform": ("s", "C3", "uniform top load")}


def plot_sqrt_eta_vs_tan_phi(
    records: Sequence[Mapping],
    fits: Mapping[str, RelationFit | None],
    *,
    phi_estimator: str = "headline",
    error_unit: str = "packs",
    ax: Axes | None = None,
) -> Axes:
    """sqrt(eta) against tan(phi) per row, both measurements of eta, the fits and the law.

    Parameters
    ----------
    records : sequence of mapping
        Rows of :class:`~isostatic.experiments.eta_relation.EtaStudy` (``tan_phi``,
        ``tan_phi_error``, ``sqrt_eta_<method>``, ``sqrt_eta_<method>_error``, ``resolved``).
        Unresolved rows, and rows whose eta by a method is not measured (``measured_<method>``
        False), are drawn open (not fitted).
    fits : mapping of str to RelationFit or None
        ``sqrt(eta) = a + b tan(phi)`` per method (``"point"``, ``"uniform"``: solid lines) and
        over the sequential rows only (``"point_sequential"``, ...: dashed, drawn over the
        span of their rows).
    phi_estimator : str
        Named in the x label (the rows' headline estimator).
    error_unit : str
        The resampling unit of every error bar, named in the labels.
    ax : Axes, optional

    Returns
    -------
    Axes
    """
    ax = panels(ax, 1, 1, figsize=(5.6, 6.4), name="plot_sqrt_eta_vs_tan_phi")[0, 0]
    xs_all = []
    for method, (marker, colour, what) in _ETA_STYLE.items():
        t = np.array([r["tan_phi"] for r in records], dtype=float)
        te = np.array([r["tan_phi_error"] for r in records], dtype=float)
        y = np.array([r[f"sqrt_eta_{method}"] for r in records], dtype=float)
        ye = np.array([r[f"sqrt_eta_{method}_error"] for r in records], dtype=float)
        fitted = np.array([bool(r["resolved"] and r.get(f"measured_{method}", True))
                           for r in records])  # fmt: skip
        ok = fitted & np.isfinite(t) & np.isfinite(y)
        open_ = ~fitted & np.isfinite(t) & np.isfinite(y)
        xs_all.extend(t[np.isfinite(t) & np.isfinite(y)])
        ax.errorbar(t[ok], y[ok], xerr=te[ok], yerr=ye[ok], fmt=marker, color=colour, ms=5,
                    capsize=2, label=what)  # fmt: skip
        if open_.any():
            label = f"{what}, not fitted (phi unresolved or eta not measured)"
            ax.errorbar(t[open_], y[open_], xerr=te[open_], yerr=ye[open_], fmt=marker,
                        mfc="none", color=colour, alpha=0.6, ms=5, capsize=2, label=label)
    for r in records:  # the lattice sweep points, named (their kind) beside the point loads
        t, y = r["tan_phi"], r["sqrt_eta_point"]
        if r.get("family") == "lattice" and np.isfinite(t) and np.isfinite(y):
            name = str(r["label"]).split("/")[-1].split("_beta")[0]
            ax.annotate(name, (t, y), xytext=(4, -9), textcoords="offset points", fontsize=6)
    hi = max([1.0, *xs_all]) * 1.1
    line = np.linspace(0.0, hi, 50)
    ax.plot(line, line, "k:", lw=1, label=r"null-stress law $\sqrt{\eta} = \tan\varphi$")
    for (method, (_, colour, what)), (suffix, style) in itertools.product(
        _ETA_STYLE.items(), (("", "-"), ("_sequential", "--"))
    ):
        fit = fits.get(f"{method}{suffix}")
        if fit is None:
            continue
        rows = "all rows" if not suffix else "sequential rows"
        xs = line
        if suffix:  # over its own rows only: their span of tan(phi) is narrow
            finite = fit.x[np.isfinite(fit.x)]
            xs = np.linspace(finite.min() - 0.05, finite.max() + 0.05, 10)
        ax.plot(
            xs, fit.a + fit.b * xs, style, color=colour, lw=1,
            label=(f"fit ({what}, {rows}): {fit.a:.2f} ± {fit.a_error:.2f} + ({fit.b:.2f} ± "
                   f"{fit.b_error:.2f}) x; chi2/dof {fit.chi2_dof:.2g}"),
        )  # fmt: skip
    ax.set_xlim(0.0, hi)
    _clip_off_scale(ax, records, top=1.5 * hi)
    ax.set_xlabel(
        rf"$\tan\varphi$ ($\varphi$: {phi_estimator}; error: bootstrap over {error_unit})",
        fontsize=8,
    )
    ax.set_ylabel(
        r"$\sqrt{\eta}$, $\eta = \sigma_{xx}/\sigma_{yy}$"
        f"\n(error: bootstrap over {error_unit})",
        fontsize=8,
    )
    ax.set_title("Null-stress law at every row (fit errors scaled by sqrt(chi2/dof))", fontsize=9)
    ax.legend(fontsize=6, loc="upper center", bbox_to_anchor=(0.5, -0.14), ncol=1)
    return ax


def plot_relation_study(
    study: RelationStudy, records: Sequence[Mapping], *, ax: Axes | None = None
) -> Axes:
    """:func:`plot_relation` of the study's headline fit, with the rows left out of it
    (``records``: the rows of :func:`~isostatic.experiments.relation_tables.relation_document`);
    :func:`plot_no_relation` with the reason when there is no such fit."""
    fit = study.fits.get(HEADLINE_FIT)
    if fit is None:
        return plot_no_relation(study.failures.get(HEADLINE_FIT, "no resolved row"), ax=ax)
    family = {r.label: r.family for r in study.rows}
    flagged, others = off_fit_points(records, fit.labels, HEADLINE_FIT)
    return plot_relation(fit, [family[k] for k in fit.labels], flagged=flagged, others=others,
                         ax=ax)  # fmt: skip


def plot_eta_study(
    records: Sequence[Mapping], fits: Mapping[str, RelationFit | None], *,
    ax: Axes | None = None,
) -> Axes:
    """:func:`plot_sqrt_eta_vs_tan_phi` of the rows of
    :func:`~isostatic.experiments.relation_tables.eta_document`, its phi axis named by the
    headline estimators of the resolved rows."""
    names = sorted({r["phi_estimator"] for r in records if r["resolved"]})
    label = "headline " + (", ".join(names) or "phi")
    return plot_sqrt_eta_vs_tan_phi(records, fits, phi_estimator=label, ax=ax)
