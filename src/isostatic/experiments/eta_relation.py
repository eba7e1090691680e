"""Does sqrt(eta) follow tan(phi)? The null-stress law tested at every row of the relation study.

The null-stress law ``sigma_xx = eta sigma_yy`` (where the shear vanishes) with its
characteristics at ``tan(phi) = sqrt(eta)`` (paper Sec. V) is tested in the null-stress study at
one sweep point. Here every row of the relation study (the rhombic lattices, the lattice and the
sequential sweep points; the swapped bond networks have no measurable cone and are skipped)
measures eta two ways, each with the code path of the null-stress study:

``point``
    The point loads of the row's own light-cone measurement (:func:`phi_and_eta` keeps the
    contact forces that :func:`~isostatic.experiments.phi_estimators.ensemble_phi_estimates`
    solves: the same realisations, no second solve; a sweep point's phi comes from its response
    store, whose realisations :func:`stored_eta` solves again with the forces kept): their
    stress, coarse-grained with the disk
    of radius ``w_ratio``, is pooled over packs on the two symmetry lines x = 0 and x = W/2
    below the source (where the mean sigma_xy vanishes by the left-right symmetry of the
    ensemble, :func:`~isostatic.experiments.stress_ratios.symmetry_lines`), and eta is the ratio
    block's eta (:func:`~isostatic.experiments.stress_ratios.ratio_block`: the mean of sigma_xx
    / sigma_yy over the locations kept by its noise cut).
``uniform``
    The uniform top load of Head et al. (every top-surface bead, vertical, total 1): sigma_xx /
    sigma_yy of the pack-mean bulk stress
    (:func:`~isostatic.experiments.stress_ratios.uniform_ratio_bootstrap`), solved with the
    factorisation of the point loads.

Both are bootstrapped over packs (:func:`isostatic.resampling.bootstrap`, unit ``"packs"``) with
the relation study's resample count. Each is paired with the row's headline phi
(:func:`~isostatic.experiments.phi_estimators.headline_phi`; error: its bootstrap over packs and
the bin resolution in quadrature) and :func:`eta_study` fits ``sqrt(eta) = a + b tan(phi)``
(:func:`~isostatic.experiments.relation.fit_relation`) per method; per row ``z = (sqrt(eta) -
tan(phi)) / sqrt(sigma_sqrt_eta^2 + sigma_tan_phi^2)`` says where the law holds (|z| < 2).

A perfect rhombic lattice obeys the law exactly: every bond makes the angle theta with the
vertical, so any bond stress has ``sigma_xx / sigma_yy = tan^2(theta)``, and phi = theta.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from isostatic.errors import InsufficientDataError, InvalidArgumentError, IsostaticError
from isostatic.experiments.phi_estimators import (
    PhiEstimates,
    ensemble_phi_estimates,
    headline_phi,
)
from isostatic.experiments.relation import RelationFit, fit_relation
from isostatic.experiments.stress_ratios import (
    ERROR_UNIT,
    bootstrap_means,
    ratio_block,
    sum_stress,
    symmetry_lines,
    uniform_ratio_bootstrap,
)
from isostatic.forcing import ResponseSettings
from isostatic.network import ContactNetwork
from isostatic.observables.realisations import PackResponses, common_x_range, pack_responses
from isostatic.observables.stress_maps import (
    StressSum,
    pack_walls,
    relative_stress_sum,
    uniform_bulk_stress,
    uniform_top_load,
)
from isostatic.resampling import BootstrapEstimate
from isostatic.seeding import derive_rng

__all__ = [
    "ETA_METHODS",
    "MIN_POSITIVE_SHARE",
    "Z_HOLDS",
    "EtaRow",
    "EtaSettings",
    "EtaStudy",
    "eta_measured",
    "eta_row",
    "eta_study",
    "law_summary",
    "phi_and_eta",
    "row_z",
    "sqrt_estimate",
    "stored_eta",
    "tan_phi_estimate",
    "uniform_load",
]

#: The two measurements of eta (module docstring).
ETA_METHODS = ("point", "uniform")
#: |z| below this: the row is within the null-stress law.
Z_HOLDS = 2.0
#: sqrt(eta) of a row is measured when eta > 0 in at least this share of its pack resamples and
#: its error is below its value: otherwise eta is consistent with 0 or set by a few packs (the
#: nearly singular kagome lattices under a uniform load), and a fit would have to drop every
#: replicate in which the row has no square root.
MIN_POSITIVE_SHARE = 0.95


@dataclass(frozen=True)
class EtaSettings:
    """How eta is measured at each row (the null-stress study's settings, config
    ``null_stress``), and which families are measured.

    Attributes
    ----------
    w_ratio : float
        Disk radius of the coarse-grained stress of the point loads (mean diameters).
    min_sigma_yy_fraction, branch_min_sigma_yy_fraction, zero_shear_tol, min_sigma_yy_z : float
        The ratio block's cuts (:func:`~isostatic.experiments.stress_ratios.ratio_block`).
    uniform_margin : float
        The uniform load's bulk: the full width, this far inside the floor and top lines.
    families : tuple of str
        Families of the relation study whose rows are measured.
    """

    w_ratio: float = 4.0
    min_sigma_yy_fraction: float = 0.01
    branch_min_sigma_yy_fraction: float = 0.001
    zero_shear_tol: float = 0.05
    min_sigma_yy_z: float = 3.0
    uniform_margin: float = 4.0
    families: tuple = ("rhombic", "lattice", "sequential")

    @classmethod
    def from_null_stress(cls, section: Mapping) -> EtaSettings:
        """From the validated ``null_stress`` config section (schema defaults filled)."""
        keys = ("w_ratio", "min_sigma_yy_fraction", "branch_min_sigma_yy_fraction",
                "zero_shear_tol", "min_sigma_yy_z", "uniform_margin")  # fmt: skip
        return cls(**{k: float(section[k]) for k in keys})


@dataclass(frozen=True)
class EtaRow:
    """eta of one ensemble, both ways.

    Attributes
    ----------
    eta : mapping of str to BootstrapEstimate
        Per method of :data:`ETA_METHODS`: eta (dimensionless), bootstrapped over packs; a NaN
        estimate where the method measured nothing (the reason in ``notes``).
    n_packs : int
        Packs whose point-load stresses were pooled.
    n_realisations : int
        Point loads pooled (the realisations of the row's phi estimates).
    n_locations : int
        Symmetry-line locations kept by the ratio block.
    notes : mapping of str to str
    """

    eta: Mapping[str, BootstrapEstimate]
    n_packs: int
    n_realisations: int
    n_locations: int
    notes: Mapping[str, str]


def _nan_estimate(n_units: int, n_resamples: int) -> BootstrapEstimate:
    return BootstrapEstimate(
        math.nan, math.nan, np.full(n_resamples, np.nan), ERROR_UNIT, n_units, n_resamples,
        n_resamples,
    )  # fmt: skip


def _estimate(value: float, samples: np.ndarray, n_units: int) -> BootstrapEstimate:
    samples = np.asarray(samples, dtype=np.float64)
    good = np.isfinite(samples)
    err = float(samples[good].std(ddof=1)) if np.count_nonzero(good) > 1 else math.nan
    return BootstrapEstimate(
        float(value), err, samples, ERROR_UNIT, int(n_units), samples.size,
        int(np.count_nonzero(~good)),
    )  # fmt: skip


def uniform_load(network: ContactNetwork) -> np.ndarray | None:
    """The vertical uniform top load of total 1 as one extra load, shape (1, N, 2); None for a
    pack without a free top (:func:`~isostatic.observables.stress_maps.uniform_top_load`)."""
    try:
        return uniform_top_load(network, 0.0)[0][None]
    except IsostaticError:
        return None


def _line_window(networks, responses, walls) -> tuple[float, float]:
    """Width (the narrowest box) and the median source height above the floor line: the
    symmetry lines run from the floor line up to the source (the free top carries no stress
    above it), as in the null-stress study."""
    heights = np.concatenate([
        r.forcing_position[r.ok, 1] - w[0] for r, w in zip(responses, walls, strict=True)
    ])  # fmt: skip
    width = float(min(net.box[0] for net in networks))
    return width, float(np.median(heights)) if heights.size else 0.0


def _pack_stress(net, r, lines, s, walls) -> tuple[StressSum | None, np.ndarray | None, int]:
    """One pack: the StressSum of its realisations on the lines, the bulk stress (2, 2) of its
    uniform load, and the realisations used (those whose phi profile was measured); ``walls``
    its :func:`~isostatic.observables.stress_maps.pack_walls` (a top-surface search, computed
    once per pack)."""
    if r.forces is None:  # the factorisation failed: nothing solved
        return None, None, 0
    use = r.ok & np.isfinite(r.forces).all(axis=1)
    part = None
    if use.any():
        part = relative_stress_sum(
            net, r.forces[use], r.forcing_position[use], lines, s.w_ratio, walls=walls
        )
    bulk = None
    if r.extra_forces is not None:
        try:
            bulk = uniform_bulk_stress(net, r.extra_forces, margin=s.uniform_margin,
                                       walls=walls)[0]  # fmt: skip
        except IsostaticError:
            bulk = None
    return part, bulk, int(np.count_nonzero(use))


def eta_row(
    networks: Sequence[ContactNetwork],
    responses: Sequence[PackResponses],
    settings: EtaSettings,
    *,
    seed: int,
    identity: tuple,
    n_resamples: int,
) -> EtaRow:
    """eta of one ensemble from its point loads and from a uniform top load (module docstring).

    Parameters
    ----------
    networks : sequence of ContactNetwork, length P (>= 2)
        The row's packs (free top, periodic in x).
    responses : sequence of PackResponses, length P
        Their point responses with ``forces`` kept and the :func:`uniform_load` solved as the
        extra load (``extra_forces``), as :func:`phi_and_eta` has them solved: the realisations
        of the row's phi estimates, no second solve.
    settings : EtaSettings
    seed : int
        Config seed.
    identity : tuple
        The row's identity; the bootstraps draw from ``derive_rng(seed, *identity,
        "eta_bootstrap", method)``.
    n_resamples : int
        Bootstrap resamples over packs (the relation study's count).

    Returns
    -------
    EtaRow
    """
    s = settings
    walls = [pack_walls(net) for net in networks]
    width, source_height = _line_window(networks, responses, walls)
    lines = symmetry_lines(width, (-source_height, 0.0), s.w_ratio)
    packs = [_pack_stress(n, r, lines, s, w) for n, r, w in zip(networks, responses, walls,
                                                                strict=True)]  # fmt: skip
    notes: dict[str, str] = {}
    eta = {m: _nan_estimate(len(networks), n_resamples) for m in ETA_METHODS}
    per_pack = [part for part, _, _ in packs if part is not None]
    n_loc = 0
    if len(per_pack) > 1 and lines.shape[0] >= 3:
        rng = derive_rng(seed, *identity, "eta_bootstrap", "point")
        boot = bootstrap_means(per_pack, n_resamples, rng)
        block = ratio_block(lines, sum_stress(per_pack).mean, s, boot=boot, samples=True)
        if block["fit"] is not None:
            samples = block["eta_bootstrap_samples"]
            eta["point"] = _estimate(block["fit"]["eta"], samples, len(per_pack))
            n_loc = block["n_kept"]
        else:
            notes["point"] = f"fewer than 3 symmetry-line locations kept of {lines.shape[0]}"
    else:
        notes["point"] = f"{len(per_pack)} packs with point loads, {lines.shape[0]} locations"
    uni = [bulk for _, bulk, _ in packs if bulk is not None]
    if len(uni) > 1:
        rng = derive_rng(seed, *identity, "eta_bootstrap", "uniform")
        est = uniform_ratio_bootstrap(np.stack(uni)[:, None], n_resamples, rng)
        eta["uniform"] = _estimate(est.estimate[0], est.samples[:, 0], len(uni))
    else:
        notes["uniform"] = f"{len(uni)} packs with a solved uniform load"
    n_real = sum(n for _, _, n in packs)
    return EtaRow(eta, len(per_pack), n_real, n_loc, notes)


def phi_and_eta(
    networks: Sequence[ContactNetwork],
    settings: EtaSettings,
    response: ResponseSettings,
    *,
    seed: int,
    identity: tuple,
    n_resamples: int,
) -> tuple[PhiEstimates, EtaRow, list[PackResponses]]:
    """The phi estimates of an ensemble and its eta, on one factorisation per pack.

    :func:`~isostatic.experiments.phi_estimators.ensemble_phi_estimates` (arguments as there)
    keeps the contact forces of its point loads and solves the :func:`uniform_load` with the
    same factorisation; :func:`eta_row` turns them into stresses.

    Returns
    -------
    (PhiEstimates, EtaRow, list of PackResponses)
        The responses keep their forces (point loads and the uniform top load), for other
        readings of the same solves.
    """
    responses: list[PackResponses] = []
    phi = ensemble_phi_estimates(
        networks, response, seed=seed, identity=identity, n_resamples=n_resamples,
        on_pack=lambda _net, r: responses.append(r), extra_loads=uniform_load,
    )  # fmt: skip
    eta = eta_row(
        networks, responses, settings, seed=seed, identity=identity, n_resamples=n_resamples
    )
    return phi, eta, responses


def _same_profiles(resolved: np.ndarray, stored: np.ndarray) -> bool:
    scale = max(1.0, float(np.max(np.abs(stored), initial=0.0)))
    return resolved.shape == stored.shape and bool(
        np.allclose(resolved, stored, rtol=1e-6, atol=1e-9 * scale)
    )


def stored_eta(
    networks: Sequence[ContactNetwork],
    arrays: Mapping[str, np.ndarray],
    rows: np.ndarray,
    response: ResponseSettings,
    settings: EtaSettings,
    *,
    pack_ids: Sequence[int] | None = None,
    seed: int,
    identity: tuple,
    n_resamples: int,
) -> tuple[EtaRow, list[PackResponses]]:
    """eta of a sweep point from the realisations of its response store (:func:`eta_row`).

    The store keeps profiles, not forces, so the selected realisations are solved again: the
    same forcing beads of the same packs with the same response settings (bins over
    :func:`~isostatic.observables.realisations.common_x_range` of the packs, as the response
    job has them), the forces kept and the :func:`uniform_load` solved with the same
    factorisation. The re-solved profiles must equal the stored ones: these are the
    realisations of the point's phi, not new ones.

    Parameters
    ----------
    networks : sequence of ContactNetwork
        The point's packs as built.
    arrays : mapping
        The response store's arrays (``profiles``, ``pack_index``, ``forcing_bead``).
    rows : ndarray of bool, shape (R,)
        The realisations analysed (the angle table's
        :func:`~isostatic.experiments.angle_table.usable_rows`).
    response : ResponseSettings
        The settings the store was made with (the family's response settings).
    settings : EtaSettings
    pack_ids : sequence of int, optional
        The builder's pack index of each network (the store's ``pack_index`` values; default
        0, 1, ...).
    seed, identity, n_resamples
        As :func:`eta_row`.

    Returns
    -------
    (EtaRow, list of PackResponses)

    Raises
    ------
    InvalidArgumentError
        A re-solved realisation failed or differs from the stored one (the settings or the
        packs are not those of the store).
    """
    rows = np.asarray(rows, dtype=bool)
    packs = np.asarray(arrays["pack_index"])[rows]
    beads = np.asarray(arrays["forcing_bead"])[rows]
    stored = np.asarray(arrays["profiles"])[rows]
    x_range = common_x_range(networks, response.bin_width)
    ids = range(len(networks)) if pack_ids is None else pack_ids
    responses = []
    for p, net in zip(ids, networks, strict=True):
        mine = packs == p
        r = pack_responses(
            net, beads[mine], response, x_range, int(p), keep_forces=True,
            extra_loads=uniform_load(net),
        )  # fmt: skip
        if not (r.ok.all() and _same_profiles(r.profiles, stored[mine])):
            raise InvalidArgumentError(
                f"pack {p}: the re-solved realisations differ from the response store's (failed: "
                f"{int(np.count_nonzero(~r.ok))} of {r.ok.size}); the response settings or the "
                "packs are not those of the store"
            )
        responses.append(r)
    row = eta_row(
        networks, responses, settings, seed=seed, identity=identity, n_resamples=n_resamples
    )
    return row, responses


def sqrt_estimate(eta: BootstrapEstimate) -> BootstrapEstimate:
    """sqrt(eta) and its samples (NaN where eta <= 0 or NaN); error over the finite samples."""
    with np.errstate(invalid="ignore"):
        root = np.sqrt(np.where(np.asarray(eta.samples) > 0, eta.samples, np.nan))
    value = math.sqrt(eta.estimate) if eta.estimate > 0 else math.nan
    return _estimate(value, root, eta.n_units)


def tan_phi_estimate(phi: PhiEstimates) -> tuple[str, float, float, bool, BootstrapEstimate]:
    """The headline phi (degrees) of a row and tan(phi) as a BootstrapEstimate.

    Returns
    -------
    (estimator, phi, phi_error, resolved, tan_phi) : tuple
        As :func:`~isostatic.experiments.phi_estimators.headline_phi`; ``tan_phi`` carries the
        tangents of the estimator's bootstrap samples and, as its error, the headline error
        (bootstrap and bin resolution) propagated: ``radians(err) (1 + tan^2 phi)``.
    """
    name, value, error, resolved, _ = headline_phi(phi)
    est = phi.estimates[name]
    t = math.tan(math.radians(value)) if np.isfinite(value) else math.nan
    samples = np.tan(np.radians(np.asarray(est.samples, dtype=np.float64)))
    tan = BootstrapEstimate(
        t, math.radians(error) * (1.0 + t * t), samples, est.unit, est.n_units, est.n_resamples,
        int(np.count_nonzero(~np.isfinite(samples))),
    )  # fmt: skip
    return name, value, error, resolved, tan


def eta_measured(eta: BootstrapEstimate) -> tuple[bool, str]:
    """Whether ``eta`` (a row's estimate, bootstrapped over packs) has a square root worth
    fitting (:data:`MIN_POSITIVE_SHARE`), and why not."""
    samples = np.asarray(eta.samples, dtype=np.float64)
    if not (np.isfinite(eta.estimate) and eta.estimate > 0):
        return False, f"eta = {eta.estimate:.3g}: no square root"
    share = float(np.mean(samples > 0)) if samples.size else 0.0
    if share < MIN_POSITIVE_SHARE:
        return False, f"eta <= 0 or not measured in {100 * (1 - share):.0f} % of pack resamples"
    if not eta.error < eta.estimate:
        return False, f"error {eta.error:.3g} >= eta {eta.estimate:.3g}: set by a few packs"
    return True, ""


def row_z(sqrt_eta: BootstrapEstimate, tan_phi: BootstrapEstimate) -> float:
    """``(sqrt(eta) - tan(phi)) / sqrt(err_sqrt_eta^2 + err_tan_phi^2)`` (NaN without errors)."""
    err = math.hypot(sqrt_eta.error, tan_phi.error)
    if not (np.isfinite(err) and err > 0):
        return math.nan
    return float((sqrt_eta.estimate - tan_phi.estimate) / err)


@dataclass(frozen=True)
class EtaStudy:
    """sqrt(eta) against tan(phi) across rows.

    Attributes
    ----------
    records : tuple of dict
        One per measured row: label, family, headline phi, tan(phi), eta / sqrt(eta) / z per
        method, with errors (bootstrap over packs).
    fits : mapping of str to RelationFit or None
        ``sqrt(eta) = a + b tan(phi)`` per method over the resolved rows (key the method), and
        over the resolved sequential rows only (key ``"<method>_sequential"``: the lattices obey
        the law by construction and, with their small errors, rule the first fit). None: too
        few rows, the reason in ``failures``.
    failures : mapping of str to str
    """

    records: tuple
    fits: Mapping[str, RelationFit | None]
    failures: Mapping[str, str]


def _record(label: str, family: str, phi: PhiEstimates, eta: EtaRow) -> tuple[dict, dict]:
    name, value, error, resolved, tan = tan_phi_estimate(phi)
    rec = {"label": label, "family": family, "phi_estimator": name, "phi_deg": value,
           "phi_error_deg": error, "resolved": resolved, "tan_phi": tan.estimate,
           "tan_phi_error": tan.error, "n_packs": eta.n_packs,
           "n_realisations": eta.n_realisations, "n_locations": eta.n_locations,
           "error_unit": ERROR_UNIT, "notes": dict(eta.notes)}  # fmt: skip
    roots = {}
    for m in ETA_METHODS:
        root = sqrt_estimate(eta.eta[m])
        roots[m] = root
        z = row_z(root, tan)
        measured, why = eta_measured(eta.eta[m])
        rec.update({f"eta_{m}": eta.eta[m].estimate, f"eta_{m}_error": eta.eta[m].error,
                    f"sqrt_eta_{m}": root.estimate, f"sqrt_eta_{m}_error": root.error,
                    f"measured_{m}": measured, f"not_measured_{m}": why,
                    f"z_{m}": z, f"holds_{m}": bool(measured and abs(z) < Z_HOLDS)})  # fmt: skip
    return rec, {"tan": tan, **roots}


def eta_study(rows: Sequence[tuple[str, str, PhiEstimates, EtaRow]]) -> EtaStudy:
    """Pair each row's eta with its headline phi and fit ``sqrt(eta) = a + b tan(phi)``.

    Parameters
    ----------
    rows : sequence of (label, family, PhiEstimates, EtaRow)
        Bootstrapped with the same resample count and unit.

    Returns
    -------
    EtaStudy
        Fits over the rows whose headline phi is resolved and whose eta by that method is
        measured (:func:`eta_measured`), per method.
    """
    records, estimates = [], []
    for label, family, phi, eta in rows:
        rec, est = _record(label, family, phi, eta)
        records.append(rec)
        estimates.append(est)
    fits, failures = {}, {}
    resolved = [i for i, r in enumerate(records) if r["resolved"]]
    subsets = {"": resolved, "_sequential": [
        i for i in resolved if records[i]["family"] == "sequential"
    ]}  # fmt: skip
    for suffix, used in subsets.items():
        for m in ETA_METHODS:
            key = f"{m}{suffix}"
            rows_m = [i for i in used if records[i][f"measured_{m}"]]
            try:
                fits[key] = fit_relation(
                    [estimates[i]["tan"] for i in rows_m], [estimates[i][m] for i in rows_m],
                    [records[i]["label"] for i in rows_m],
                    name=f"sqrt(eta) ({m} load) vs tan(phi){suffix.replace('_', ', ')} rows",
                )  # fmt: skip
            except InsufficientDataError as exc:
                fits[key], failures[key] = None, str(exc)
    return EtaStudy(tuple(records), fits, failures)


def _in_sigma(value, fit, error: str) -> float | None:
    err = None if fit is None else getattr(fit, error)
    if err is None or not (np.isfinite(err) and err > 0):
        return None
    return float(value / err)


def law_summary(study: EtaStudy) -> dict:
    """Where the law sqrt(eta) = tan(phi) holds: per method, the rows within and beyond
    :data:`Z_HOLDS` sigma, and the fit's distances from a = 0 and b = 1 in its errors."""
    out = {}
    for m in ETA_METHODS:
        rows = [r for r in study.records if r[f"measured_{m}"] and np.isfinite(r[f"z_{m}"])]
        fit = study.fits.get(m)
        out[m] = {
            "z_holds": Z_HOLDS,
            "rows_within": [r["label"] for r in rows if r[f"holds_{m}"]],
            "rows_beyond": [r["label"] for r in rows if not r[f"holds_{m}"]],
            "rows_unmeasured": [r["label"] for r in study.records if r not in rows],
            "fit_a_minus_0_sigma": _in_sigma(None if fit is None else fit.a, fit, "a_error"),
            "fit_b_minus_1_sigma": _in_sigma(None if fit is None else fit.b - 1.0, fit, "b_error"),
        }
    return out
