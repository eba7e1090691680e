"""Response vectors G, their depth profiles, light-cone angles and the noise function c.

The response of a pack to an applied force F (paper Sec. II, Eqn. DefineG) is, for each contact,

    G_ij = f_ij / |F| * R_ij * n_ij (n_ij . F_hat),

located at the contact point; R_ij is the centre-to-centre length in mean bead diameters and
f_ij > 0 is compressive. G is quadratic in n_ij, so it does not depend on the orientation of a
contact. Summing G with the coarse-graining weights gives ``F_hat . sigma / |F|`` (Eqn.
ProportionalStress), so with the paper's sign convention (compression positive) a compressive
downward response has **negative** G_y: for the paper's 3-bead example G_A = (-1/4, -sqrt3/4).

Line-integral identity used throughout (and tested): along a horizontal line between the forcing
point and the floor, ``integral dx G_y = -F_hat . T / |F|`` where T is the force the material
above the line exerts on the material below it. For a unit force that is carried entirely to a
floor, ``T = F`` and the integral is **-1** whatever the direction of F.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence

import numpy as np

from isostatic.observables.response import DepthProfile, _check_positive, _stack_profiles
from isostatic.seeding import as_generator

__all__ = ["LightCone", "light_cone_angle"]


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
        ``"two_peaks"`` or ``"single_peak"``.
    single_peak_fraction : float
        Fraction of bootstrap resamples classified as a single peak.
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
) -> LightCone:
    """Angle of the two light-cone peaks of the realisation-averaged profile.

    Method: average the chosen component over realisations and orient it so that its sum is
    positive (``orientation="auto"``; G_y of a downward compressive response is negative). On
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

    Returns
    -------
    LightCone
    """
    arr = _stack_profiles(profiles)
    if arr.ndim == 3:
        if component not in (0, 1):
            raise ValueError(f"component must be 0 or 1; got {component!r}")
        arr = arr[:, :, component]
    r, nbins = arr.shape
    x = np.asarray(bin_centres, dtype=np.float64)
    if x.shape != (nbins,):
        raise ValueError(f"bin_centres must have shape ({nbins},); got {x.shape}")
    if nbins < 3:
        raise ValueError(f"profiles need at least 3 bins; got nbins = {nbins}")
    steps = np.diff(x)
    if not np.allclose(steps, steps[0], rtol=1e-9, atol=0.0) or steps[0] <= 0:
        raise ValueError("bin_centres must be increasing and equally spaced")
    depth = _check_positive("depth", depth)
    if not (np.isfinite(central_window) and central_window >= 0):
        raise ValueError(f"central_window must be finite and >= 0; got {central_window!r}")
    if not (isinstance(n_bootstrap, (int, np.integer)) and n_bootstrap >= 0):
        raise ValueError(f"n_bootstrap must be a non-negative int; got {n_bootstrap!r}")
    if orientation not in ("auto", "positive", "negative"):
        raise ValueError(
            f"orientation must be 'auto', 'positive' or 'negative'; got {orientation!r}"
        )
    rng = as_generator(seed)
    mean = arr.mean(axis=0)
    if orientation == "auto":
        sign = -1.0 if mean.sum() < 0 else 1.0
    else:
        sign = 1.0 if orientation == "positive" else -1.0
    window = central_window * depth

    def angle(m: np.ndarray) -> tuple[str, float, float, float, float]:
        status, x_l, x_r, x_s = _peaks(sign * m, x, window)
        if status == "two_peaks":
            phi = np.degrees(np.arctan(0.5 * (abs(x_l) + x_r) / depth))
            return status, float(phi), x_l, x_r, x_s
        return status, float(np.degrees(np.arctan(abs(x_s) / depth))), x_l, x_r, x_s

    status, phi, x_l, x_r, x_s = angle(mean)
    boot = np.empty(n_bootstrap)
    singles = 0
    for b in range(n_bootstrap):
        rows = rng.integers(0, r, size=r)
        s_b, phi_b, *_ = angle(arr[rows].mean(axis=0))
        boot[b] = phi_b
        singles += s_b == "single_peak"
    boot_std = float(np.std(boot, ddof=1)) if n_bootstrap > 1 else 0.0
    h = float(steps[0])
    x_peak = 0.5 * (abs(x_l) + x_r) if status == "two_peaks" else abs(x_s)
    dphi_dx = depth / (depth**2 + x_peak**2)
    resolution = float(np.degrees(dphi_dx * h / np.sqrt(12.0)))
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
