"""The null-stress test of paper Sec. V (Fig. NullStress): stress ratios at random locations.

The null-stress law (paper Eqn. NullStressLaw) is ``sigma_xx = mu sigma_xy + eta sigma_yy``; with
left-right symmetry mu = 0 and the stress obeys the wave equation (Eqn. WaveEqn) with speed of
light ``c = sqrt(eta)``, so a point force makes light cones at ``x = +-c |y|``, i.e. at the angle
``phi = atan(sqrt(eta))`` from the vertical. The test: at random locations away from the source
and the walls, compare ``sigma_xx / sigma_yy`` with ``sigma_xy / sigma_yy`` of the
ensemble-averaged (coarse-grained) stress. Under the law the first ratio is the constant eta
whatever the second; an elastic solid instead gives a ratio that depends on position, with two
distinct values at zero shear in a strip with floor and ceiling (paper: ~0.4 below/above the
source, ~10 half a period away, where sigma_yy is nearly zero).

Functions here are pure: they take stress values (or a callable giving them) and a seeded
Generator; they know nothing about packs, stores or figures.

Default sampling rule (``w`` = coarse-graining radius, the paper uses w = 4 d):

- at least ``w + 1`` d from the source (minimum image in x if a period is given), so that the
  coarse-graining disk stays one bead diameter clear of the forced bead and its own contacts.
  (``2 w`` would leave no points on the column below and above the source in the paper's
  22 d x 22 d box, where the ~0.4 zero-shear branch lives);
- at least ``w`` from the floor and the ceiling (or free top), so the disk does not cross them;
- points with ``|sigma_yy|`` below 1 % of the largest ``|sigma_yy|`` in the sample are dropped,
  as the paper drops them from its figure: there the ratios are dominated by noise (in an
  averaged pack) or by the zero of sigma_yy (in the elastic strip). The count is reported.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.seeding import as_generator

__all__ = [
    "NullStressFit",
    "StressRatioSample",
    "ZeroShearBranch",
    "fit_null_stress",
    "sample_locations",
    "stress_ratio_sample",
    "stress_ratios",
    "zero_shear_branches",
]

DEFAULT_MIN_SIGMA_YY_FRACTION = 0.01


def _finite_float(value: float, name: str, *, positive: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise InvalidArgumentError(f"{name} must be a finite number; got {value!r}") from err
    if not math.isfinite(v) or (positive and v <= 0):
        kind = "a positive finite number" if positive else "a finite number"
        raise InvalidArgumentError(f"{name} must be {kind}; got {value!r}")
    return v


def _range(value: tuple[float, float], name: str) -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in value)
    except (TypeError, ValueError) as err:
        raise InvalidArgumentError(f"{name} must be a pair (low, high); got {value!r}") from err
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise InvalidArgumentError(f"{name} must be finite with low < high; got {value!r}")
    return lo, hi


def sample_locations(
    seed: int | np.random.Generator,
    n_points: int,
    *,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    source: tuple[float, float] = (0.0, 0.0),
    coarse_graining_radius: float = 4.0,
    min_source_distance: float | None = None,
    wall_margin: float | None = None,
    period: float | None = None,
) -> np.ndarray:
    """Uniform random locations away from the source and the walls.

    Parameters
    ----------
    seed : int or numpy.random.Generator
        Source of randomness (see :func:`isostatic.seeding.as_generator`).
    n_points : int
        Number of locations (>= 1).
    x_range : (float, float)
        Sampling window in x (bead diameters); one period for a periodic pack.
    y_range : (float, float)
        Floor and ceiling (or free top) heights.
    source : (float, float)
        Forcing point.
    coarse_graining_radius : float
        w (> 0); sets the defaults below.
    min_source_distance : float, optional
        Minimum distance to the source; default ``w + 1``.
    wall_margin : float, optional
        Minimum distance to the floor and the ceiling; default ``w``.
    period : float, optional
        x period for minimum-image distances to the source (None: not periodic).

    Returns
    -------
    ndarray, shape (n_points, 2)
        Locations, uniformly distributed on the allowed part of the window.

    Raises
    ------
    ValueError
        On a bad argument, or if the allowed region is empty (or below 1e-4 of the window).
    """
    rng = as_generator(seed)
    if not isinstance(n_points, (int, np.integer)) or isinstance(n_points, bool) or n_points < 1:
        raise InvalidArgumentError(f"n_points must be a positive integer; got {n_points!r}")
    x_lo, x_hi = _range(x_range, "x_range")
    y_lo, y_hi = _range(y_range, "y_range")
    sx, sy = (_finite_float(v, "source") for v in source)
    w = _finite_float(coarse_graining_radius, "coarse_graining_radius", positive=True)
    d_min = w + 1.0 if min_source_distance is None else min_source_distance
    d_min = _finite_float(d_min, "min_source_distance")
    margin = w if wall_margin is None else wall_margin
    margin = _finite_float(margin, "wall_margin")
    if d_min < 0:
        raise InvalidArgumentError(f"min_source_distance must be >= 0; got {min_source_distance!r}")
    if margin < 0:
        raise InvalidArgumentError(f"wall_margin must be >= 0; got {wall_margin!r}")
    if period is not None:
        period = _finite_float(period, "period", positive=True)
    lo, hi = y_lo + margin, y_hi - margin
    if not lo < hi:
        raise InvalidArgumentError(
            f"wall_margin = {margin} leaves no room between y_range = {(y_lo, y_hi)}"
        )

    out = np.empty((0, 2))
    batch = max(2 * int(n_points), 1024)
    drawn = 0
    # Rejection sampling keeps the distribution uniform on the allowed region.
    while out.shape[0] < n_points:
        pts = np.column_stack([rng.uniform(x_lo, x_hi, batch), rng.uniform(lo, hi, batch)])
        dx = pts[:, 0] - sx
        if period is not None:
            dx -= period * np.round(dx / period)
        ok = np.hypot(dx, pts[:, 1] - sy) >= d_min
        out = np.concatenate([out, pts[ok]])
        drawn += batch
        if drawn >= 1_000_000 and out.shape[0] < 1e-4 * drawn:
            raise InvalidArgumentError(
                f"min_source_distance = {d_min} excludes (almost) all of the window "
                f"x_range = {(x_lo, x_hi)}, y in [{lo}, {hi}]"
            )
    return out[:n_points]


def stress_ratios(
    sigma: np.ndarray, min_sigma_yy_fraction: float = DEFAULT_MIN_SIGMA_YY_FRACTION
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """sigma_xx / sigma_yy and sigma_xy / sigma_yy where |sigma_yy| is not too small.

    Parameters
    ----------
    sigma : ndarray, shape (k, 2, 2)
        Stress (compression positive; the ratios do not depend on the sign convention).
    min_sigma_yy_fraction : float
        Points with ``|sigma_yy| < min_sigma_yy_fraction * max |sigma_yy|`` (max over the k
        points) are dropped, in [0, 1).

    Returns
    -------
    ratio_xx, ratio_xy : ndarray, shape (m,)
        Ratios at the kept points.
    keep : ndarray of bool, shape (k,)
        Which points were kept (``k - m`` were dropped).
    """
    s = np.asarray(sigma, dtype=np.float64)
    if s.ndim != 3 or s.shape[1:] != (2, 2):
        raise InvalidArgumentError(f"sigma must have shape (k, 2, 2); got shape {s.shape}")
    if not np.all(np.isfinite(s)):
        raise InvalidArgumentError("sigma must be finite")
    frac = _finite_float(min_sigma_yy_fraction, "min_sigma_yy_fraction")
    if not 0.0 <= frac < 1.0:
        raise InvalidArgumentError(
            f"min_sigma_yy_fraction must be in [0, 1); got {min_sigma_yy_fraction!r}"
        )
    syy = s[:, 1, 1]
    scale = np.abs(syy).max() if syy.size else 0.0
    keep = (np.abs(syy) >= frac * scale) & (syy != 0.0)
    return s[keep, 0, 0] / syy[keep], s[keep, 0, 1] / syy[keep], keep


@dataclass(frozen=True, eq=False)
class StressRatioSample:
    """Stress ratios at random locations (see :func:`stress_ratio_sample`).

    Attributes
    ----------
    points : ndarray, shape (k, 2)
        All drawn locations.
    sigma : ndarray, shape (k, 2, 2)
        Stress at them.
    keep : ndarray of bool, shape (k,)
        Locations kept (|sigma_yy| >= threshold).
    ratio_xx, ratio_xy : ndarray, shape (m,)
        sigma_xx / sigma_yy and sigma_xy / sigma_yy at the kept locations.
    n_dropped : int
        ``k - m``.
    threshold : float
        The absolute |sigma_yy| below which points were dropped.
    min_source_distance, wall_margin, min_sigma_yy_fraction : float
        The rule used.
    """

    points: np.ndarray
    sigma: np.ndarray
    keep: np.ndarray
    ratio_xx: np.ndarray
    ratio_xy: np.ndarray
    n_dropped: int
    threshold: float
    min_source_distance: float
    wall_margin: float
    min_sigma_yy_fraction: float


def stress_ratio_sample(
    stress: Callable[[np.ndarray], np.ndarray],
    seed: int | np.random.Generator,
    n_points: int,
    *,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    source: tuple[float, float] = (0.0, 0.0),
    coarse_graining_radius: float = 4.0,
    min_source_distance: float | None = None,
    wall_margin: float | None = None,
    period: float | None = None,
    min_sigma_yy_fraction: float = DEFAULT_MIN_SIGMA_YY_FRACTION,
) -> StressRatioSample:
    """Draw locations with :func:`sample_locations`, evaluate ``stress`` there, form the ratios.

    Parameters
    ----------
    stress : callable
        ``stress(points (k, 2)) -> (k, 2, 2)``: the (ensemble-averaged, coarse-grained with
        radius w) stress field, e.g. a mean of ``coarse_grained_stress`` over realisations,
        ``ElasticStrip.averaged_stress`` with radius w, or an interpolant of a gridded mean.
    seed, n_points, x_range, y_range, source, coarse_graining_radius, min_source_distance,
    wall_margin, period
        As for :func:`sample_locations` (defaults: w + 1 from the source, w from the walls).
    min_sigma_yy_fraction : float
        As for :func:`stress_ratios` (default 0.01).

    Returns
    -------
    StressRatioSample
    """
    w = _finite_float(coarse_graining_radius, "coarse_graining_radius", positive=True)
    d_min = w + 1.0 if min_source_distance is None else float(min_source_distance)
    margin = w if wall_margin is None else float(wall_margin)
    pts = sample_locations(
        seed,
        n_points,
        x_range=x_range,
        y_range=y_range,
        source=source,
        coarse_graining_radius=w,
        min_source_distance=d_min,
        wall_margin=margin,
        period=period,
    )
    sigma = np.asarray(stress(pts), dtype=np.float64)
    if sigma.shape != (pts.shape[0], 2, 2):
        raise InvalidArgumentError(
            f"stress(points) must return shape ({pts.shape[0]}, 2, 2); got {sigma.shape}"
        )
    rxx, rxy, keep = stress_ratios(sigma, min_sigma_yy_fraction)
    threshold = float(min_sigma_yy_fraction) * float(np.abs(sigma[:, 1, 1]).max())
    return StressRatioSample(
        points=pts,
        sigma=sigma,
        keep=keep,
        ratio_xx=rxx,
        ratio_xy=rxy,
        n_dropped=int(pts.shape[0] - keep.sum()),
        threshold=threshold,
        min_source_distance=d_min,
        wall_margin=margin,
        min_sigma_yy_fraction=float(min_sigma_yy_fraction),
    )


def _ratio_arrays(ratio_xx: np.ndarray, ratio_xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rxx = np.asarray(ratio_xx, dtype=np.float64)
    rxy = np.asarray(ratio_xy, dtype=np.float64)
    if rxx.ndim != 1 or rxy.shape != rxx.shape:
        raise InvalidArgumentError(
            f"ratio_xx and ratio_xy must be 1-D of equal length; got {rxx.shape}, {rxy.shape}"
        )
    if not (np.all(np.isfinite(rxx)) and np.all(np.isfinite(rxy))):
        raise InvalidArgumentError("ratio_xx and ratio_xy must be finite")
    return rxx, rxy


@dataclass(frozen=True)
class NullStressFit:
    """Fits of the null-stress law to stress ratios (see :func:`fit_null_stress`).

    Attributes
    ----------
    n : int
        Number of points.
    eta, eta_stderr : float
        mu = 0 law ``sigma_xx / sigma_yy = eta``: the mean ratio and its standard error
        ``std(ddof=1) / sqrt(n)``.
    mu_free_mu, mu_free_mu_stderr, mu_free_eta, mu_free_eta_stderr : float
        Least squares ``sigma_xx / sigma_yy = mu sigma_xy / sigma_yy + eta`` with standard
        errors from the residuals (``s^2 = RSS / (n - 2)`` times ``(X^T X)^{-1}``).
    residual_std : float
        sqrt(RSS / (n - 2)) of the mu-free fit.
    relative_spread : float
        ``std(ratio_xx, ddof=1) / |eta|``.
    max_relative_deviation : float
        ``max |ratio_xx - eta| / |eta|`` (the paper: up to 25 % for sequential packs).
    speed_of_light : float
        c = sqrt(eta) of Eqn. WaveEqn (nan if eta <= 0: the law then is not hyperbolic).
    light_cone_angle, light_cone_angle_stderr : float
        ``phi = atan(sqrt(eta))`` from the vertical, degrees (as ``LightCone.phi``), and its
        standard error propagated from ``eta_stderr`` (nan if eta <= 0).
    """

    n: int
    eta: float
    eta_stderr: float
    mu_free_mu: float
    mu_free_mu_stderr: float
    mu_free_eta: float
    mu_free_eta_stderr: float
    residual_std: float
    relative_spread: float
    max_relative_deviation: float
    speed_of_light: float
    light_cone_angle: float
    light_cone_angle_stderr: float

    def as_dict(self) -> dict[str, float]:
        """Plain floats and ints, e.g. for a JSON result."""
        return {k: (int(v) if k == "n" else float(v)) for k, v in self.__dict__.items()}


def fit_null_stress(ratio_xx: np.ndarray, ratio_xy: np.ndarray) -> NullStressFit:
    """Fit eta (mu = 0) and (mu, eta) of the null-stress law to stress ratios.

    Parameters
    ----------
    ratio_xx, ratio_xy : ndarray, shape (n,)
        sigma_xx / sigma_yy and sigma_xy / sigma_yy at n >= 3 locations.

    Returns
    -------
    NullStressFit

    Raises
    ------
    ValueError
        If n < 3, the arrays differ in shape or are not finite, or ratio_xy is constant (mu is
        then undetermined).
    """
    rxx, rxy = _ratio_arrays(ratio_xx, ratio_xy)
    n = rxx.size
    if n < 3:
        raise InvalidArgumentError(f"ratio_xx needs at least 3 points for the fits; got {n}")
    eta = float(rxx.mean())
    std = float(rxx.std(ddof=1))
    eta_se = std / math.sqrt(n)

    xc = rxy - rxy.mean()
    sxx = float(xc @ xc)
    if not sxx > 0:
        raise InvalidArgumentError("ratio_xy is constant: mu of the mu-free fit is undetermined")
    mu = float(xc @ (rxx - eta)) / sxx
    eta_free = eta - mu * float(rxy.mean())
    resid = rxx - (mu * rxy + eta_free)
    s2 = float(resid @ resid) / (n - 2)
    mu_se = math.sqrt(s2 / sxx)
    eta_free_se = math.sqrt(s2 * (1.0 / n + float(rxy.mean()) ** 2 / sxx))

    if eta > 0:
        c = math.sqrt(eta)
        phi = math.degrees(math.atan(c))
        # d phi / d eta = 1 / (2 sqrt(eta) (1 + eta))
        phi_se = math.degrees(eta_se / (2.0 * c * (1.0 + eta)))
    else:
        c = phi = phi_se = math.nan
    scale = abs(eta)
    return NullStressFit(
        n=n,
        eta=eta,
        eta_stderr=eta_se,
        mu_free_mu=mu,
        mu_free_mu_stderr=mu_se,
        mu_free_eta=eta_free,
        mu_free_eta_stderr=eta_free_se,
        residual_std=math.sqrt(s2),
        relative_spread=std / scale if scale > 0 else math.inf,
        max_relative_deviation=float(np.abs(rxx - eta).max()) / scale if scale > 0 else math.inf,
        speed_of_light=c,
        light_cone_angle=phi,
        light_cone_angle_stderr=phi_se,
    )


@dataclass(frozen=True)
class ZeroShearBranch:
    """One cluster of sigma_xx / sigma_yy values at (nearly) zero shear ratio.

    Attributes
    ----------
    median, geometric_mean : float
        Centre of the branch (the geometric mean carries the branch's sign).
    minimum, maximum : float
        Extent of the branch.
    count : int
        Points in it.
    """

    median: float
    geometric_mean: float
    minimum: float
    maximum: float
    count: int


def zero_shear_branches(
    ratio_xx: np.ndarray,
    ratio_xy: np.ndarray,
    tol: float = 0.05,
    gap_factor: float = 2.0,
) -> tuple[ZeroShearBranch, ...]:
    """Distinct values of sigma_xx / sigma_yy where |sigma_xy / sigma_yy| <= tol.

    The selected ratios are clustered in log space by single linkage: sorted by ``log |r|``
    (separately for each sign), a new branch starts wherever two neighbours differ by more than
    a factor ``gap_factor``. Under the null-stress law there is one branch (eta); the elastic
    strip with floor and ceiling has two (paper: ~0.4 on the column through the source, ~10 half
    a period away).

    Parameters
    ----------
    ratio_xx, ratio_xy : ndarray, shape (n,)
        The ratios (finite).
    tol : float
        Zero-shear window on |sigma_xy / sigma_yy| (> 0).
    gap_factor : float
        Smallest ratio between neighbouring values that separates two branches (> 1).

    Returns
    -------
    tuple of ZeroShearBranch
        Sorted by median; empty if no point has |ratio_xy| <= tol.
    """
    rxx, rxy = _ratio_arrays(ratio_xx, ratio_xy)
    tol = _finite_float(tol, "tol", positive=True)
    gap = _finite_float(gap_factor, "gap_factor")
    if not gap > 1.0:
        raise InvalidArgumentError(f"gap_factor must be > 1; got {gap_factor!r}")
    sel = rxx[np.abs(rxy) <= tol]
    branches: list[ZeroShearBranch] = []
    zeros = sel[sel == 0.0]
    if zeros.size:
        branches.append(ZeroShearBranch(0.0, 0.0, 0.0, 0.0, int(zeros.size)))
    for sign in (1.0, -1.0):
        vals = np.sort(np.abs(sel[np.sign(sel) == sign]))
        if vals.size == 0:
            continue
        logs = np.log(vals)
        cuts = np.flatnonzero(np.diff(logs) > math.log(gap)) + 1
        for group in np.split(vals, cuts):
            signed = sign * group
            branches.append(
                ZeroShearBranch(
                    median=float(np.median(signed)),
                    geometric_mean=float(sign * np.exp(np.log(group).mean())),
                    minimum=float(signed.min()),
                    maximum=float(signed.max()),
                    count=int(group.size),
                )
            )
    return tuple(sorted(branches, key=lambda b: b.median))
