"""Vibrational density of states of the dynamical matrix D = M M^T (paper Sec. II).

For unit spring constants and unit masses the squared frequencies are the eigenvalues of D, a
square matrix of size 2N with N the number of free (not ``fixed``) beads. The density of states
is the paper's Eqn. DensityOfStates,

    D(omega) = (number of omega_i in [omega, omega + d_omega)) / (2N d_omega),

normalised by the number of rows 2N of D, so it integrates to 1 when the bins cover all modes;
zero modes (omega = 0) are counted in the first bin, as in the paper's Fig. HardTopDoS.

Eigenvalues are computed as squared singular values of the dense M (plus 2N - n exact zeros when
n < 2N) rather than by ``eigvalsh(D)``: the zero-mode rule of the package is "singular values of
M below 1e-10 of the largest", i.e. ``lambda <= (1e-10 s_max)^2 = 1e-20 lambda_max``, and
eigvalsh(D) cannot resolve eigenvalues below ~1e-16 lambda_max (round-off would make every zero
mode look non-zero), while the SVD of M resolves singular values down to ~1e-16 s_max.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.linalg

from isostatic.errors import InvalidArgumentError, RankDeterminationError
from isostatic.mechanics.matrices import contact_matrix
from isostatic.mechanics.rank import RANK_RTOL
from isostatic.network import ContactNetwork

__all__ = ["MAX_DENSE_ROWS", "DensityOfStates", "density_of_states"]


#: Default largest size 2N of D for the dense computation (a dense SVD of that size takes ~20 s).
MAX_DENSE_ROWS = 4000


@dataclasses.dataclass(frozen=True, eq=False)
class DensityOfStates:
    """Density of states of D = M M^T.

    Attributes
    ----------
    bin_edges : ndarray, shape (bins + 1,)
        Frequency bin edges (unit spring constant and mass), starting at 0.
    density : ndarray, shape (bins,)
        ``counts / (n_modes * d_omega)``.
    counts : ndarray, shape (bins,), int
        Number of frequencies in each bin (zero modes in the first).
    n_modes : int
        2N, the number of rows of D (2 per free bead).
    n_zero_modes : int
        Number of eigenvalues with ``lambda <= (RANK_RTOL * s_max)^2``.
    eigenvalues : ndarray, shape (2N,)
        Eigenvalues of D, ascending; zero modes set to exactly 0.
    frequencies : ndarray, shape (2N,)
        ``sqrt(eigenvalues)``.
    tolerance : float
        The eigenvalue threshold ``(RANK_RTOL * s_max)^2``.
    smallest_nonzero_ratio : float
        Smallest non-zero singular value over s_max (nan if there is none): the gap above the
        rank tolerance.
    """

    bin_edges: np.ndarray
    density: np.ndarray
    counts: np.ndarray
    n_modes: int
    n_zero_modes: int
    eigenvalues: np.ndarray
    frequencies: np.ndarray
    tolerance: float
    smallest_nonzero_ratio: float

    @property
    def bin_centres(self) -> np.ndarray:
        """Bin centres, shape (bins,)."""
        return 0.5 * (self.bin_edges[:-1] + self.bin_edges[1:])


def density_of_states(
    network: ContactNetwork,
    bins: int = 50,
    *,
    omega_max: float | None = None,
    max_rows: int = MAX_DENSE_ROWS,
    force: bool = False,
    gap_factor: float = 100.0,
) -> DensityOfStates:
    """Density of states of the network's dynamical matrix, by a dense SVD of M.

    Parameters
    ----------
    network : ContactNetwork
    bins : int
        Number of equal frequency bins on ``[0, omega_max]``.
    omega_max : float, optional
        Upper edge of the bins; default the largest frequency (bins then hold every mode).
        Frequencies above it are left out of the histogram (and the integral falls below 1).
    max_rows : int
        Largest 2N allowed for the dense computation (default 4000, ~20 s on one core).
    force : bool
        Compute even when 2N exceeds ``max_rows``.
    gap_factor : float
        A singular value within this factor of the rank tolerance ``RANK_RTOL * s_max`` (either
        side) makes the zero-mode count ambiguous, and a RankDeterminationError is raised.

    Returns
    -------
    DensityOfStates

    Raises
    ------
    ValueError
        Bad ``bins``/``omega_max``, or 2N > ``max_rows`` without ``force``.
    RankDeterminationError
        A singular value lies too close to the rank tolerance.
    """
    if not (isinstance(bins, (int, np.integer)) and not isinstance(bins, bool) and bins >= 1):
        raise InvalidArgumentError(f"bins must be a positive int; got {bins!r}")
    if omega_max is not None and not (np.isfinite(omega_max) and omega_max > 0):
        raise InvalidArgumentError(f"omega_max must be finite and positive; got {omega_max!r}")
    if not (np.isfinite(gap_factor) and gap_factor >= 1):
        raise InvalidArgumentError(f"gap_factor must be >= 1; got {gap_factor!r}")
    m_sparse = contact_matrix(network)
    n_rows, n_cols = m_sparse.shape
    if n_rows > max_rows and not force:
        raise InvalidArgumentError(
            f"D has 2N = {n_rows} rows, above max_rows = {max_rows} for the dense computation; "
            "pass force=True (time grows as (2N)^3) or raise max_rows"
        )
    if n_rows == 0:
        raise InvalidArgumentError("the network has no free beads: D is empty")
    if n_cols:
        s = scipy.linalg.svdvals(m_sparse.toarray(), check_finite=False)
    else:
        s = np.zeros(0)
    s_max = float(s.max()) if s.size else 0.0
    threshold = RANK_RTOL * s_max
    nonzero = s > threshold
    ambiguous = (s > threshold / gap_factor) & (s <= threshold * gap_factor)
    if s_max > 0 and np.any(ambiguous):
        worst = float(s[ambiguous][0] / s_max)
        raise RankDeterminationError(
            f"a singular value of M is {worst:.3g} of the largest, within a factor {gap_factor} "
            f"of the rank tolerance {RANK_RTOL}: the zero-mode count is ambiguous"
        )
    eig = np.zeros(n_rows)
    eig[: int(nonzero.sum())] = s[nonzero] ** 2
    eig.sort()
    n_zero = int(n_rows - nonzero.sum())
    freqs = np.sqrt(eig)
    top = float(omega_max) if omega_max is not None else float(freqs.max())
    if top <= 0:
        top = 1.0  # every mode is a zero mode; any positive range holds them.
    edges = np.linspace(0.0, top, int(bins) + 1)
    # The largest frequency belongs to the last bin when omega_max is its default.
    counts, _ = np.histogram(freqs, bins=edges)
    d_omega = top / bins
    positive = s[nonzero]
    ratio = float(positive.min() / s_max) if positive.size else float("nan")
    return DensityOfStates(
        bin_edges=edges,
        density=counts / (n_rows * d_omega),
        counts=counts.astype(np.int64),
        n_modes=int(n_rows),
        n_zero_modes=n_zero,
        eigenvalues=eig,
        frequencies=freqs,
        tolerance=float(threshold**2),
        smallest_nonzero_ratio=ratio,
    )
