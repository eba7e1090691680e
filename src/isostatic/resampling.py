"""The package's one bootstrap: resample independent units (packs, unless stated) with replacement.

Every error bar the package reports on an ensemble comes from :func:`bootstrap`, which names its
resampling unit. Packs are the default unit because the realisations (point loads) of one pack
share its contact network and are correlated: resampling realisations gives error bars 1.3-1.6x
too narrow on the sequential ensembles.

A hand-written loop rather than :func:`scipy.stats.bootstrap`: statistics here may fail on a
resample (no two cone peaks, a non-positive mean on log axes) and the failures are counted and
reported, and they return vectors (a profile, a fit's two parameters); scipy's interval code warns
on the NaNs such resamples give.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError

__all__ = ["RESAMPLING_UNITS", "BootstrapEstimate", "bootstrap", "rows_of_units"]

#: The resampling units a reported error may name.
RESAMPLING_UNITS = ("packs", "realisations", "sizes", "points")


@dataclass(frozen=True)
class BootstrapEstimate:
    """A statistic with its bootstrap standard error.

    Attributes
    ----------
    estimate : float or ndarray, shape S
        The statistic on the full sample.
    error : float or ndarray, shape S
        Standard deviation (ddof = 1) of the statistic over the resamples whose value was finite;
        NaN where fewer than two were.
    samples : ndarray, shape (n_resamples, *S)
        The statistic on every resample (NaN where it failed).
    unit : str
        What was resampled (one of :data:`RESAMPLING_UNITS`).
    n_units : int
        Independent units in the sample.
    n_resamples : int
        Resamples drawn.
    n_failed : int
        Resamples on which the statistic was not finite (any component), excluded from ``error``.
    """

    estimate: float | np.ndarray
    error: float | np.ndarray
    samples: np.ndarray
    unit: str
    n_units: int
    n_resamples: int
    n_failed: int

    def to_dict(self) -> dict:
        """Plain JSON-ready summary (samples left out)."""
        return {
            "estimate": np.asarray(self.estimate).tolist(),
            "error": np.asarray(self.error).tolist(),
            "unit": self.unit,
            "n_units": int(self.n_units),
            "n_resamples": int(self.n_resamples),
            "n_failed": int(self.n_failed),
        }


def bootstrap(
    statistic: Callable[[np.ndarray], float | np.ndarray],
    n_units: int,
    *,
    unit: str = "packs",
    n_resamples: int = 1000,
    rng: np.random.Generator,
) -> BootstrapEstimate:
    """Bootstrap a statistic over ``n_units`` independent units.

    Parameters
    ----------
    statistic : callable
        ``statistic(units)`` with ``units`` an int64 array, shape (n_units,), of unit indices in
        ``[0, n_units)`` (``arange(n_units)`` for the estimate, a draw with replacement for each
        resample); returns a float or an array of a fixed shape S. It may return NaN (or raise
        nothing) for a resample it cannot evaluate; such resamples are counted in ``n_failed``.
    n_units : int
        Number of independent units (>= 2).
    unit : str
        Name of the unit (one of :data:`RESAMPLING_UNITS`), carried into the result.
    n_resamples : int
        Resamples (>= 2; 0 is refused: an error bar of zero would be a lie).
    rng : numpy.random.Generator
        Source of the draws (derive it from the config seed and the item's identity).

    Returns
    -------
    BootstrapEstimate

    Raises
    ------
    InsufficientDataError
        ``n_units < 2``: one unit has no spread to resample.
    InvalidArgumentError
        A bad ``unit`` or ``n_resamples``.
    """
    if unit not in RESAMPLING_UNITS:
        raise InvalidArgumentError(f"unit must be one of {RESAMPLING_UNITS}; got unit={unit!r}")
    if not isinstance(n_resamples, (int, np.integer)) or n_resamples < 2:
        raise InvalidArgumentError(f"n_resamples must be an int >= 2; got {n_resamples!r}")
    n_units = int(n_units)
    if n_units < 2:
        raise InsufficientDataError(
            f"a bootstrap over {unit} needs at least 2 independent {unit}; got {n_units}"
        )
    estimate = np.asarray(statistic(np.arange(n_units, dtype=np.int64)), dtype=np.float64)
    samples = np.full((int(n_resamples), *estimate.shape), np.nan)
    for b in range(int(n_resamples)):
        samples[b] = statistic(rng.integers(0, n_units, size=n_units))
    finite = np.isfinite(samples).reshape(int(n_resamples), -1).all(axis=1)
    good = samples[finite]
    error = good.std(axis=0, ddof=1) if good.shape[0] > 1 else np.full(estimate.shape, np.nan)
    scalar = estimate.ndim == 0
    return BootstrapEstimate(
        estimate=float(estimate) if scalar else estimate,
        error=float(error) if scalar else error,
        samples=samples,
        unit=unit,
        n_units=n_units,
        n_resamples=int(n_resamples),
        n_failed=int(np.count_nonzero(~finite)),
    )


def rows_of_units(offsets: np.ndarray, units: np.ndarray) -> np.ndarray:
    """Row indices of the chosen units, in order and with repetition.

    Parameters
    ----------
    offsets : ndarray of int, shape (P+1,)
        CSR offsets: unit p owns rows ``offsets[p]:offsets[p+1]`` (e.g. the realisations of
        pack p).
    units : ndarray of int, shape (k,)
        Chosen unit indices (as passed to a :func:`bootstrap` statistic).

    Returns
    -------
    ndarray of int64, shape (sum of the chosen units' row counts,)
    """
    offsets = np.asarray(offsets, dtype=np.int64)
    units = np.asarray(units, dtype=np.int64)
    if units.size == 0:
        return np.zeros(0, dtype=np.int64)
    starts, stops = offsets[units], offsets[units + 1]
    pieces = [np.arange(a, b, dtype=np.int64) for a, b in zip(starts, stops, strict=True)]
    return np.concatenate(pieces)
