"""Relations between ensemble observables tested as relations: ``y = a + b x`` across rows.

The paper's conclusion is two claims about relations across packs: the light-cone angle phi is
set by the preferred contact angle ``<theta>`` (``phi = a + b <theta>`` with ``b`` near 1), and
isostatic packs need not obey the null-stress law ``sqrt(eta) = tan(phi)``. Each row (a sweep
point: one family at one parameter) contributes ``x`` and ``y`` with their bootstrap samples over
packs; :func:`fit_relation` fits the line and repeats the fit on every bootstrap replicate, so the
errors of ``a`` and ``b`` come from resampling packs (rows are independent ensembles).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError
from isostatic.resampling import BootstrapEstimate

__all__ = ["RelationFit", "fit_relation"]


@dataclass(frozen=True)
class RelationFit:
    """A straight line ``y = a + b x`` through rows with errors in x and y.

    Attributes
    ----------
    name : str
        What is fitted (e.g. ``"phi vs <theta>"``).
    a, b : float
        Intercept and slope (effective-variance weighted least squares).
    a_error, b_error : float
        Standard deviations of a and b over the bootstrap replicates (packs resampled in every
        row), multiplied by ``error_scale``.
    error_scale : float
        ``max(1, sqrt(chi2_dof))``: scatter of the rows beyond their errors widens the errors.
    chi2_dof : float
        ``sum r_i^2 / (rows - 2)`` with ``r_i`` the residuals in units of their error; NaN for
        two rows.
    residual_sigma : ndarray, shape (rows,)
        ``(y - a - b x) / sqrt(sigma_y^2 + b^2 sigma_x^2)`` per row: where the relation holds
        (|r| < 2) and where it fails, and by how far.
    x, y, x_error, y_error : ndarray, shape (rows,)
    labels : tuple of str
    x_span : float
        ``max(x) - min(x)``: a relation is only seen over a range wider than the errors.
    error_unit : str
        The bootstrap's resampling unit (``"packs"``).
    n_replicates, n_failed : int
        Bootstrap replicates used, and those left out (a row's sample was not finite); at most
        the smallest resample count of the rows.
    """

    name: str
    a: float
    b: float
    a_error: float
    b_error: float
    error_scale: float
    chi2_dof: float
    residual_sigma: np.ndarray
    x: np.ndarray
    y: np.ndarray
    x_error: np.ndarray
    y_error: np.ndarray
    labels: tuple[str, ...]
    x_span: float
    error_unit: str
    n_replicates: int
    n_failed: int

    def to_dict(self) -> dict:
        """JSON-ready summary."""
        return {
            "name": self.name,
            "a": self.a,
            "a_error": self.a_error,
            "b": self.b,
            "b_error": self.b_error,
            "error_scale": self.error_scale,
            "chi2_dof": self.chi2_dof,
            "error_unit": self.error_unit,
            "x_span": self.x_span,
            "n_rows": int(self.x.size),
            "n_replicates": self.n_replicates,
            "n_failed": self.n_failed,
            "rows": [
                {"label": lab, "x": float(x), "x_error": float(xe), "y": float(y),
                 "y_error": float(ye), "residual_sigma": float(r)}
                for lab, x, xe, y, ye, r in zip(
                    self.labels, self.x, self.x_error, self.y, self.y_error, self.residual_sigma,
                    strict=True,
                )
            ],
        }  # fmt: skip


def _line(x: np.ndarray, y: np.ndarray, sx: np.ndarray, sy: np.ndarray) -> tuple[float, float]:
    """Effective-variance weighted line: weights ``1 / (sy^2 + b^2 sx^2)``, iterated on b."""
    b = np.polyfit(x, y, 1)[0]
    for _ in range(20):
        w = 1.0 / (sy**2 + (b * sx) ** 2)
        xm, ym = np.average(x, weights=w), np.average(y, weights=w)
        b_new = float(np.sum(w * (x - xm) * (y - ym)) / np.sum(w * (x - xm) ** 2))
        if abs(b_new - b) <= 1e-12 * max(1.0, abs(b)):
            b = b_new
            break
        b = b_new
    w = 1.0 / (sy**2 + (b * sx) ** 2)
    return float(np.average(y, weights=w) - b * np.average(x, weights=w)), float(b)


def fit_relation(
    x: Sequence[BootstrapEstimate],
    y: Sequence[BootstrapEstimate],
    labels: Sequence[str],
    *,
    name: str,
) -> RelationFit:
    """Fit ``y = a + b x`` across rows, with pack-bootstrap errors on a and b.

    Parameters
    ----------
    x, y : sequence of BootstrapEstimate, length rows
        Each row's estimates of the two observables, bootstrapped over the SAME packs (the
        statistic of replicate k of x and of y saw the same resampled packs) or over independent
        draws; all with the same resampling unit. Rows may differ in their number of resamples
        (e.g. a row whose phi is the angle table's, bootstrapped there): replicate k of the fit
        uses replicate k of every row, for k below the smallest count (each row's replicates
        are independent draws, so the first ones of a longer run are as good as any).
    labels : sequence of str, length rows
    name : str
        What the relation is, for tables and figures.

    Returns
    -------
    RelationFit

    Raises
    ------
    InsufficientDataError
        Fewer than 3 rows with finite values and errors (a line through two points has no
        error).
    InvalidArgumentError
        Mismatched lengths or units.
    """
    if not (len(x) == len(y) == len(labels)):
        raise InvalidArgumentError(
            f"x, y and labels must have one entry per row; got {len(x)}, {len(y)}, {len(labels)}"
        )
    units = {e.unit for e in (*x, *y)}
    if len(units) > 1:
        raise InvalidArgumentError(
            f"every row must be bootstrapped the same way; got units {sorted(units)}"
        )
    xv = np.array([e.estimate for e in x], dtype=np.float64)
    yv = np.array([e.estimate for e in y], dtype=np.float64)
    sx = np.array([e.error for e in x], dtype=np.float64)
    sy = np.array([e.error for e in y], dtype=np.float64)
    keep = np.isfinite(xv) & np.isfinite(yv) & np.isfinite(sx) & np.isfinite(sy) & (sy > 0)
    if np.count_nonzero(keep) < 3:
        raise InsufficientDataError(
            f"{name}: a line needs at least 3 rows with finite values and errors; got "
            f"{int(np.count_nonzero(keep))} of {keep.size}"
        )
    a, b = _line(xv[keep], yv[keep], sx[keep], sy[keep])
    resid = (yv - a - b * xv) / np.sqrt(sy**2 + (b * sx) ** 2)
    dof = int(np.count_nonzero(keep)) - 2
    chi2_dof = float(np.sum(resid[keep] ** 2) / dof) if dof > 0 else float("nan")
    scale = max(1.0, float(np.sqrt(chi2_dof))) if np.isfinite(chi2_dof) else 1.0
    used = np.flatnonzero(keep)
    n_common = min(np.asarray(e.samples).size for i in used for e in (x[i], y[i]))
    xs = np.stack([np.asarray(x[i].samples, dtype=np.float64)[:n_common] for i in used], axis=1)
    ys = np.stack([np.asarray(y[i].samples, dtype=np.float64)[:n_common] for i in used], axis=1)
    good = np.isfinite(xs).all(axis=1) & np.isfinite(ys).all(axis=1)
    reps = np.array(
        [_line(xs[k], ys[k], sx[keep], sy[keep]) for k in np.flatnonzero(good)]
    ).reshape(-1, 2)
    a_err, b_err = reps.std(axis=0, ddof=1) if reps.shape[0] > 1 else (np.nan, np.nan)
    return RelationFit(
        name=name,
        a=a,
        b=b,
        a_error=float(a_err) * scale,
        b_error=float(b_err) * scale,
        error_scale=scale,
        chi2_dof=chi2_dof,
        residual_sigma=resid,
        x=xv,
        y=yv,
        x_error=sx,
        y_error=sy,
        labels=tuple(labels),
        x_span=float(np.ptp(xv[keep])),
        error_unit=units.pop(),
        n_replicates=int(np.count_nonzero(good)),
        n_failed=int(np.count_nonzero(~good)),
    )
