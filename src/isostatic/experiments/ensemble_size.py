"""Speed against accuracy of the ensembles (speed/accuracy study, chart 2).

Chart 2: ensemble size
----------------------
From the stored per-realisation G_y profiles of a sweep point (no re-solving), the light-cone angle
phi of nested random subsets of **packs** (a pack contributes all its realisations: realisations
of one pack share its disorder and are correlated, and a pack is the unit of cost), for
``n_draws`` random pack orders seeded from the config seed and the point id. At each subset
size the record holds

- ``phi`` of the subset's mean profile (mean and spread over the draws),
- ``pack_bootstrap_std``: standard deviation of phi over resamples of the subset's packs with
  replacement (:func:`isostatic.resampling.bootstrap`, the honest statistical error; mean over
  draws),
- ``row_bootstrap_std``: the bootstrap over realisations that
  :func:`~isostatic.observables.light_cone.light_cone_angle` reports (ignores the correlation
  within a pack),
- ``rms_deviation``: root-mean-square of ``phi(subset) - phi(all packs)`` over the draws (shrinks to
  zero at the full ensemble by construction: a finite-population check, not an error estimate),
- the compute cost of the subset (core-seconds: build of its packs plus the solves of its
  realisations, see :func:`point_costs`).

The statistical error is fitted as ``err(R) = a R^(-1/2)`` (fixed exponent, least squares in log
space over subsets of at least ``min_fit_packs`` packs); a free power law is fitted beside it as a
check. The total error adds the bin resolution of phi in quadrature (it does not shrink with R),
so the realisations needed for a total accuracy T are ``R = a^2 / (T^2 - resolution^2)`` and
none for ``T <= resolution`` (a finer bin is needed, not more realisations).

The noise function c(N_R) (:func:`~isostatic.observables.noise.noise_function`) of every point is
recorded beside it, with its slope by :func:`~isostatic.observables.noise.noise_slope`. The
phi error of the whole ensemble is a bootstrap over packs
(:func:`~isostatic.experiments.light_cones.pack_light_cone`).

Pure and in memory (:mod:`isostatic.experiments`); :mod:`isostatic.workflow.jobs.ensemble_size`
reads the stores and benchmarks and writes the chart and JSON.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.experiments.light_cones import error_unit, pack_light_cone
from isostatic.observables.light_cone import light_cone_angle
from isostatic.observables.noise import noise_function, noise_slope
from isostatic.resampling import bootstrap
from isostatic.seeding import derive_rng

__all__ = [
    "DEFAULT_DPHI_MIN",
    "EnsembleSizeStudy",
    "SubsetRecord",
    "ensemble_size_study",
    "fit_inverse_sqrt",
    "point_costs",
    "subset_sizes",
]


#: Default ``dphi_min`` of :func:`isostatic.packs.jammed.jammed` (its ``force_tol`` depends on
#: N: :func:`isostatic.packs.jammed.default_tolerances`).
DEFAULT_DPHI_MIN = 1e-12


@dataclasses.dataclass(frozen=True)
class SubsetRecord:
    """Light-cone angle of nested random subsets of ``n_packs`` packs (over the draws).

    Angles and errors in degrees; ``cost`` in core-seconds (nan when unknown).
    """

    n_packs: int
    n_realisations: float
    phi_mean: float
    phi_spread: float
    pack_bootstrap_std: float
    row_bootstrap_std: float
    rms_deviation: float
    single_peak_fraction: float
    cost: float


@dataclasses.dataclass(frozen=True)
class EnsembleSizeStudy:
    """Chart-2 record of one sweep point.

    Attributes
    ----------
    label : str
        Sweep point id.
    n_packs, n_realisations : int
        Of the whole stored ensemble.
    phi, phi_error, status : float, float, str
        :func:`~isostatic.observables.light_cone.light_cone_angle` of all realisations (degrees);
        ``phi_error`` from a bootstrap over packs with the bin resolution in quadrature.
    resolution : float
        Bin-resolution part of phi's error (degrees); does not shrink with R.
    subsets : tuple of SubsetRecord
    fit_a : float
        ``a`` of ``pack_bootstrap_std = a R^(-1/2)`` (degrees), nan when not fittable.
    fit_exponent, fit_prefactor : float
        Free power-law fit ``err = p R^(-b)``: ``b`` and ``p`` (check of the exponent 1/2).
    fit_consistent : bool
        The free exponent lies in [0.3, 0.7]: the R^(-1/2) extrapolation is supported by the
        data. When False (typically b ~ 0-0.2 over the stored range: the peak position of the
        mean profile still jumps between realisation subsets), ``R_total`` is optimistic.
    targets : tuple of dict
        Per target accuracy T (degrees): ``R_statistical = (a / T)^2``, ``R_total`` (with the
        resolution; None when ``T <= resolution``), ``R_total_free_fit`` (the same from the free
        power law; None when ``b <= 0.05``), ``packs_total``, ``cost_total`` (core-seconds, for
        ``R_total``).
    cost_per_pack, cost_per_realisation : float
        Mean build core-seconds per pack and solve core-seconds per realisation.
    cost_source : str
    noise : dict
        ``N_R``, ``c_mean``, ``c_std`` and the log-log ``slope``, ``slope_err`` of c(N_R)
        (:func:`~isostatic.observables.noise.noise_slope`; absent for fewer than 3 N_R).
    phi_error_unit : str
        Resampling unit of ``phi_error`` (``"packs"``; ``"realisations"`` for a single pack).
    """

    label: str
    family: str
    n_packs: int
    n_realisations: int
    phi: float
    phi_error: float
    status: str
    resolution: float
    subsets: tuple[SubsetRecord, ...]
    fit_a: float
    fit_exponent: float
    fit_prefactor: float
    fit_consistent: bool
    targets: tuple[dict, ...]
    cost_per_pack: float
    cost_per_realisation: float
    cost_source: str
    noise: dict
    phi_error_unit: str = "packs"


def subset_sizes(n_packs: int, n_sizes: int = 8) -> list[int]:
    """Distinct, roughly geometric pack counts from 1 to ``n_packs`` (inclusive)."""
    if isinstance(n_packs, bool) or not isinstance(n_packs, (int, np.integer)) or n_packs < 1:
        raise ValueError(f"n_packs must be an integer >= 1; got {n_packs!r}")
    if isinstance(n_sizes, bool) or not isinstance(n_sizes, (int, np.integer)) or n_sizes < 1:
        raise ValueError(f"n_sizes must be an integer >= 1; got {n_sizes!r}")
    return sorted({round(float(v)) for v in np.geomspace(1, n_packs, n_sizes)})


def fit_inverse_sqrt(n: np.ndarray, err: np.ndarray) -> tuple[float, float, float]:
    """Fit ``err = a n^(-1/2)`` and a free ``err = p n^(-b)`` (least squares in log space).

    Parameters
    ----------
    n, err : ndarray, shape (m,)
        Only entries with finite positive values count.

    Returns
    -------
    a, b, p : float
        nan when fewer than 1 (``a``) or 2 (``b``, ``p``) usable points.
    """
    n = np.asarray(n, dtype=np.float64)
    err = np.asarray(err, dtype=np.float64)
    ok = np.isfinite(n) & np.isfinite(err) & (n > 0) & (err > 0)
    if not np.any(ok):
        return math.nan, math.nan, math.nan
    a = float(np.exp(np.mean(np.log(err[ok]) + 0.5 * np.log(n[ok]))))
    if np.count_nonzero(ok) < 2 or np.ptp(np.log(n[ok])) == 0:
        return a, math.nan, math.nan
    slope, intercept = np.polyfit(np.log(n[ok]), np.log(err[ok]), 1)
    return a, float(-slope), float(np.exp(intercept))


def point_costs(
    scalars: Mapping[str, np.ndarray],
    n_attempted: int,
    build_benchmark: Mapping[str, float] | None,
    respond_benchmark: Mapping[str, float] | None,
) -> tuple[dict[int, float], float, str]:
    """Build cost per pack and solve cost per realisation of a sweep point (core-seconds).

    Build: the per-pack ``build_time_s`` / ``build_time`` of the ensemble store when present
    (time inside the builder), else the build job's benchmark ``cpu_time`` divided by the packs.
    Solve: the respond job's benchmark ``cpu_time`` divided by the attempted realisations (no
    per-realisation time is stored). Benchmark-based costs include the job's start-up (imports,
    Dask cluster, store I/O), so they are upper bounds.

    Returns
    -------
    pack_cost : dict pack index -> core-seconds
    realisation_cost : float
    source : str
    """
    idx = np.asarray(scalars.get("pack_index", []), dtype=np.int64)
    n_p = idx.size
    parts = []
    per_pack = None
    for name in ("build_time_s", "build_time"):
        if name in scalars:
            per_pack = np.asarray(scalars[name], dtype=np.float64)
            parts.append(f"build: per-pack {name} of the ensemble store")
            break
    if per_pack is None:
        if build_benchmark and "cpu_time" in build_benchmark and n_p:
            per_pack = np.full(n_p, build_benchmark["cpu_time"] / n_p)
            parts.append("build: job benchmark cpu_time / packs (includes job start-up)")
        else:
            per_pack = np.full(n_p, math.nan)
            parts.append("build: unknown (no per-pack times, no benchmark)")
    if respond_benchmark and "cpu_time" in respond_benchmark and n_attempted:
        per_real = respond_benchmark["cpu_time"] / n_attempted
        parts.append("solve: respond benchmark cpu_time / attempted realisations "
                     "(includes job start-up)")  # fmt: skip
    else:
        per_real = math.nan
        parts.append("solve: unknown (no benchmark)")
    costs = dict(zip(idx.tolist(), per_pack.tolist(), strict=True))
    return costs, float(per_real), "; ".join(parts)


def _phi_of_mean(mean: np.ndarray, x: np.ndarray, depth: float, window: float) -> tuple[float, str]:
    cone = light_cone_angle(mean[None], x, depth, n_bootstrap=0, central_window=window)
    return cone.phi, cone.status


@dataclasses.dataclass(frozen=True, eq=False)
class _Packs:
    """Per-pack sums of the G_y profiles of one ensemble (P packs, nbins bins)."""

    g: np.ndarray  # (R, nbins) G_y per realisation
    x: np.ndarray  # (nbins,) bin centres
    inverse: np.ndarray  # (R,) pack of each row, 0..P-1
    sums: np.ndarray  # (P, nbins)
    counts: np.ndarray  # (P,) realisations per pack
    build: np.ndarray  # (P,) build core-seconds (nan: unknown)

    def phi(self, packs: np.ndarray, depth: float, window: float) -> tuple[float, str]:
        """Headline phi of the mean profile of the chosen packs (with repetition)."""
        mean = self.sums[packs].sum(axis=0) / self.counts[packs].sum()
        return _phi_of_mean(mean, self.x, depth, window)


def _check_inputs(profiles, pack_index, label, n_draws, n_bootstrap) -> tuple[np.ndarray, ...]:
    arr = np.asarray(profiles, dtype=np.float64)
    g = arr[:, :, 1] if arr.ndim == 3 else arr
    if g.ndim != 2 or g.shape[0] < 2:
        raise ValueError(f"profiles must hold at least 2 realisations; got shape {arr.shape}")
    if not np.all(np.isfinite(g)):
        raise ValueError(f"{label}: profiles must be finite")
    packs_of = np.asarray(pack_index, dtype=np.int64)
    if packs_of.shape != (g.shape[0],):
        raise ValueError(f"pack_index must have shape ({g.shape[0]},); got {packs_of.shape}")
    for name, v in (("n_draws", n_draws), ("n_bootstrap", n_bootstrap)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < 1:
            raise ValueError(f"{name} must be an integer >= 1; got {v!r}")
    return g, packs_of


def _pack_sums(g, x, packs_of, pack_cost) -> tuple[np.ndarray, _Packs]:
    packs, inverse = np.unique(packs_of, return_inverse=True)
    sums = np.zeros((packs.size, g.shape[1]))
    np.add.at(sums, inverse, g)
    counts = np.bincount(inverse, minlength=packs.size).astype(np.float64)
    build = np.array(
        [float(pack_cost.get(int(p), math.nan)) if pack_cost else math.nan for p in packs]
    )
    return packs, _Packs(g, x, inverse, sums, counts, build)


def _subset_record(
    data: _Packs, k: int, orders, *, depth, window, seed, label, n_bootstrap, realisation_cost,
    full_phi,
) -> SubsetRecord:  # fmt: skip
    """The record of the subsets of the first ``k`` packs of every draw's order."""
    phis, singles, pboot, rboot, nreal, cost = [], 0, [], [], [], []
    for d, order in enumerate(orders):
        chosen = order[:k]
        phi, status = data.phi(chosen, depth, window)
        phis.append(phi)
        singles += status == "single_peak"
        rng = derive_rng(seed, "ensemble_size", label, "bootstrap", k, d)
        if k > 1 and n_bootstrap > 1:
            est = bootstrap(
                lambda units, chosen=chosen: data.phi(chosen[units], depth, window)[0], k,
                unit="packs", n_resamples=int(n_bootstrap), rng=rng,
            )  # fmt: skip
            pboot.append(est.error)
        rows = np.isin(data.inverse, chosen)
        if rows.sum() >= 2:
            # The realisation bootstrap, kept to show how much narrower it is (same generator,
            # continued after the pack bootstrap).
            rboot.append(
                light_cone_angle(
                    data.g[rows], data.x, depth, seed=rng, n_bootstrap=n_bootstrap,
                    central_window=window,
                ).bootstrap_std
            )  # fmt: skip
        nreal.append(float(data.counts[chosen].sum()))
        cost.append(float(data.build[chosen].sum() + realisation_cost * data.counts[chosen].sum()))
    phis_a = np.asarray(phis)
    n_draws = len(orders)
    return SubsetRecord(
        n_packs=int(k),
        n_realisations=float(np.mean(nreal)),
        phi_mean=float(phis_a.mean()),
        phi_spread=float(phis_a.std(ddof=1)) if n_draws > 1 else math.nan,
        pack_bootstrap_std=float(np.mean(pboot)) if pboot else math.nan,
        row_bootstrap_std=float(np.mean(rboot)) if rboot else math.nan,
        rms_deviation=float(np.sqrt(np.mean((phis_a - full_phi) ** 2))),
        single_peak_fraction=singles / n_draws,
        cost=float(np.mean(cost)),
    )


