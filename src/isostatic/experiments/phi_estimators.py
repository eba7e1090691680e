"""Every light-cone estimator on the same realisations, and the rule for the headline phi.

The light-cone angle phi of an ensemble can be read several ways, and on the sequential packs
they disagree by more than their errors (depth-5 mean-profile peak 41.5 +- 9.1 against the depth
fit 26.3 +- 2.4 at bidisperse 2.0). :func:`compare_phi_estimators` computes them all on the same
realisations, each with a bootstrap over packs, together with the tail exponent of the
realisations' magnitudes (a tail exponent below 2 means an infinite variance: the mean profile is
ruled by a few realisations):

``mean_profile_peak``
    Peaks of the bin-wise mean profile at the paper's depth (the paper's estimator).
``median_profile_peak``
    Peaks of the bin-wise median profile (robust, but ~0 for sparse force chains).
``trimmed_mean_profile_peak``
    Peaks of the bin-wise trimmed mean (``trim`` of the realisations cut at each end).
``realisation_peak_median``
    The median over realisations of each realisation's own peak angle (robust to the tail and
    defined for sparse chains).
``depth_fit``
    The fit of the mean profile's peak positions against depth (a straight cone through the
    forcing point).

:func:`headline_phi` states the rule for the one phi a table headlines.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.experiments.light_cones import depth_fit_chi2
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.light_cone import (
    ResponseTail,
    angular_resolution,
    light_cone_angle,
    light_cone_depths,
    response_tail,
)
from isostatic.observables.realisations import PackResponses, common_x_range, pack_responses
from isostatic.resampling import BootstrapEstimate, bootstrap, rows_of_units
from isostatic.seeding import derive_rng
from isostatic.statistics import trimmed_mean

__all__ = [
    "ESTIMATORS",
    "HEADLINE_RULE",
    "PhiEstimates",
    "compare_phi_estimators",
    "ensemble_phi_estimates",
    "estimator_error",
    "headline_phi",
    "packs_for_resolution",
    "phi_estimates_from_record",
    "phi_estimates_record",
]

ESTIMATORS = (
    "mean_profile_peak",
    "median_profile_peak",
    "trimmed_mean_profile_peak",
    "realisation_peak_median",
    "depth_fit",
)

#: Largest chi^2/dof of the peak-vs-depth fit for the cone to count as straight.
STRAIGHT_CONE_CHI2 = 4.0
#: A headline error above this (degrees) leaves the row unresolved (issue: phi error <= 3 deg).
RESOLVED_ERROR_DEG = 3.0

HEADLINE_RULE = (
    "depth_fit where the realisations' tail exponent is >= 2 and the peaks lie on a straight "
    f"cone (chi2/dof <= {STRAIGHT_CONE_CHI2:g} against pack-bootstrap errors, >= 3 depths); "
    "else, where the tail exponent is < 2 (the mean is ruled by a few realisations), "
    "median_profile_peak if the median profile has two peaks, otherwise "
    "trimmed_mean_profile_peak; else mean_profile_peak (the paper's estimator). Resolved when "
    "the headline error (bootstrap over packs, with the bin resolution) is <= "
    f"{RESOLVED_ERROR_DEG:g} deg."
)


@dataclass(frozen=True)
class PhiEstimates:
    """All estimators of one ensemble's light-cone angle.

    Attributes
    ----------
    estimates : mapping of str to BootstrapEstimate
        phi (degrees) of each estimator in :data:`ESTIMATORS`, bootstrapped over packs.
    resolution : mapping of str to float
        The bin quantisation ``bin_width / sqrt(12)`` propagated to each estimator's phi
        (degrees; for the depth fit, through the fit): a bootstrap cannot see it (a peak locked
        to one bin has a bootstrap error of 0), so :func:`headline_phi` adds it in quadrature.
    status : mapping of str to str
        The peak status on the full sample (``"two_peaks"``, ``"single_peak"``,
        ``"zero_everywhere"``, ``"too_few_depths"``, ...).
    tail : ResponseTail
        Tail exponent and dominance of the realisations' magnitudes at ``depth``.
    depth : float
    n_packs, n_realisations : int
    """

    estimates: Mapping[str, BootstrapEstimate]
    resolution: Mapping[str, float]
    status: Mapping[str, str]
    tail: ResponseTail
    depth: float
    n_packs: int
    n_realisations: int
    extra: Mapping[str, float] = field(default_factory=dict)


def phi_estimates_record(phi: PhiEstimates | None) -> dict[str, Any]:
    """``phi`` as plain JSON data (``None`` for no estimates), bootstrap samples included, so
    that :func:`phi_estimates_from_record` gives it back to the bit: a job can compute the
    estimates once and other jobs read them (a fit pairs their samples by resample index).

    Floats stay floats (NaN included: write the record with NaN tokens allowed)."""
    if phi is None:
        return {"estimates": None}
    out = asdict(phi)  # nested dataclasses become dicts; arrays are copied
    for est in out["estimates"].values():
        est["estimate"], est["error"] = float(est["estimate"]), float(est["error"])
        est["samples"] = np.asarray(est["samples"], dtype=np.float64).tolist()
    return out


def phi_estimates_from_record(record: Mapping[str, Any]) -> PhiEstimates | None:
    """The :class:`PhiEstimates` of :func:`phi_estimates_record` (None for ``{"estimates":
    None}``).

    Raises
    ------
    InvalidArgumentError
        The record lacks a field or names estimators other than :data:`ESTIMATORS`.
    """
    if record.get("estimates", ...) is None:
        return None
    try:
        estimates = {
            name: BootstrapEstimate(**{**e, "samples": np.asarray(e["samples"], dtype=np.float64)})
            for name, e in record["estimates"].items()
        }
        phi = PhiEstimates(**{**record, "estimates": estimates,
                              "tail": ResponseTail(**record["tail"])})  # fmt: skip
    except (KeyError, TypeError) as exc:
        raise InvalidArgumentError(f"not a phi-estimates record ({exc!r})") from exc
    if tuple(estimates) != ESTIMATORS:
        raise InvalidArgumentError(
            f"a phi-estimates record names the estimators {tuple(estimates)}, not {ESTIMATORS}"
        )
    return phi


def _peak_phi(
    profile: np.ndarray, centres: np.ndarray, depth: float, statistic: str, window: float = 0.0
) -> tuple:
    try:
        cone = light_cone_angle(
            profile, centres, depth, n_bootstrap=0, statistic=statistic, central_window=window
        )
    except ValueError:  # all-zero profiles: the library's InvalidArgumentError (a ValueError)
        return "zero_everywhere", float("nan")
    return cone.status, float(cone.phi)


def _trimmed(rows: np.ndarray, trim: float) -> np.ndarray:
    return trimmed_mean(rows, trim, axis=0)[None, ...]


def _depth_fit(depth_profiles, centres, depths, window=0.0) -> tuple[str, float, float, np.ndarray]:
    """Status, phi, resolution error (degrees) and peak positions x_peak (D,) of the
    peak-vs-depth fit of the mean profiles."""
    fit = light_cone_depths(depth_profiles, centres, depths, n_bootstrap=0, central_window=window)
    status = "ok" if np.count_nonzero(fit.used) >= 3 else "too_few_depths"
    x_peak = np.where(fit.used, fit.x_peak, np.nan)
    return status, float(fit.phi), float(fit.phi_error), x_peak


def _straightness(x_peak: BootstrapEstimate, depths: np.ndarray, bin_width: float) -> float:
    """:func:`~isostatic.experiments.light_cones.depth_fit_chi2` of the bootstrapped peak
    positions (the library's depth fit weighs the depths by the bin resolution alone; a
    straight cone is judged against the scatter between packs)."""
    return depth_fit_chi2(x_peak.estimate, x_peak.samples, depths, bin_width)


def _realisation_median(phis: np.ndarray) -> tuple[str, float]:
    if not np.isfinite(phis).any():
        return "no_realisation_peak", float("nan")
    return "ok", float(np.nanmedian(phis))


def _statistics(profiles, depth_profiles, centres, depth, depths, trim, per_realisation, w):
    """The estimators as functions of the chosen rows: rows -> (status, phi in degrees);
    ``w`` is the central window (fraction of the depth) of every peak search."""
    return {
        "mean_profile_peak": lambda r: _peak_phi(profiles[r], centres, depth, "mean", w),
        "median_profile_peak": lambda r: _peak_phi(profiles[r], centres, depth, "median", w),
        "trimmed_mean_profile_peak": lambda r: _peak_phi(
            _trimmed(profiles[r], trim), centres, depth, "mean", w
        ),
        "realisation_peak_median": lambda r: _realisation_median(per_realisation[r]),
        "depth_fit": lambda r: _depth_fit(depth_profiles[r], centres, depths, w)[:2],
        # Not an estimator of phi: the peak positions per depth, for the straightness test.
        "x_peak": lambda r: ("ok", _depth_fit(depth_profiles[r], centres, depths, w)[3]),
    }


def compare_phi_estimators(
    profiles: np.ndarray,
    depth_profiles: np.ndarray,
    offsets: np.ndarray,
    bin_centres: np.ndarray,
    depth: float,
    depths: np.ndarray,
    *,
    bin_width: float,
    rng: np.random.Generator,
    n_resamples: int = 200,
    trim: float = 0.1,
    central_window: float = 0.0,
) -> PhiEstimates:
    """Every estimator of phi on the same realisations, bootstrapped over packs.

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins, 2)
        G at ``depth`` of every successful realisation, packs in order.
    depth_profiles : ndarray, shape (R, D, nbins, 2)
        G at each of ``depths`` (NaN rows where a line lies below the floor).
    offsets : ndarray of int, shape (P+1,)
        Pack p owns realisations ``offsets[p]:offsets[p+1]``.
    bin_centres : ndarray, shape (nbins,)
        Relative to the forcing point (mean diameters).
    depth : float
        The paper's depth (mean diameters).
    depths : ndarray, shape (D,)
    bin_width : float
        For the tail magnitudes.
    rng : numpy.random.Generator
        For the bootstrap.
    n_resamples : int
        Bootstrap resamples over packs.
    trim : float
        Fraction cut at each end for the trimmed mean.
    central_window : float
        Half-width of the window about the forcing point excluded from every peak search,
        fraction of the depth (the vertical kagome lattice's central chain).

    Returns
    -------
    PhiEstimates
    """
    profiles = np.asarray(profiles, dtype=np.float64)
    centres = np.asarray(bin_centres, dtype=np.float64)
    w = float(central_window)
    per_realisation = np.array(
        [_peak_phi(profiles[i : i + 1], centres, depth, "mean", w)[1] for i in range(len(profiles))]
    )
    stats = _statistics(
        profiles, np.asarray(depth_profiles), centres, depth, np.asarray(depths), trim,
        per_realisation, w,
    )  # fmt: skip
    n_packs = len(offsets) - 1
    estimates, status, resolution = {}, {}, {}
    fit = _depth_fit(depth_profiles, centres, depths, w)
    for name, stat in stats.items():
        status[name], phi_all = stat(np.arange(len(profiles)))
        if name != "x_peak":
            resolution[name] = (
                fit[2] if name == "depth_fit" else angular_resolution(phi_all, bin_width, depth)
            )
        estimates[name] = bootstrap(
            lambda units, stat=stat: stat(rows_of_units(offsets, units))[1],
            n_packs,
            unit="packs",
            n_resamples=n_resamples,
            rng=rng,
        )
    return PhiEstimates(
        estimates=estimates,
        resolution=resolution,
        status={k: v for k, v in status.items() if k != "x_peak"},
        tail=response_tail(profiles, bin_width),
        depth=float(depth),
        n_packs=int(n_packs),
        n_realisations=len(profiles),
        extra={"depth_fit_chi2_dof": _straightness(estimates.pop("x_peak"), depths, bin_width)},
    )


def headline_phi(phi: PhiEstimates) -> tuple[str, float, float, bool, str]:
    """The estimator :data:`HEADLINE_RULE` picks for a table's headline phi.

    Parameters
    ----------
    phi : PhiEstimates

    Returns
    -------
    (estimator, phi, phi_error, resolved, reason) : tuple
        The chosen estimator's name, its phi and error (degrees: the bootstrap over packs and
        the bin resolution in quadrature), whether the error is at most
        :data:`RESOLVED_ERROR_DEG`, and why it was chosen.
    """
    fit = phi.estimates["depth_fit"]
    chi2 = phi.extra.get("depth_fit_chi2_dof", float("nan"))
    heavy = not (phi.tail.alpha >= 2.0)
    if (
        not heavy
        and phi.status["depth_fit"] == "ok"
        and np.isfinite(fit.estimate)
        and (chi2 <= STRAIGHT_CONE_CHI2)
    ):
        name, why = "depth_fit", f"straight cone (chi2/dof {chi2:.2g}), tail {phi.tail.alpha:.2g}"
    elif heavy and phi.status["median_profile_peak"] == "two_peaks":  # lattices
        name, why = "median_profile_peak", f"tail exponent {phi.tail.alpha:.2g} < 2"
    elif heavy:
        name = "trimmed_mean_profile_peak"
        why = f"tail exponent {phi.tail.alpha:.2g} < 2 and the median profile has no two peaks"
    else:
        name = "mean_profile_peak"
        why = f"no straight cone (depth fit {phi.status['depth_fit']}, chi2/dof {chi2:.2g})"
    error, resolved = estimator_error(phi, name)
    return name, float(phi.estimates[name].estimate), error, resolved, why


def estimator_error(phi: PhiEstimates, name: str) -> tuple[float, bool]:
    """One estimator's phi error as the tables give it and whether it is resolved.

    Returns
    -------
    (error, resolved) : (float, bool)
        The bootstrap over packs and the bin resolution in quadrature (degrees), and whether
        that error is at most :data:`RESOLVED_ERROR_DEG` (the criterion of
        :func:`headline_phi`, applied to any estimator).
    """
    est = phi.estimates[name]
    error = float(np.hypot(est.error, phi.resolution[name]))
    resolved = bool(np.isfinite(error) and error <= RESOLVED_ERROR_DEG)
    return error, resolved


def packs_for_resolution(phi: PhiEstimates, target: float = RESOLVED_ERROR_DEG) -> float:
    """Packs the ensemble would need for its headline error to reach ``target`` (degrees).

    The headline error is the bootstrap over packs, which falls like ``P^-1/2`` for independent
    packs, and the bin resolution, which does not:
    ``P_needed = P (boot / sqrt(target^2 - resolution^2))^2``.

    Parameters
    ----------
    phi : PhiEstimates
    target : float
        Degrees.

    Returns
    -------
    float
        ``ceil`` of that pack count (at most the current count when already resolved); ``inf``
        when the bin resolution alone exceeds ``target`` (a finer ``response.bin_width`` is
        needed), NaN without a finite headline.
    """
    name, value, _, _, _ = headline_phi(phi)
    boot, res = phi.estimates[name].error, phi.resolution[name]
    if not (np.isfinite(value) and np.isfinite(boot) and np.isfinite(res)):
        return float("nan")
    if res >= target:
        return float("inf")
    return float(np.ceil(phi.n_packs * boot**2 / (target**2 - res**2)))


def ensemble_phi_estimates(
    networks: Sequence[ContactNetwork],
    settings: ResponseSettings,
    *,
    seed: int,
    identity: tuple = (),
    n_resamples: int = 200,
    on_pack: Callable[[ContactNetwork, PackResponses], None] | None = None,
    extra_loads: Callable[[ContactNetwork], np.ndarray | None] | None = None,
) -> PhiEstimates:
    """Point responses of an ensemble and every phi estimator on them.

    Parameters
    ----------
    networks : sequence of ContactNetwork, length P
    settings : ResponseSettings
        Forcing rule, number of forcings per pack, depth, depths (at least 3), bins, strip.
    seed : int
        Config seed; each pack's forcing beads come from ``derive_rng(seed, *identity, "forcing",
        p)`` and the bootstrap from ``derive_rng(seed, *identity, "phi_bootstrap")``.
    identity : tuple
        The ensemble's identity (e.g. family and parameters) for the generators.
    n_resamples : int
        Bootstrap resamples over packs.
    on_pack : callable, optional
        ``on_pack(network, responses)`` is called with each pack's
        :class:`~isostatic.observables.realisations.PackResponses`, forces kept (``forces``), so
        that a caller can measure more on the same solves (e.g. stresses).
    extra_loads : callable, optional
        ``extra_loads(network) -> (m, N, 2) or None``: further loads of each pack solved with the
        same factorisation (``responses.extra_forces``, seen by ``on_pack``).

    Returns
    -------
    PhiEstimates
    """
    if len(settings.depths) < 3:
        raise InvalidArgumentError(
            f"settings.depths must hold at least 3 depths for the depth fit; got {settings.depths}"
        )
    x_range = common_x_range(networks, settings.bin_width)
    rows, depth_rows, offsets = [], [], [0]
    for p, net in enumerate(networks):
        rng = derive_rng(seed, *identity, "forcing", p)
        beads = choose_forcings(forcing_candidates(net, settings), settings.forcings, rng)
        r = pack_responses(
            net, beads, settings, x_range, p, depths=settings.depths,
            keep_forces=on_pack is not None,
            extra_loads=None if extra_loads is None else extra_loads(net),
        )  # fmt: skip
        if on_pack is not None:
            on_pack(net, r)
        rows.append(r.profiles[r.ok])
        depth_rows.append(r.depth_profiles[r.ok])
        offsets.append(offsets[-1] + int(np.count_nonzero(r.ok)))
    centres = 0.5 * (r.bin_edges[1:] + r.bin_edges[:-1])
    return compare_phi_estimators(
        np.concatenate(rows),
        np.concatenate(depth_rows),
        np.asarray(offsets),
        centres,
        settings.depth,
        np.asarray(settings.depths, dtype=np.float64),
        bin_width=settings.bin_width,
        rng=derive_rng(seed, *identity, "phi_bootstrap"),
        n_resamples=n_resamples,
    )
