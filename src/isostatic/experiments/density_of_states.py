"""Density of states of isotropic packs before and after the hard ceiling, and of their
hyperstatic versions (paper Sec. V, Figs. HardTopDoS and CompareDensityOfStates).

For each of the first ``n_packs`` packs of an isotropic ensemble store (store order, no random
choice) three networks are built with the boundary preparations of the response experiments
(:data:`~isostatic.floors.preparations.ISOTROPIC_PREPARE`):

``floor``
    the floor cut (:func:`~isostatic.floors.cuts.floor_cut` at y = 0): 2N rows, the floor-cut
    zero modes (floppy modes, dim null M^T) included;
``ceiling``
    floor cut + hard ceiling (:func:`~isostatic.floors.cuts.hard_ceiling`): the boundary beads
    lose their rows, which removes the zero modes;
``hyperstatic_ceiling``
    floor cut + contacts between all nearest-neighbour pairs
    (:func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts`, factor
    :data:`~isostatic.floors.preparations.HYPERSTATIC_FACTOR`, Z ~ 5.7) + hard ceiling.

The eigenvalues of D = M M^T come from :func:`~isostatic.observables.spectrum.density_of_states`
(dense SVD
of M, exact zero-mode rule). Every pack and network is histogrammed on common linear frequency
bins ``[0, omega_max]`` (omega_max the largest frequency of all of them) so that the zero modes
fall in the first bin, as in the paper, and on logarithmic bins of the non-zero frequencies
(for the low-frequency onset). Per-pack densities ``counts / (2N d_omega)`` are averaged over
packs with equal weight; the error is the standard error over packs. Frequencies are in units of
sqrt(k / m) with unit spring constant k and unit bead mass m.

:func:`density_of_states_study` is the whole protocol on a list of packs; :func:`pack_spectra`
and :func:`spectra_summary` are its two steps.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.network import ContactNetwork
from isostatic.observables.spectrum import MAX_DENSE_ROWS, DensityOfStates, density_of_states

__all__ = [
    "DOS_BINS",
    "DOS_LOG_BINS",
    "DOS_LOG_RANGE",
    "DOS_PACKS",
    "DOS_VARIANTS",
    "ONSET_FIT_RANGE",
    "DensityOfStatesStudy",
    "PackSpectrum",
    "density_of_states_study",
    "pack_spectra",
    "spectra_summary",
]


#: Packs per density of states (the first ones of the store). 10 packs of N ~ 500 take about
#: 10-20 s (30 dense SVDs of ~950 x 1000 matrices).
DOS_PACKS = 10


#: Linear frequency bins on [0, omega_max] (the first holds the zero modes).
DOS_BINS = 40


#: Logarithmic bins on [DOS_LOG_RANGE omega_max, omega_max].
DOS_LOG_BINS = 20


DOS_LOG_RANGE = 10**-2.5


#: The three networks of every pack, in plotting order.
DOS_VARIANTS = ("floor", "ceiling", "hyperstatic_ceiling")


#: Frequency range (sqrt(k/m)) of the log-log fit of the low-frequency onset D ~ omega^a: above
#: the sparsely filled lowest log bins, below the band maxima (omega ~ 1.3-1.9).
ONSET_FIT_RANGE = (0.1, 1.0)


_LABELS = {
    "floor": "isostatic, floor only",
    "ceiling": "isostatic, floor + hard ceiling",
    "hyperstatic_ceiling": "hyperstatic (nearest neighbours), floor + hard ceiling",
}


@dataclasses.dataclass(frozen=True, eq=False)
class PackSpectrum:
    """Spectrum of one prepared network of one pack.

    Attributes
    ----------
    pack_index : int
    variant : str
        One of :data:`DOS_VARIANTS`.
    status : str
        ``"ok"`` or the failure kind (``"boundary_failed"``, ``"dos_failed"``).
    reason : str
        Empty when ok.
    frequencies : ndarray, shape (2N,)
        Ascending, zero modes exactly 0 (empty on failure).
    n_modes, n_zero_modes : int
        2N (rows of D) and the zero-mode count (-1 on failure).
    n_beads, n_contacts : int
        All beads and contacts of the prepared network.
    coordination : float
        Z = 2 n / N over all beads and contacts.
    smallest_nonzero_ratio : float
        Smallest non-zero singular value of M over the largest.
    seconds : float
    """

    pack_index: int
    variant: str
    status: str
    reason: str
    frequencies: np.ndarray
    n_modes: int
    n_zero_modes: int
    n_beads: int
    n_contacts: int
    coordination: float
    smallest_nonzero_ratio: float
    seconds: float


def pack_spectra(
    network: ContactNetwork,
    pack_index: int = 0,
    variants: Sequence[str] = DOS_VARIANTS,
    *,
    max_rows: int = MAX_DENSE_ROWS,
) -> list[PackSpectrum]:
    """The spectrum of D for each boundary ``variant`` of one periodic pack.

    Parameters
    ----------
    network : ContactNetwork
        Doubly periodic, no boundary yet (an isotropic ensemble pack).
    pack_index : int
    variants : sequence of str
        Names from :data:`DOS_VARIANTS`.
    max_rows : int
        Dense limit of :func:`~isostatic.observables.spectrum.density_of_states`.

    Returns
    -------
    list of PackSpectrum
        One per variant, in order; a numerical or boundary failure is recorded with its reason,
        never raised.
    """
    from isostatic.floors.preparations import ISOTROPIC_PREPARE

    out = []
    for variant in variants:
        if variant not in ISOTROPIC_PREPARE:
            raise ValueError(f"variant must be one of {tuple(ISOTROPIC_PREPARE)}; got {variant!r}")
        start = time.perf_counter()
        try:
            prepared = ISOTROPIC_PREPARE[variant](network)
        except (IsostaticError, ValueError) as exc:  # floor_cut refuses this pack (ValueError)
            out.append(_failed(pack_index, variant, "boundary_failed", exc, start))
            continue
        try:
            dos: DensityOfStates = density_of_states(prepared, bins=1, max_rows=max_rows)
        except (IsostaticError, np.linalg.LinAlgError) as exc:  # a numerical failure
            out.append(_failed(pack_index, variant, "dos_failed", exc, start))
            continue
        n = int(prepared.n_beads)
        out.append(
            PackSpectrum(
                pack_index=int(pack_index),
                variant=variant,
                status="ok",
                reason="",
                frequencies=dos.frequencies,
                n_modes=dos.n_modes,
                n_zero_modes=dos.n_zero_modes,
                n_beads=n,
                n_contacts=int(prepared.n_contacts),
                coordination=2.0 * prepared.n_contacts / n,
                smallest_nonzero_ratio=dos.smallest_nonzero_ratio,
                seconds=time.perf_counter() - start,
            )
        )
    return out


def _failed(pack_index, variant, kind, exc, start) -> PackSpectrum:
    return PackSpectrum(
        int(pack_index), variant, kind, f"{type(exc).__name__}: {exc}", np.zeros(0), -1, -1,
        -1, -1, math.nan, math.nan, time.perf_counter() - start,
    )  # fmt: skip


def _mean_sem(rows: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    mean = rows.mean(axis=0)
    if rows.shape[0] > 1:
        return mean, rows.std(axis=0, ddof=1) / math.sqrt(rows.shape[0])
    return mean, np.full_like(mean, np.nan)


def spectra_summary(
    spectra: Sequence[PackSpectrum],
    bins: int = DOS_BINS,
    log_bins: int = DOS_LOG_BINS,
    onset_fit_range: tuple[float, float] = ONSET_FIT_RANGE,
    log_range: float = DOS_LOG_RANGE,
) -> dict[str, Any]:
    """Average the per-pack densities of every variant on common bins.

    Parameters
    ----------
    spectra : sequence of PackSpectrum
        Any number of packs and variants; failed entries are listed, not averaged.
    bins, log_bins : int
        Linear bins on [0, omega_max] and logarithmic bins on [log_range omega_max, omega_max]
        (non-zero frequencies below them are in no log bin).
    onset_fit_range : (float, float)
        Range of omega of the least-squares fit of log D against log omega on the log bins
        (non-empty bins whose centre lies in the range, weighted by mean / standard error).

    Returns
    -------
    dict
        ``bin_edges`` (bins + 1,), ``log_bin_edges`` (log_bins + 1,), ``error`` and
        ``error_unit`` (the ``*_sem`` values are standard errors over packs), ``variants``: per
        variant
        ``density`` and ``density_sem`` (bins,), ``log_density`` and ``log_density_sem``
        (log_bins,), ``first_bin_density``, ``zero_modes`` (per pack), ``n_modes``,
        ``coordination``, ``pack_index``, ``low_frequency_density`` (mean D over the linear
        bins 2-4, i.e. omega in [d_omega, 4 d_omega), zero modes excluded), ``onset_exponent``
        (fitted a of D ~ omega^a over the log bins in ``onset_fit_range``), and
        ``failures`` (pack, variant, status, reason).

    Raises
    ------
    IsostaticError
        A variant without any successful pack.
    """
    if not (isinstance(bins, int) and bins >= 4):
        raise ValueError(f"bins must be an integer >= 4; got {bins!r}")
    if not (0 < log_range < 1):
        raise ValueError(f"log_range must be in (0, 1); got {log_range!r}")
    if not (isinstance(log_bins, int) and log_bins >= 2):
        raise ValueError(f"log_bins must be an integer >= 2; got {log_bins!r}")
    ok = [s for s in spectra if s.status == "ok"]
    failures = [
        {"pack_index": s.pack_index, "variant": s.variant, "status": s.status, "reason": s.reason}
        for s in spectra
        if s.status != "ok"
    ]
    variants = list(dict.fromkeys(s.variant for s in spectra))
    for v in variants:
        if not any(s.variant == v for s in ok):
            raise IsostaticError(f"no pack gave a density of states for {v!r}: {failures}")
    top = max(float(s.frequencies.max()) for s in ok)
    edges = np.linspace(0.0, top, bins + 1)
    d_omega = top / bins
    log_edges = np.geomspace(top * log_range, top * (1 + 1e-12), log_bins + 1)
    out: dict[str, Any] = {
        "bin_edges": edges.tolist(),
        "log_bin_edges": log_edges.tolist(),
        "d_omega": d_omega,
        "onset_fit_range": [float(onset_fit_range[0]), float(onset_fit_range[1])],
        # Every *_sem is the standard error of the per-pack values over packs (equal weights).
        "error": "standard error of the mean",
        "error_unit": "packs",
        "variants": {},
        "failures": failures,
    }
    for v in variants:
        rows = [s for s in ok if s.variant == v]
        out["variants"][v] = _variant_summary(v, rows, edges, d_omega, log_edges, onset_fit_range)
    return out


def _variant_summary(
    variant: str,
    rows: Sequence[PackSpectrum],
    edges: np.ndarray,
    d_omega: float,
    log_edges: np.ndarray,
    onset_fit_range: tuple[float, float],
) -> dict[str, Any]:
    """The :func:`spectra_summary` entry of one variant from its successful packs ``rows``."""
    log_centres = np.sqrt(log_edges[:-1] * log_edges[1:])
    lin = np.array([np.histogram(s.frequencies, edges)[0] / (s.n_modes * d_omega) for s in rows])
    logd = np.array(
        [
            np.histogram(s.frequencies[s.frequencies > 0], log_edges)[0]
            / (s.n_modes * np.diff(log_edges))
            for s in rows
        ]
    )
    mean, sem = _mean_sem(lin)
    lmean, lsem = _mean_sem(logd)
    lo_fit, hi_fit = onset_fit_range
    fit = (log_centres >= lo_fit) & (log_centres <= hi_fit) & (lmean > 0)
    exponent = math.nan
    if fit.sum() >= 2:
        # Weighted by the inverse relative standard error of each bin (log-space errors);
        # unweighted when a bin's error is unknown (one pack) or zero.
        rel = lsem[fit] / lmean[fit]
        w = 1.0 / rel if np.all(np.isfinite(rel) & (rel > 0)) else None
        lx, ly = np.log(log_centres[fit]), np.log(lmean[fit])
        exponent = float(np.polyfit(lx, ly, 1, w=w)[0])
    return {
        "label": _LABELS.get(variant, variant),
        "n_packs": len(rows),
        "pack_index": [s.pack_index for s in rows],
        "n_modes": [s.n_modes for s in rows],
        "zero_modes": [s.n_zero_modes for s in rows],
        "zero_modes_mean": float(np.mean([s.n_zero_modes for s in rows])),
        "coordination": [s.coordination for s in rows],
        "smallest_nonzero_ratio": [s.smallest_nonzero_ratio for s in rows],
        "density": mean.tolist(),
        "density_sem": sem.tolist(),
        "log_density": lmean.tolist(),
        "log_density_sem": lsem.tolist(),
        "first_bin_density": float(mean[0]),
        "low_frequency_density": float(mean[1:4].mean()),
        "low_frequency_density_sem": float(np.sqrt(np.sum(sem[1:4] ** 2)) / 3),
        "onset_exponent": exponent,
        "onset_fit_bins": int(fit.sum()),
    }


@dataclasses.dataclass(frozen=True, eq=False)
class DensityOfStatesStudy:
    """The spectra of the first packs of an ensemble and their summary.

    Attributes
    ----------
    spectra : tuple of PackSpectrum
        Per pack (in order) and variant (in :data:`DOS_VARIANTS` order).
    summary : dict
        :func:`spectra_summary` of ``spectra``.
    n_packs : int
        Packs used (the first ``n_packs`` given).
    """

    spectra: tuple[PackSpectrum, ...]
    summary: dict[str, Any]
    n_packs: int


def density_of_states_study(
    networks: Sequence[ContactNetwork],
    pack_index: Sequence[int] | None = None,
    *,
    n_packs: int = DOS_PACKS,
    bins: int = DOS_BINS,
    log_bins: int = DOS_LOG_BINS,
    max_rows: int = MAX_DENSE_ROWS,
    progress: Callable[[str], None] | None = None,
) -> DensityOfStatesStudy:
    """Spectra of every :data:`DOS_VARIANTS` boundary of the first ``n_packs`` packs, averaged.

    Parameters
    ----------
    networks : sequence of ContactNetwork
        Doubly periodic isotropic packs (store order; no random choice).
    pack_index : sequence of int, optional
        The builder's pack indices (default 0, 1, ...).
    n_packs : int
        Packs to use (>= 1).
    bins, log_bins : int
        See :func:`spectra_summary`.
    max_rows : int
        Dense limit of :func:`~isostatic.observables.spectrum.density_of_states`.
    progress : callable, optional
        Called with one line after each pack's spectra (the workflow logs it).

    Raises
    ------
    ValueError
        A bad ``n_packs``.
    IsostaticError
        No pack, or a variant without any successful pack.
    """
    if isinstance(n_packs, bool) or not isinstance(n_packs, int) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    if not networks:
        raise IsostaticError("no pack to compute a density of states of")
    idx = range(len(networks)) if pack_index is None else pack_index
    chosen = list(zip(networks, idx, strict=True))[:n_packs]
    spectra = []
    for i, (net, p) in enumerate(chosen):
        spectra.extend(pack_spectra(net, int(p), max_rows=max_rows))
        if progress is not None:
            progress(f"pack {i + 1} of {len(chosen)}: spectra of {len(DOS_VARIANTS)} boundaries")
    summary = spectra_summary(spectra, bins=bins, log_bins=log_bins)
    return DensityOfStatesStudy(tuple(spectra), summary, len(chosen))