def _target_rows(targets, a, b, p, resolution, per_real, cost_pack, realisation_cost):
    """Realisations, packs and core-seconds needed for each target accuracy (degrees)."""
    rows = []
    for t in targets:
        t = float(t)
        if not (math.isfinite(t) and t > 0):
            raise ValueError(f"targets must be positive degrees; got {t!r}")
        r_stat = (a / t) ** 2 if math.isfinite(a) else math.nan
        reachable = t > resolution and math.isfinite(a)
        r_tot = a**2 / (t**2 - resolution**2) if reachable else None
        row = {"target_deg": t, "R_statistical": r_stat, "R_total": r_tot,
               "reachable": bool(reachable)}  # fmt: skip
        # The same inversion with the free power law p R^-b (None when b <= 0.05: the error
        # does not fall measurably over the subsets, so no R can be promised).
        row["R_total_free_fit"] = (
            (p / math.sqrt(t**2 - resolution**2)) ** (1.0 / b)
            if t > resolution and math.isfinite(b) and b > 0.05
            else None
        )
        if r_tot is not None:
            n_packs_needed = math.ceil(r_tot / per_real)
            row["packs_total"] = n_packs_needed
            row["cost_total"] = n_packs_needed * cost_pack + r_tot * realisation_cost
        else:
            row["packs_total"] = None
            row["cost_total"] = None
            row["why"] = (
                f"the bin resolution alone gives {resolution:.2f} deg >= {t:g} deg: "
                "use finer bins (response.bin_width), not more realisations"
                if math.isfinite(a)
                else "no fit"
            )
        rows.append(row)
    return rows


