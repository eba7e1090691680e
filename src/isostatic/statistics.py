"""Fits shared by the observables: power laws, exponentials, Poisson counts, heavy tails, and the
trimmed mean.

Heavy tails (:func:`hill_tail_exponent`, :func:`top_share`) serve the light-cone analysis: when
the response magnitudes of an ensemble have a tail ``P(m > t) ~ t^-a`` with ``a < 2`` their variance
diverges and the mean profile is ruled by a few realisations (paper Sec. IV.B; design note "When
averages do not exist").

The power-law fit serves the moduli (:mod:`isostatic.observables.moduli`, whose docstring has
the procedure), the exponential and Poisson fits the null-space statistics
(:mod:`isostatic.observables.null_space`).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError

__all__ = [
    "ExponentialFit",
    "PoissonFit",
    "PowerLawFit",
    "TailExponent",
    "fit_exponential",
    "fit_power_law",
    "hill_tail_exponent",
    "poisson_fit",
    "top_share",
    "trimmed_mean",
]


# ---------------------------------------------------------------------------------- fitting
@dataclasses.dataclass(frozen=True)
class PowerLawFit:
    """Fit of ``value = A N^-B`` to per-size means.

    Attributes
    ----------
    A, B : float
        Least-squares fit of ``log mean(value)`` against ``log N`` (weighted by the standard
        error of the log mean when every size has >= 2 packs, else unweighted).
    A_err, B_err : float
        Errors of A and B: the standard deviations over bootstrap resamples of the packs within
        each size (``A_err_bootstrap``, ``B_err_bootstrap``) times ``error_scale``. NaN, with
        ``error_reason``, when a size has fewer than two packs: one pack has no spread to
        resample, and the bootstrap would report 0 (issue 28).
    chi2_dof : float
        Chi-square per degree of freedom of the weighted fit (NaN when unweighted or with fewer
        than 3 sizes).
    r2 : float
        Coefficient of determination of the fit on log-log axes.
    sizes : ndarray (S,)
        Distinct N used, ascending.
    counts : ndarray (S,)
        Packs used at each size (finite values).
    means, sems : ndarray (S,)
        Per-size mean and standard error of the mean (NaN for a single pack).
    n_excluded : int
        Non-finite values (failed packs) left out.
    n_bootstrap : int
        Bootstrap resamples drawn.
    n_bootstrap_rejected : int
        Resamples left out because a per-size mean was not positive (no logarithm).
    weighted : bool
    A_err_bootstrap, B_err_bootstrap : float
        The bootstrap standard deviations before scaling (NaN as ``A_err``, ``B_err``).
    error_scale : float
        ``max(1, sqrt(chi2_dof))`` (1 when ``chi2_dof`` is NaN): when the per-size means scatter
        about the line more than their errors allow, the errors are widened by this factor (the
        Birge ratio), so that a misfit is not reported as a precise exponent.
    error_unit : str
        The bootstrap's resampling unit: ``"packs"``, drawn with replacement within each size.
    error_reason : str
        Why the errors are NaN (empty when they are not).
    """

    A: float
    B: float
    A_err: float
    B_err: float
    chi2_dof: float
    r2: float
    sizes: np.ndarray
    counts: np.ndarray
    means: np.ndarray
    sems: np.ndarray
    n_excluded: int
    n_bootstrap: int
    n_bootstrap_rejected: int
    weighted: bool
    A_err_bootstrap: float = float("nan")
    B_err_bootstrap: float = float("nan")
    error_scale: float = 1.0
    error_unit: str = "packs"
    error_reason: str = ""

    def as_dict(self) -> dict:
        def clean(v):
            v = float(v)
            return v if math.isfinite(v) else None

        return {
            "A": clean(self.A),
            "B": clean(self.B),
            "A_err": clean(self.A_err),
            "B_err": clean(self.B_err),
            "chi2_dof": clean(self.chi2_dof),
            "r2": clean(self.r2),
            "sizes": [int(s) for s in self.sizes],
            "counts": [int(c) for c in self.counts],
            "means": [clean(v) for v in self.means],
            "sems": [clean(v) for v in self.sems],
            "n_excluded": int(self.n_excluded),
            "n_bootstrap": int(self.n_bootstrap),
            "n_bootstrap_rejected": int(self.n_bootstrap_rejected),
            "weighted": bool(self.weighted),
            "A_err_bootstrap": clean(self.A_err_bootstrap),
            "B_err_bootstrap": clean(self.B_err_bootstrap),
            "error_scale": clean(self.error_scale),
            "error_unit": self.error_unit,
            "error_reason": self.error_reason,
        }


def _line_fit(x: np.ndarray, y: np.ndarray, w: np.ndarray | None) -> tuple[float, float]:
    """Intercept and slope of a (weighted) straight-line fit."""
    if w is None:
        w = np.ones_like(x)
    sw = w.sum()
    xm, ym = (w * x).sum() / sw, (w * y).sum() / sw
    slope = (w * (x - xm) * (y - ym)).sum() / (w * (x - xm) ** 2).sum()
    return float(ym - slope * xm), float(slope)


def _size_groups(n_beads, values, n_bootstrap, min_packs):
    """Validated inputs of :func:`fit_power_law`, grouped by size.

    Returns ``(sizes (S,), groups (list of the finite values of each size), counts (S,),
    n_excluded)``.
    """
    n = np.asarray(n_beads, dtype=np.float64).ravel()
    v = np.asarray(values, dtype=np.float64).ravel()
    if n.shape != v.shape:
        raise InvalidArgumentError(
            f"n_beads and values must have the same length; got {n.size}, {v.size}"
        )
    if isinstance(min_packs, bool) or not isinstance(min_packs, (int, np.integer)) or min_packs < 1:
        raise InvalidArgumentError(f"min_packs must be an integer >= 1; got {min_packs!r}")
    if int(n_bootstrap) != n_bootstrap or n_bootstrap < 10:
        raise InvalidArgumentError(
            f"n_bootstrap must be an integer >= 10; got n_bootstrap={n_bootstrap!r}"
        )
    if not np.all(np.isfinite(n) & (n > 0)):
        raise InvalidArgumentError("n_beads must be finite and positive")
    good = np.isfinite(v)
    n_excluded = int(np.count_nonzero(~good))
    n, v = n[good], v[good]
    sizes = np.unique(n)
    if sizes.size < 2:
        raise InsufficientDataError(
            f"need at least two sizes with finite values; got sizes {sizes.tolist()}"
        )
    groups = [v[n == s] for s in sizes]
    counts = np.array([g.size for g in groups])
    if np.any(counts < min_packs):
        raise InsufficientDataError(
            f"every size needs at least min_packs={min_packs} packs with a finite value; got "
            f"counts {counts.tolist()} at sizes {sizes.tolist()}"
        )
    return sizes, groups, counts, n_excluded


def fit_power_law(
    n_beads: Sequence[float],
    values: Sequence[float],
    *,
    n_bootstrap: int = 1000,
    seed: int = 0,
    min_packs: int = 1,
) -> PowerLawFit:
    """Fit ``value = A N^-B`` with bootstrap uncertainties over packs within each size.

    Parameters
    ----------
    n_beads : array-like, shape (P,)
        Size of each pack (the paper's N).
    values : array-like, shape (P,)
        The quantity of each pack (e.g. K); non-finite entries (failed packs) are excluded and
        counted.
    n_bootstrap : int
        Resamples (>= 10): packs are drawn with replacement within each size, the per-size means
        recomputed and the fit repeated. The resampling is stratified by size (every resample
        keeps each size's pack count), which :func:`isostatic.resampling.bootstrap`, drawing
        from all units at once, does not do; the unit is the same (packs).
    seed : int
        Seed of the bootstrap generator.
    min_packs : int
        Refuse (:class:`~isostatic.errors.InsufficientDataError`) when a size has fewer packs with
        a finite value; 2 for a fit whose errors must exist (the moduli fits). The default 1 fits
        and reports NaN errors instead.

    Returns
    -------
    PowerLawFit
        With the errors scaled by ``max(1, sqrt(chi2_dof))`` (``error_scale``) and NaN errors
        when a size has fewer than two packs (``error_reason`` says which).

    Raises
    ------
    InsufficientDataError
        Fewer than two sizes, or a size with fewer than ``min_packs`` packs.
    InvalidArgumentError
        A non-positive per-size mean (no power law on log axes), or bad parameters.
    """
    sizes, groups, counts, n_excluded = _size_groups(n_beads, values, n_bootstrap, min_packs)
    means = np.array([g.mean() for g in groups])
    sems = np.array([g.std(ddof=1) / math.sqrt(g.size) if g.size > 1 else np.nan for g in groups])
    if np.any(means <= 0):
        raise InvalidArgumentError(
            f"per-size means must be positive for a power-law fit; got {means.tolist()} at "
            f"sizes {sizes.tolist()}"
        )
    x = np.log(sizes)
    y = np.log(means)
    weighted = bool(np.all(counts > 1) and np.all(sems > 0))
    w = 1.0 / (sems / means) ** 2 if weighted else None
    intercept, slope = _line_fit(x, y, w)
    pred = intercept + slope * x
    ss_res = float(((y - pred) ** 2).sum())
    ss_tot = float(((y - y.mean()) ** 2).sum())
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else np.nan
    dof = sizes.size - 2
    chi2_dof = float((w * (y - pred) ** 2).sum() / dof) if weighted and dof > 0 else np.nan
    a_boot, b_boot, n_boot = _stratified_bootstrap(groups, x, w, int(n_bootstrap), seed)
    scale = max(1.0, math.sqrt(chi2_dof)) if math.isfinite(chi2_dof) else 1.0
    thin = [int(sz) for sz in sizes[counts < 2]]
    reason = ""
    if thin:
        reason = (
            f"sizes {thin} have fewer than 2 packs: one pack has no spread to resample, so the "
            "errors are undefined (the bootstrap would report 0)"
        )
        a_boot = b_boot = float("nan")
    return PowerLawFit(
        A=math.exp(intercept),
        B=-slope,
        A_err=a_boot * scale,
        B_err=b_boot * scale,
        chi2_dof=chi2_dof,
        r2=float(r2),
        sizes=sizes,
        counts=counts,
        means=means,
        sems=sems,
        n_excluded=n_excluded,
        n_bootstrap=int(n_bootstrap),
        n_bootstrap_rejected=int(n_bootstrap) - n_boot,
        weighted=weighted,
        A_err_bootstrap=a_boot,
        B_err_bootstrap=b_boot,
        error_scale=float(scale),
        error_unit="packs",
        error_reason=reason,
    )


def _stratified_bootstrap(groups, x, w, n_bootstrap: int, seed: int) -> tuple[float, float, int]:
    """Bootstrap standard deviations of A and B, packs drawn with replacement within each size.

    Returns ``(A_err, B_err, accepted resamples)``; a resample with a non-positive per-size mean
    (no logarithm) is left out; NaN errors below two accepted resamples.
    """
    rng = np.random.Generator(np.random.PCG64(seed))
    boot = []
    for _ in range(n_bootstrap):
        bm = np.array([rng.choice(g, size=g.size, replace=True).mean() for g in groups])
        if np.any(bm <= 0):
            continue
        bi, bs = _line_fit(x, np.log(bm), w)
        boot.append((math.exp(bi), -bs))
    boot = np.array(boot).reshape(-1, 2)
    a_err, b_err = boot.std(axis=0, ddof=1) if boot.shape[0] > 1 else (np.nan, np.nan)
    return float(a_err), float(b_err), int(boot.shape[0])


# --------------------------------------------------------------------------- fits
@dataclasses.dataclass(frozen=True)
class ExponentialFit:
    """``y = amplitude * exp(-z / decay_length)``; errors are 1-sigma from the covariance.

    ``chi2`` uses the supplied ``sigma`` (or unit weights), ``dof`` = points - 2.
    ``decay_length_error_scaled`` is the error times ``sqrt(chi2 / dof)`` when that exceeds 1
    (the data are not a pure exponential within their errors).
    """

    amplitude: float
    decay_length: float
    amplitude_error: float
    decay_length_error: float
    chi2: float
    dof: int
    decay_length_error_scaled: float = float("nan")


def fit_exponential(z, y, sigma=None) -> ExponentialFit:
    """Least-squares fit of ``A exp(-z / xi)`` to positive data.

    Parameters
    ----------
    z : array (k,)
        Positions (mean diameters).
    y : array (k,)
        Values (positive; non-finite or non-positive points are dropped).
    sigma : array (k,), optional
        1-sigma errors of y (absolute).

    Returns
    -------
    ExponentialFit
    """
    z = np.asarray(z, dtype=np.float64)
    y = np.asarray(y, dtype=np.float64)
    s = None if sigma is None else np.asarray(sigma, dtype=np.float64)
    ok = np.isfinite(z) & np.isfinite(y) & (y > 0)
    if s is not None:
        ok &= np.isfinite(s) & (s > 0)
    if ok.sum() < 3:
        raise InvalidArgumentError(
            f"fit_exponential needs at least 3 positive points; got {int(ok.sum())}"
        )
    z, y = z[ok], y[ok]
    s = None if s is None else s[ok]
    slope, intercept = np.polyfit(z, np.log(y), 1)
    xi0 = -1.0 / slope if slope < 0 else float(np.ptp(z)) or 1.0
    p0 = (float(np.exp(intercept)), float(xi0))

    def model(zz, a, xi):
        return a * np.exp(-zz / xi)

    import scipy.optimize as sopt  # lazy: keeps `import isostatic` light (issue 26)

    popt, pcov = sopt.curve_fit(
        model, z, y, p0=p0, sigma=s, absolute_sigma=s is not None, maxfev=10000
    )
    resid = (y - model(z, *popt)) / (1.0 if s is None else s)
    err = np.sqrt(np.diag(pcov))
    chi2 = float(resid @ resid)
    dof = z.size - 2
    scale = math.sqrt(max(1.0, chi2 / dof)) if (s is not None and dof > 0) else 1.0
    return ExponentialFit(
        float(popt[0]),
        float(popt[1]),
        float(err[0]),
        float(err[1]),
        chi2,
        dof,
        float(err[1]) * scale,
    )


@dataclasses.dataclass(frozen=True)
class PoissonFit:
    """Poisson law with the sample mean fitted to integer counts (maximum likelihood).

    Attributes
    ----------
    mean, mean_error : float
        Fitted lambda and its standard error sqrt(lambda / n).
    values : ndarray (k,)
        0 .. max count.
    observed : ndarray (k,)
        Observed frequencies (fractions).
    expected : ndarray (k,)
        Poisson probabilities at ``values``.
    dispersion : float
        variance / mean of the counts (1 for a Poisson law).
    chi2, dof, p_value : float, int, float
        Pearson chi-square over bins pooled to expected counts >= 5 (the last bin holds the
        upper tail); NaN and dof 0 when fewer than two bins remain.
    n_samples : int
    """

    mean: float
    mean_error: float
    values: np.ndarray
    observed: np.ndarray
    expected: np.ndarray
    dispersion: float
    chi2: float
    dof: int
    p_value: float
    n_samples: int


def poisson_fit(counts) -> PoissonFit:
    """Fit a Poisson law to non-negative integer counts (see :class:`PoissonFit`)."""
    import scipy.stats as sst  # lazy: scipy.stats alone is half of `import isostatic` (issue 26)

    c = np.asarray(counts)
    if c.ndim != 1 or c.size == 0:
        raise InvalidArgumentError("counts must be a non-empty 1-d array")
    if np.any(c < 0) or not np.all(np.equal(np.mod(c, 1), 0)):
        raise InvalidArgumentError("counts must be non-negative integers")
    c = c.astype(np.int64)
    n = c.size
    lam = float(c.mean())
    values = np.arange(c.max() + 1)
    observed = np.bincount(c, minlength=values.size) / n
    expected = sst.poisson.pmf(values, lam) if lam > 0 else (values == 0).astype(float)
    var = float(c.var(ddof=1)) if n > 1 else float("nan")
    disp = var / lam if lam > 0 else float("nan")
    # Pool bins left to right until each has expected count >= 5; the last takes the tail.
    obs_n = np.bincount(c, minlength=values.size).astype(float)
    exp_n = expected * n
    exp_n[-1] += (1.0 - expected.sum()) * n
    pooled_o, pooled_e, acc_o, acc_e = [], [], 0.0, 0.0
    for o, e in zip(obs_n, exp_n, strict=True):
        acc_o, acc_e = acc_o + o, acc_e + e
        if acc_e >= 5:
            pooled_o.append(acc_o)
            pooled_e.append(acc_e)
            acc_o = acc_e = 0.0
    if acc_e > 0 and pooled_e:
        pooled_o[-1] += acc_o
        pooled_e[-1] += acc_e
    if len(pooled_e) >= 2:
        po, pe = np.array(pooled_o), np.array(pooled_e)
        chi2 = float(np.sum((po - pe) ** 2 / pe))
        dof = len(pe) - 2  # one constraint (total) and one fitted parameter
        p_value = float(sst.chi2.sf(chi2, dof)) if dof > 0 else float("nan")
    else:
        chi2, dof, p_value = float("nan"), 0, float("nan")
    return PoissonFit(
        lam,
        math.sqrt(lam / n) if lam > 0 else 0.0,
        values,
        observed,
        expected,
        disp,
        chi2,
        int(max(dof, 0)),
        p_value,
        n,
    )


# ---------------------------------------------------------------------------------- heavy tails
@dataclasses.dataclass(frozen=True)
class TailExponent:
    """Hill's estimate of the tail exponent ``a`` of ``P(X > t) ~ t^-a``.

    Attributes
    ----------
    alpha : float
        ``1 / mean(log(X_(i) / X_(k+1)), i = 1..k)`` over the k largest values ``X_(1) >= ...``
        (Hill 1975); ``a < 2``: infinite variance, ``a < 1``: infinite mean.
    alpha_error : float
        Asymptotic standard error ``alpha / sqrt(k)`` (exact Pareto tail, large k).
    k : int
        Tail size: the number of largest values used.
    n : int
        Number of positive finite values the estimate was drawn from.
    threshold : float
        ``X_(k+1)``, the value the tail is measured from.
    rule : str
        How k was chosen (e.g. ``"k = round(sqrt(n))"``).
    """

    alpha: float
    alpha_error: float
    k: int
    n: int
    threshold: float
    rule: str


def hill_tail_exponent(values, k: int | None = None, *, fraction: float | None = None):
    """Hill's estimator of the tail exponent of positive values.

    Parameters
    ----------
    values : array_like
        Samples (any shape; non-finite and non-positive values are left out, since the tail is
        that of the magnitudes).
    k : int, optional
        Tail size (1 <= k < n). Default ``round(sqrt(n))`` (at least 2), the usual compromise
        between the bias of a large k (the body of the distribution enters) and the variance
        of a small one (error ``alpha / sqrt(k)``).
    fraction : float, optional
        Instead of k: the fraction of the largest values used, ``k = max(2, round(fraction n))``.

    Returns
    -------
    TailExponent

    Raises
    ------
    ValueError
        If fewer than 3 positive finite values remain, or k / fraction is out of range, or the
        tail is degenerate (all k + 1 largest values equal).
    """
    x = np.asarray(values, dtype=np.float64).ravel()
    x = x[np.isfinite(x) & (x > 0)]
    n = x.size
    if n < 3:
        raise InvalidArgumentError(f"values must hold at least 3 positive finite numbers; got {n}")
    if k is not None and fraction is not None:
        raise InvalidArgumentError(
            f"give k or fraction, not both; got k={k!r}, fraction={fraction!r}"
        )
    if fraction is not None:
        if not (isinstance(fraction, (int, float)) and 0 < fraction < 1):
            raise InvalidArgumentError(f"fraction must lie in (0, 1); got {fraction!r}")
        k = max(2, round(fraction * n))
        rule = f"k = round({fraction:g} n)"
    elif k is None:
        k = max(2, round(math.sqrt(n)))
        rule = "k = round(sqrt(n))"
    else:
        rule = "k given"
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or not 1 <= k < n:
        raise InvalidArgumentError(f"k must be an integer with 1 <= k < n = {n}; got {k!r}")
    k = int(k)
    top = np.sort(x)[::-1][: k + 1]
    logs = np.log(top[:k] / top[k])
    mean_log = float(logs.mean())
    if mean_log <= 0.0:
        raise InvalidArgumentError(
            f"the {k + 1} largest values are all equal ({top[k]!r}): no tail to measure"
        )
    alpha = 1.0 / mean_log
    return TailExponent(alpha, alpha / math.sqrt(k), k, n, float(top[k]), rule)


def top_share(values, fraction: float = 0.01) -> float:
    """Share of ``sum(|values|)`` carried by the largest ``fraction`` of them.

    The top set holds ``max(1, ceil(fraction * n))`` values, so one realisation counts even in a
    small ensemble. Returns NaN for an empty input or a zero sum.
    """
    if not (isinstance(fraction, (int, float)) and 0 < fraction <= 1):
        raise InvalidArgumentError(f"fraction must lie in (0, 1]; got {fraction!r}")
    x = np.abs(np.asarray(values, dtype=np.float64).ravel())
    x = x[np.isfinite(x)]
    total = float(x.sum())
    if x.size == 0 or total == 0.0:
        return math.nan
    m = max(1, math.ceil(fraction * x.size))
    return float(np.sort(x)[::-1][:m].sum() / total)


def trimmed_mean(values, proportion: float, axis: int = 0) -> np.ndarray:
    """Mean along ``axis`` after cutting ``int(proportion * n)`` values at each end.

    The same numbers as :func:`scipy.stats.trim_mean` to the bit (its partition and its mean
    along the moved last axis; a test compares them on random arrays). Written here because
    ``import scipy.stats`` takes about 0.7 s, a third of a light-cone job whose one use of it was
    this function.

    Parameters
    ----------
    values : array_like, shape (..., n, ...)
    proportion : float
        In [0, 0.5): the fraction cut at each end (rounded down to whole values), so at least
        one value is kept.
    axis : int
        The axis of the n values.

    Returns
    -------
    ndarray
        ``values``' shape without ``axis``; NaN where the values along it hold a NaN.
    """
    a = np.moveaxis(np.asarray(values), axis, -1)
    n = a.shape[-1]
    if not (0.0 <= proportion < 0.5) or n == 0:
        raise InvalidArgumentError(
            f"trimmed_mean needs 0 <= proportion < 0.5 and values along axis {axis}; got "
            f"proportion {proportion!r} and {n} values"
        )
    lo = int(proportion * n)
    hi = n - lo
    kept = np.partition(a, (lo, hi - 1), axis=-1)[..., lo:hi]
    out = np.mean(kept, axis=-1)
    return np.where(np.isnan(a).any(axis=-1), np.nan, out)
