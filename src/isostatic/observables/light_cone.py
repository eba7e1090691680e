"""Light-cone angles of realisation-averaged (mean or median) response profiles, at one depth
(:func:`light_cone_angle`) or fitted over several depths (:func:`light_cone_depths`), and the
tail of the response magnitudes (:func:`response_tail`).

Angular resolution (derived here, tested): ``phi = atan(x_peak / depth)``, so
``d phi / d x_peak = cos^2(phi) / depth``. A peak located to within one bin of width h has a
position error uniform over the bin, standard deviation ``h / sqrt(12)``; hence
``resolution = h cos^2(phi) / (sqrt(12) depth)`` (radians). The two peaks of a symmetric profile
on a grid symmetric about x = 0 have the same quantisation error, so averaging them does not
reduce it (no 1/sqrt(2)).

Why the median (design note "When averages do not exist"): where realisations have a heavy tail
(tail exponent of the per-realisation magnitudes below 2, or the largest 1 % of realisations
carrying more than half of the total |G|), the mean profile is ruled by a few realisations and does
not settle as realisations are added; the bin-wise median does.

The response G, its sign convention (a compressive downward response has negative G_y) and
its line-integral identity are defined in :mod:`isostatic.observables.response`.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.observables.response import DepthProfile, _check_positive, _stack_profiles
from isostatic.seeding import as_generator

__all__ = [
    "ConeDepthFit",
    "LightCone",
    "ResponseTail",
    "angular_resolution",
    "light_cone_angle",
    "light_cone_depths",
    "response_tail",
]

STATISTICS = ("mean", "median")


def _centre(arr: np.ndarray, statistic: str) -> np.ndarray:
    """Bin-wise mean or median over realisations (axis 0), ignoring NaN rows."""
    if statistic == "mean":
        return np.nanmean(arr, axis=0) if np.isnan(arr).any() else arr.mean(axis=0)
    return np.nanmedian(arr, axis=0) if np.isnan(arr).any() else np.median(arr, axis=0)


def angular_resolution(phi_deg: float, bin_width: float, depth: float) -> float:
    """Bin-resolution error of a light-cone angle, degrees: ``h cos^2(phi) / (sqrt(12) depth)``.

    See the module docstring for the derivation.
    """
    c = math.cos(math.radians(phi_deg))
    return math.degrees(bin_width * c * c / (math.sqrt(12.0) * depth))


# ---------------------------------------------------------------------------- light cones
@dataclasses.dataclass(frozen=True)
class LightCone:
    """Light-cone angle of a realisation-averaged profile.

    Attributes
    ----------
    phi : float
        Angle (degrees) from the vertical, ``x_peak = depth * tan(phi)`` with
        ``x_peak = (|x_left| + x_right) / 2``; for a single central peak, the angle of that peak.
    phi_error : float
        ``sqrt(bootstrap_std**2 + resolution**2)`` (degrees).
    phi_left, phi_right : float
        Angles of the two peaks separately (degrees; nan for a single peak).
    x_left, x_right : float
        Refined peak positions (nan for a single peak).
    bootstrap_std : float
        Standard deviation of phi over bootstrap resamples of the realisations (degrees).
    resolution : float
        Bin-resolution contribution, ``bin_width / sqrt(12)`` in x propagated to phi (degrees).
    status : str
        ``"two_peaks"``, ``"single_peak"``, or ``"zero_everywhere"`` (the combined profile is
        zero in every bin, e.g. the median of sparse realisations: phi is NaN).
    single_peak_fraction : float
        Fraction of bootstrap resamples without two peaks.
    n_realisations, n_bootstrap : int
    """

    phi: float
    phi_error: float
    phi_left: float
    phi_right: float
    x_left: float
    x_right: float
    bootstrap_std: float
    resolution: float
    status: str
    single_peak_fraction: float
    n_realisations: int
    n_bootstrap: int


def _refine(x: np.ndarray, y: np.ndarray, k: int, lo: int, hi: int) -> float:
    """Parabolic refinement of the maximum at bin k using neighbours within [lo, hi)."""
    if k - 1 < lo or k + 1 >= hi:
        return float(x[k])
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    curvature = y0 - 2.0 * y1 + y2
    if curvature >= 0.0:
        return float(x[k])
    h = x[k + 1] - x[k]
    offset = 0.5 * (y0 - y2) / curvature
    return float(x[k] + h * np.clip(offset, -0.5, 0.5))


def _peaks(mean: np.ndarray, x: np.ndarray, window: float) -> tuple[str, float, float, float]:
    """Classify the oriented mean profile; return (status, x_left, x_right, x_single)."""
    left = np.flatnonzero(x < -window)
    right = np.flatnonzero(x > window)
    k_max = int(np.argmax(mean))
    x_single = _refine(x, mean, k_max, 0, x.size)
    if left.size == 0 or right.size == 0:
        return "single_peak", np.nan, np.nan, x_single
    k_l = int(left[np.argmax(mean[left])])
    k_r = int(right[np.argmax(mean[right])])
    between = mean[k_l + 1 : k_r]
    # Two light cones need a dip between the peaks; otherwise the side maxima are the shoulders
    # of one central peak.
    two = (
        between.size > 0
        and between.min() < min(mean[k_l], mean[k_r])
        and mean[k_l + 1] < mean[k_l]
        and mean[k_r - 1] < mean[k_r]
    )
    if not two:
        return "single_peak", np.nan, np.nan, x_single
    x_l = _refine(x, mean, k_l, 0, int(left[-1]) + 1)
    x_r = _refine(x, mean, k_r, int(right[0]), x.size)
    return "two_peaks", x_l, x_r, x_single


def _checked_cone_inputs(profiles, bin_centres, depth, component, central_window, n_bootstrap,
                         orientation, statistic):  # fmt: skip
    """Validated inputs of :func:`light_cone_angle`: ``(arr (R, nbins), x (nbins,), depth)``."""
    arr = _stack_profiles(profiles)
    if arr.ndim == 3:
        if component not in (0, 1):
            raise InvalidArgumentError(f"component must be 0 or 1; got {component!r}")
        arr = arr[:, :, component]
    r, nbins = arr.shape
    x = np.asarray(bin_centres, dtype=np.float64)
    if x.shape != (nbins,):
        raise InvalidArgumentError(f"bin_centres must have shape ({nbins},); got {x.shape}")
    if nbins < 3:
        raise InvalidArgumentError(f"profiles need at least 3 bins; got nbins = {nbins}")
    steps = np.diff(x)
    if not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0) or steps[0] <= 0:
        raise InvalidArgumentError("bin_centres must be increasing and equally spaced")
    depth = _check_positive("depth", depth)
    if not (np.isfinite(central_window) and central_window >= 0):
        raise InvalidArgumentError(
            f"central_window must be finite and >= 0; got {central_window!r}"
        )
    if not (isinstance(n_bootstrap, (int, np.integer)) and n_bootstrap >= 0):
        raise InvalidArgumentError(f"n_bootstrap must be a non-negative int; got {n_bootstrap!r}")
    if orientation not in ("auto", "positive", "negative"):
        raise InvalidArgumentError(
            f"orientation must be 'auto', 'positive' or 'negative'; got {orientation!r}"
        )
    if statistic not in STATISTICS:
        raise InvalidArgumentError(f"statistic must be one of {STATISTICS}; got {statistic!r}")
    if not np.all(np.isfinite(arr)):
        raise InvalidArgumentError("profiles must be finite")
    if not np.any(arr):
        # Issue 13: an all-zero average has its "peaks" at the first bins and would give a
        # believable angle (atan(first bin centre / depth)); there is nothing to measure.
        raise InvalidArgumentError(
            f"every profile is zero in all {nbins} bins (no contact in the strip of any of the "
            f"{r} realisations): no light cone can be measured; check strip_height and depth"
        )
    return arr, x, depth


def _cone_angle(m: np.ndarray, x: np.ndarray, window: float, depth: float):
    """``(status, phi, x_left, x_right, x_single)`` of one oriented combined profile ``m``."""
    if not np.any(m):
        # A median of sparse realisations (a few force chains each) can vanish in every
        # bin; its argmax would be the first bin, a believable but meaningless angle.
        nan = float("nan")
        return "zero_everywhere", nan, nan, nan, nan
    status, x_l, x_r, x_s = _peaks(m, x, window)
    if status == "two_peaks":
        phi = np.degrees(np.arctan(0.5 * (abs(x_l) + x_r) / depth))
        return status, float(phi), x_l, x_r, x_s
    return status, float(np.degrees(np.arctan(abs(x_s) / depth))), x_l, x_r, x_s


def light_cone_angle(
    profiles: np.ndarray | Sequence[DepthProfile],
    bin_centres: np.ndarray,
    depth: float,
    *,
    seed: int | np.random.SeedSequence | np.random.Generator = 0,
    n_bootstrap: int = 200,
    component: int = 1,
    central_window: float = 0.0,
    orientation: str = "auto",
    statistic: str = "mean",
) -> LightCone:
    """Angle of the two light-cone peaks of the realisation-averaged profile.

    Method: average (``statistic="mean"``) or take the bin-wise median (``"median"``) of the
    chosen component over realisations and orient it so that its sum is positive
    (``orientation="auto"``; G_y of a downward compressive response is negative). On
    each side of x = 0, outside ``|x| <= central_window * depth``, take the maximum and refine it
    by a parabola through it and its two neighbours (shift clipped to half a bin). The profile
    has two peaks when both side maxima are local maxima with a lower dip between them;
    otherwise it is classified ``"single_peak"`` and phi is the angle of the global maximum.
    ``phi = atan(((|x_left| + x_right) / 2) / depth)``. The uncertainty combines in quadrature
    the standard deviation of phi over ``n_bootstrap`` resamples of the realisations (rows drawn
    with replacement) and the bin resolution ``bin_width / sqrt(12)`` propagated to phi.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins) or (R, nbins, 2), or a sequence of DepthProfile
    bin_centres : ndarray, shape (nbins,)
        Equally spaced, relative to the forcing point.
    depth : float
        Depth of the profiles below the forcing point (> 0), same length unit as the bins.
    seed : int, SeedSequence or Generator
        For the bootstrap.
    n_bootstrap : int
        Number of bootstrap resamples (0 to skip: bootstrap_std = 0).
    component : {0, 1}
        Which component of a (R, nbins, 2) array to use (default G_y).
    central_window : float
        Half-width of the excluded central window, as a fraction of depth (>= 0).
    orientation : {"auto", "positive", "negative"}
        ``"positive"`` looks for maxima of the profile, ``"negative"`` for minima.
    statistic : {"mean", "median"}
        How realisations are combined bin by bin (the median resists heavy tails).

    Returns
    -------
    LightCone
    """
    arr, x, depth = _checked_cone_inputs(
        profiles, bin_centres, depth, component, central_window, n_bootstrap, orientation,
        statistic,
    )  # fmt: skip
    r = arr.shape[0]
    rng = as_generator(seed)
    mean = _centre(arr, statistic)
    if orientation == "auto":
        sign = -1.0 if mean.sum() < 0 else 1.0
    else:
        sign = 1.0 if orientation == "positive" else -1.0
    window = central_window * depth

    status, phi, x_l, x_r, _ = _cone_angle(sign * mean, x, window, depth)
    boot = np.empty(n_bootstrap)
    singles = 0
    for b in range(n_bootstrap):
        rows = rng.integers(0, r, size=r)
        s_b, phi_b, *_ = _cone_angle(sign * _centre(arr[rows], statistic), x, window, depth)
        boot[b] = phi_b
        singles += s_b != "two_peaks"
    finite = boot[np.isfinite(boot)]
    boot_std = float(np.std(finite, ddof=1)) if finite.size > 1 else 0.0
    h = float(x[1] - x[0])
    resolution = angular_resolution(phi, h, depth)
    if status == "two_peaks":
        phi_l = float(np.degrees(np.arctan(abs(x_l) / depth)))
        phi_r = float(np.degrees(np.arctan(x_r / depth)))
    else:
        phi_l = phi_r = float("nan")
    return LightCone(
        phi=phi,
        phi_error=float(np.hypot(boot_std, resolution)),
        phi_left=phi_l,
        phi_right=phi_r,
        x_left=float(x_l),
        x_right=float(x_r),
        bootstrap_std=boot_std,
        resolution=resolution,
        status=status,
        single_peak_fraction=float(singles / n_bootstrap) if n_bootstrap else 0.0,
        n_realisations=int(r),
        n_bootstrap=int(n_bootstrap),
    )


# ---------------------------------------------------------------------------- several depths
@dataclasses.dataclass(frozen=True, eq=False)
class ConeDepthFit:
    """Light-cone angle from the peak positions at several depths (a line through the forcing
    point, ``x_peak = slope * depth``).

    Attributes
    ----------
    phi, phi_error : float
        ``atan(slope)`` and its error (degrees); NaN when fewer than 2 depths have two peaks.
    slope, slope_error : float
        Fitted ``x_peak / depth`` and ``hypot(slope_bootstrap_std, slope_resolution)``.
    slope_bootstrap_std : float
        Standard deviation of the slope over bootstrap resamples of the realisations (rows drawn
        jointly at all depths, so the correlation between depths is kept).
    slope_resolution : float
        Bin quantisation ``h / sqrt(12)`` per depth, taken independent between depths,
        propagated through the weighted fit.
    chi2_dof : float
        ``sum w (x_peak - slope depth)^2 / (n_used - 1)`` with ``w = 1 / x_peak_error^2``
        (NaN for fewer than 2 depths used).
    depths : ndarray, shape (D,)
    x_peak, x_peak_error : ndarray, shape (D,)
        ``(|x_left| + x_right) / 2`` at each depth (NaN without two peaks) and
        ``hypot(bootstrap std, h / sqrt(12))``.
    phi_by_depth : ndarray, shape (D,)
        ``atan(x_peak / depth)`` (degrees).
    status : tuple of str, length D
        ``"two_peaks"``, ``"single_peak"``, ``"near_edge"``, ``"zero_everywhere"`` or
        ``"too_few_realisations"``.
    used : ndarray, shape (D,), bool
        Depths that entered the fit.
    n_realisations : ndarray, shape (D,), int
        Realisations with a finite profile at each depth.
    statistic : str
    n_bootstrap : int
    """

    phi: float
    phi_error: float
    slope: float
    slope_error: float
    slope_bootstrap_std: float
    slope_resolution: float
    chi2_dof: float
    depths: np.ndarray
    x_peak: np.ndarray
    x_peak_error: np.ndarray
    phi_by_depth: np.ndarray
    status: tuple
    used: np.ndarray
    n_realisations: np.ndarray
    statistic: str
    n_bootstrap: int


def _slope(d: np.ndarray, x: np.ndarray, w: np.ndarray) -> float:
    return float(np.sum(w * d * x) / np.sum(w * d * d))


def _checked_depth_inputs(profiles, bin_centres, depths, component, statistic, orientation,
                          central_window, n_bootstrap, edge_fraction):  # fmt: skip
    """Validated inputs of :func:`light_cone_depths`: ``(arr (R, D, nbins), x, depths (D,))``."""
    arr = np.asarray(profiles, dtype=np.float64)
    if arr.ndim == 4:
        if component not in (0, 1):
            raise InvalidArgumentError(f"component must be 0 or 1; got {component!r}")
        arr = arr[..., component]
    if arr.ndim != 3:
        raise InvalidArgumentError(
            f"profiles must have shape (R, D, nbins) or (R, D, nbins, 2); got {arr.shape}"
        )
    _, n_d, nbins = arr.shape
    d = np.asarray(depths, dtype=np.float64).reshape(-1)
    if d.shape != (n_d,) or not np.all(np.isfinite(d) & (d > 0)):
        raise InvalidArgumentError(f"depths must be {n_d} finite positive numbers; got {depths!r}")
    x = np.asarray(bin_centres, dtype=np.float64)
    if x.shape != (nbins,) or nbins < 3:
        raise InvalidArgumentError(
            f"bin_centres must have shape ({nbins},) with nbins >= 3; got {x.shape}"
        )
    steps = np.diff(x)
    if not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0) or steps[0] <= 0:
        raise InvalidArgumentError("bin_centres must be increasing and equally spaced")
    if statistic not in STATISTICS:
        raise InvalidArgumentError(f"statistic must be one of {STATISTICS}; got {statistic!r}")
    if orientation not in ("auto", "positive", "negative"):
        raise InvalidArgumentError(
            f"orientation must be 'auto', 'positive' or 'negative'; got {orientation!r}"
        )
    if not (np.isfinite(central_window) and central_window >= 0):
        raise InvalidArgumentError(
            f"central_window must be finite and >= 0; got {central_window!r}"
        )
    if not (isinstance(n_bootstrap, (int, np.integer)) and n_bootstrap >= 0):
        raise InvalidArgumentError(f"n_bootstrap must be a non-negative int; got {n_bootstrap!r}")
    if not (np.isfinite(edge_fraction) and 0 < edge_fraction <= 1):
        raise InvalidArgumentError(f"edge_fraction must lie in (0, 1]; got {edge_fraction!r}")
    return arr, x, d


def _depth_peaks(rows, arr, ok, signs, x, d, statistic, central_window, x_edge):
    """Peak position ``x_peak`` (D,) and status of every depth, from realisations ``rows``."""
    n_d = arr.shape[1]
    xp = np.full(n_d, np.nan)
    status = []
    for j in range(n_d):
        sel = rows[ok[rows, j]]
        if sel.size < 2:
            status.append("too_few_realisations")
            continue
        c = signs[j] * _centre(arr[sel, j], statistic)
        if not np.any(c):
            status.append("zero_everywhere")
            continue
        st, x_l, x_r, _ = _peaks(c, x, central_window * d[j])
        if st == "two_peaks" and 0.5 * (abs(x_l) + x_r) > x_edge:
            st = "near_edge"
        status.append(st)
        if st == "two_peaks":
            xp[j] = 0.5 * (abs(x_l) + x_r)
    return xp, status


def _depth_fit(xp, boot, x_err, d, quant):
    """Weighted fit ``x_peak = s * depth`` and its errors (see :class:`ConeDepthFit`).

    Returns ``(s, s_err, s_boot, s_res, chi2_dof, phi, phi_err)``; all NaN below 2 depths used.
    """
    used = np.isfinite(xp)
    n_bootstrap = boot.shape[0]
    nan = float("nan")
    if used.sum() < 2:
        s = s_err = s_boot = s_res = chi2 = phi = phi_err = nan
    else:
        w = 1.0 / x_err[used] ** 2
        du = d[used]
        s = _slope(du, xp[used], w)
        s_res = float(quant * np.sqrt(np.sum(w * w * du * du)) / np.sum(w * du * du))
        slopes = []
        for b in range(n_bootstrap):
            keep = used & np.isfinite(boot[b])
            if keep.sum() >= 2:
                slopes.append(_slope(d[keep], boot[b, keep], 1.0 / x_err[keep] ** 2))
        s_boot = float(np.std(slopes, ddof=1)) if len(slopes) > 1 else 0.0
        s_err = float(np.hypot(s_boot, s_res))
        chi2 = float(np.sum(w * (xp[used] - s * du) ** 2) / (used.sum() - 1))
        phi = float(np.degrees(np.arctan(s)))
        phi_err = float(np.degrees(s_err / (1.0 + s * s)))
    return s, s_err, s_boot, s_res, chi2, phi, phi_err


def light_cone_depths(
    profiles: np.ndarray,
    bin_centres: np.ndarray,
    depths: Sequence[float] | np.ndarray,
    *,
    statistic: str = "mean",
    seed: int | np.random.SeedSequence | np.random.Generator = 0,
    n_bootstrap: int = 200,
    component: int = 1,
    central_window: float = 0.0,
    orientation: str = "auto",
    edge_fraction: float = 0.8,
) -> ConeDepthFit:
    """Fit the light-cone peak positions at several depths with a line through the forcing point.

    At each depth the profile is combined over realisations (``statistic``), oriented and searched
    for two peaks exactly as in :func:`light_cone_angle`; ``x_peak = (|x_left| + x_right) / 2``.
    The depths with two peaks are fitted by weighted least squares with ``x_peak = s * depth``
    (the cones start at the forcing point), weights ``1 / x_peak_error^2``; ``phi = atan(s)``.

    Parameters
    ----------
    profiles : ndarray, shape (R, D, nbins) or (R, D, nbins, 2)
        One profile per realisation and depth; a row of NaN marks a realisation without a profile
        at that depth (e.g. the line would lie below the floor).
    bin_centres : ndarray, shape (nbins,)
        Equally spaced, relative to the forcing point (mean diameters).
    depths : sequence of float, length D
        Depths below the forcing point (> 0), same unit.
    statistic : {"mean", "median"}
    seed, n_bootstrap, component, central_window, orientation
        As in :func:`light_cone_angle` (``central_window`` is a fraction of each depth).
    edge_fraction : float
        A depth whose ``x_peak`` exceeds ``edge_fraction`` times the largest ``|bin centre|`` is
        left out of the fit (status ``"near_edge"``): on a periodic strip the cones of the
        neighbouring images overlap there and pull the peaks inwards.

    Returns
    -------
    ConeDepthFit
    """
    arr, x, d = _checked_depth_inputs(
        profiles, bin_centres, depths, component, statistic, orientation, central_window,
        n_bootstrap, edge_fraction,
    )  # fmt: skip
    r, n_d, _ = arr.shape
    x_edge = edge_fraction * float(np.max(np.abs(x)))
    ok = np.all(np.isfinite(arr), axis=2)  # (R, D)
    h = float(x[1] - x[0])
    quant = h / math.sqrt(12.0)
    signs = np.ones(n_d)
    for j in range(n_d):
        if orientation != "auto":
            signs[j] = 1.0 if orientation == "positive" else -1.0
        elif ok[:, j].any() and _centre(arr[ok[:, j], j], statistic).sum() < 0:
            signs[j] = -1.0

    def peaks(rows: np.ndarray) -> tuple[np.ndarray, list[str]]:
        return _depth_peaks(rows, arr, ok, signs, x, d, statistic, central_window, x_edge)

    rng = as_generator(seed)
    all_rows = np.arange(r)
    xp, status = peaks(all_rows)
    boot = np.full((n_bootstrap, n_d), np.nan)
    for b in range(n_bootstrap):
        boot[b], _ = peaks(rng.integers(0, r, size=r))
    spread = np.zeros(n_d)
    for j in range(n_d):
        c = boot[:, j][np.isfinite(boot[:, j])]
        if c.size > 1:
            spread[j] = float(np.std(c, ddof=1))
    x_err = np.hypot(spread, quant)
    used = np.isfinite(xp)
    phi_by_depth = np.degrees(np.arctan(xp / d))
    s, s_err, s_boot, s_res, chi2, phi, phi_err = _depth_fit(xp, boot, x_err, d, quant)
    return ConeDepthFit(
        phi=phi,
        phi_error=phi_err,
        slope=s,
        slope_error=s_err,
        slope_bootstrap_std=s_boot,
        slope_resolution=s_res,
        chi2_dof=chi2,
        depths=d,
        x_peak=xp,
        x_peak_error=x_err,
        phi_by_depth=phi_by_depth,
        status=tuple(status),
        used=used,
        n_realisations=ok.sum(axis=0).astype(np.int64),
        statistic=statistic,
        n_bootstrap=int(n_bootstrap),
    )


# ---------------------------------------------------------------------------- heavy tails
@dataclasses.dataclass(frozen=True)
class ResponseTail:
    """Tail of the per-realisation response magnitudes ``m = sum_bins |G| * bin_width``.

    Attributes
    ----------
    alpha, alpha_error : float
        Hill's tail exponent of m and its asymptotic error
        (:func:`~isostatic.statistics.hill_tail_exponent`).
    k, n : int
        Tail size and number of realisations.
    rule : str
        Tail-size rule (``"k = round(sqrt(n))"`` by default).
    top_fraction, top_share : float
        The largest ``top_fraction`` of the realisations (at least one) carry ``top_share`` of
        ``sum(m)``.
    dominated : bool
        ``top_share > share_limit`` or ``alpha < alpha_limit``: the mean profile is ruled by a few
        realisations and its error bars are unreliable. The bin-wise median is then the robust
        estimator where every realisation spreads over the line (lattices); where a single
        realisation is a few force chains (sequential packs) the median profile is ~0 away from
        the forcing point and shows no cones.
    criterion : str
        The definition of ``dominated`` with its limits.
    """

    alpha: float
    alpha_error: float
    k: int
    n: int
    rule: str
    top_fraction: float
    top_share: float
    dominated: bool
    criterion: str


def response_tail(
    profiles: np.ndarray | Sequence[DepthProfile],
    bin_width: float,
    *,
    component: int = 1,
    top_fraction: float = 0.01,
    k: int | None = None,
    share_limit: float = 0.5,
    alpha_limit: float = 2.0,
) -> ResponseTail:
    """Tail exponent and dominance of the per-realisation magnitudes of a response profile.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins) or (R, nbins, 2), or a sequence of DepthProfile
    bin_width : float
        Bin width (mean diameters); m is ``sum |G| * bin_width`` over the strip, the total
        |G| of a realisation along the line (>= 1 for a unit force carried to the floor).
    component : {0, 1}
    top_fraction : float
        Fraction of realisations whose share of ``sum(m)`` is reported (default 1 %).
    k : int, optional
        Hill tail size; default ``round(sqrt(R))``.
    share_limit, alpha_limit : float
        Dominance thresholds (defaults 0.5 and 2: half the total in 1 % of the realisations, or
        an infinite variance).

    Returns
    -------
    ResponseTail
    """
    from isostatic.statistics import hill_tail_exponent, top_share

    arr = _stack_profiles(profiles)
    if arr.ndim == 3:
        if component not in (0, 1):
            raise InvalidArgumentError(f"component must be 0 or 1; got {component!r}")
        arr = arr[:, :, component]
    bw = _check_positive("bin_width", bin_width)
    m = np.abs(arr).sum(axis=1) * bw
    tail = hill_tail_exponent(m, k)
    share = top_share(m, top_fraction)
    dominated = bool(share > share_limit or tail.alpha < alpha_limit)
    return ResponseTail(
        alpha=tail.alpha,
        alpha_error=tail.alpha_error,
        k=tail.k,
        n=tail.n,
        rule=tail.rule,
        top_fraction=float(top_fraction),
        top_share=share,
        dominated=dominated,
        criterion=(
            f"largest {top_fraction:.0%} of realisations carry > {share_limit:g} of sum|G|, "
            f"or Hill tail exponent < {alpha_limit:g}"
        ),
    )