def _noise_record(g: np.ndarray, seed: int, label: str, n_splits: int) -> dict[str, Any]:
    """c(N_R) over the powers of two up to R // 2 and its slope by noise_slope."""
    r = g.shape[0]
    nr = [2**j for j in range(int(math.log2(r // 2)) + 1)] if r >= 2 else []
    if not nr:
        return {}
    nf = noise_function(
        g, nr, n_splits=n_splits, seed=derive_rng(seed, "ensemble_size_noise", label)
    )
    noise: dict[str, Any] = {"N_R": nf.n_realisations.tolist(), "c_mean": nf.mean.tolist(),
                             "c_std": nf.std.tolist()}  # fmt: skip
    fit = noise_slope(nf)
    if math.isfinite(fit.slope):
        noise.update(slope=fit.slope, slope_err=fit.slope_error, slope_chi2_dof=fit.chi2_dof)
    return noise


def ensemble_size_study(
    profiles: np.ndarray,
    bin_centres: np.ndarray,
    depth: float,
    pack_index: np.ndarray,
    *,
    seed: int,
    label: str,
    family: str = "",
    central_window: float = 0.0,
    n_draws: int = 6,
    n_bootstrap: int = 100,
    sizes: Sequence[int] | None = None,
    pack_cost: Mapping[int, float] | None = None,
    realisation_cost: float = math.nan,
    cost_source: str = "",
    targets: Sequence[float] = (0.5, 1.0, 2.0, 5.0),
    min_fit_packs: int = 3,
    noise_splits: int = 25,
) -> EnsembleSizeStudy:
    """Light-cone angle and its error against the number of realisations (module docstring).

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins, 2) or (R, nbins)
        Per-realisation profiles (G_y is component 1), per unit force per mean diameter.
    bin_centres : ndarray, shape (nbins,)
        Mean diameters, relative to the forcing bead.
    depth : float
        Depth of the profiles (mean diameters).
    pack_index : ndarray, shape (R,)
        Pack of each realisation.
    seed : int
        Config seed; draws use ``derive_rng(seed, "ensemble_size", label, ...)``.
    label : str
        Sweep point id (part of the seed identity).
    central_window : float
        Passed to :func:`~isostatic.observables.light_cone.light_cone_angle`.
    n_draws, n_bootstrap : int
        Random pack orders and bootstrap resamples per subset.
    sizes : sequence of int, optional
        Subset sizes in packs (default :func:`subset_sizes`).
    pack_cost : mapping pack index -> core-seconds, optional
        Build cost of each pack.
    realisation_cost : float
        Solve cost of one realisation (core-seconds).
    targets : sequence of float
        Accuracies of phi (degrees) to invert the fit for.
    min_fit_packs : int
        Smallest subset (packs) in the fit (the pack bootstrap of 1 or 2 packs is meaningless).
    noise_splits : int
        Random splits per N_R of the noise function.

    Returns
    -------
    EnsembleSizeStudy
    """
    g, packs_of = _check_inputs(profiles, pack_index, label, n_draws, n_bootstrap)
    x = np.asarray(bin_centres, dtype=np.float64)
    packs, data = _pack_sums(g, x, packs_of, pack_cost)
    n_p = packs.size
    realisation_cost = float(realisation_cost)
    full = pack_light_cone(
        g, x, depth, packs_of, rng=derive_rng(seed, "ensemble_size", label, "full"),
        n_resamples=max(int(n_bootstrap), 2), central_window=central_window,
    )  # fmt: skip
    sizes = subset_sizes(n_p) if sizes is None else sorted({int(s) for s in sizes})
    if any(s < 1 or s > n_p for s in sizes):
        raise ValueError(f"sizes must lie in 1..{n_p} (packs); got {list(sizes)}")
    orders = [derive_rng(seed, "ensemble_size", label, "order", d).permutation(n_p)
              for d in range(n_draws)]  # fmt: skip
    common = {"depth": depth, "window": central_window, "seed": seed, "label": label,
              "n_bootstrap": n_bootstrap, "realisation_cost": realisation_cost,
              "full_phi": full.phi}  # fmt: skip
    subsets = [_subset_record(data, k, orders, **common) for k in sizes]
    fit_rows = [s for s in subsets if s.n_packs >= min_fit_packs]
    a, b, p = fit_inverse_sqrt(
        np.array([s.n_realisations for s in fit_rows]),
        np.array([s.pack_bootstrap_std for s in fit_rows]),
    )
    cost_pack = float(np.nanmean(data.build)) if np.any(np.isfinite(data.build)) else math.nan
    return EnsembleSizeStudy(
        label=label, family=family, n_packs=int(n_p), n_realisations=int(g.shape[0]),
        phi=float(full.phi), phi_error=float(full.phi_error), status=full.status,
        resolution=float(full.resolution), subsets=tuple(subsets), fit_a=a, fit_exponent=b,
        fit_prefactor=p, fit_consistent=bool(math.isfinite(b) and 0.3 <= b <= 0.7),
        targets=tuple(_target_rows(targets, a, b, p, full.resolution, float(data.counts.mean()),
                                   cost_pack, realisation_cost)),
        cost_per_pack=cost_pack, cost_per_realisation=realisation_cost, cost_source=cost_source,
        noise=_noise_record(g, seed, label, noise_splits), phi_error_unit=error_unit(packs_of),
    )  # fmt: skip
