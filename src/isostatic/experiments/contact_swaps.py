"""Contact-swap experiments (paper Sec. VI, Fig. FixContactAngles; issue 15), in memory.

Experiments
-----------
From the first ``packs`` packs of one sequential point (:func:`sequential_swaps`):

* ``sequential_original``: the packs as built (the reference);
* ``sequential_flat``: swapped toward the flat P(theta) (or ``SwapSettings.target``);
* ``sequential_restored``: the flattened packs swapped back toward each pack's own original
  P(theta);
* ``hyperstatic_original``: contacts added between all pairs closer than ``hyperstatic_factor
  (r_i + r_j)`` (:func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts`);
* ``hyperstatic_peaked``: those hyperstatic packs swapped toward each pack's original (peaked)
  P(theta), with candidate pairs within ``hyperstatic_neighbour_factor (r_i + r_j)``.

From the first ``packs`` packs of one isotropic point (:func:`isotropic_swaps`):

* ``isotropic_ceiling_original``: floor cut at y = 0 plus hard ceiling (the boundary beads fixed;
  :data:`~isostatic.floors.preparations.ISOTROPIC_PREPARE` ``"ceiling"``), the only isotropic
  variant whose M has full row rank (a floor cut alone leaves null modes);
* ``isotropic_peaked``: those networks swapped toward the pooled P(theta) of a sequential
  ensemble.

Every variant of a pack is forced at the same beads (one forcing identity per family), with the
family's forcing rule (:class:`~isostatic.forcing.ResponseSettings`), ``forcings`` realisations
per pack. One task per pack (:func:`swap_sequential_pack`, :func:`swap_isotropic_pack`) runs its
swaps and all its responses; the caller may map the tasks in parallel (``mapper``).

Summary of an experiment (:func:`experiment_summary`)
-----------------------------------------------------
``theta_mean_deg`` (+- sem over packs), ``phi_deg`` (light cone of the mean profile,
:func:`~isostatic.observables.light_cone.light_cone_angle`, +- ``phi_err_deg`` from a bootstrap
over packs with the bin resolution in quadrature), ``phi_median_deg`` (of the median profile),
``noise_slope`` (:func:`~isostatic.observables.noise.noise_slope`, the package's one estimator:
weighted log-log fit of c(N_R) over N_R = 4, 8, ... <= R / 2; -1/2 for a response that averages,
0 when it does not) and ``two_peak_significance``. Every error names its resampling unit
(``"packs"``; ``"realisations"`` only when the store has a single pack).

Two-peak significance
---------------------
The cones are looked for where the reference packs have them: ``x_c = depth tan(phi_ref)``, with
``phi_ref`` the light-cone angle of ``sequential_original`` (45 degrees if that is not two-peaked).
With ``g`` the mean ``-G_y`` profile (linear interpolation between bin centres), the contrast is
``C = (g(-x_c) + g(x_c)) / 2 - g(0)``: positive for cones, negative for a central peak. Its error
is the standard deviation of C over 500 bootstrap resamples of the packs
(:func:`isostatic.resampling.bootstrap`), and the significance is ``C / error``. Fixing x_c from
the reference (rather than taking the side maxima of each profile) keeps a noisy flat profile from
scoring positive.

Contact-angle figures (Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles):
:func:`angle_figures`. Lengths in mean bead diameters, angles in degrees unless stated.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.errors import InsufficientDataError
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.angles import (
    angle_distribution,
    contact_angles,
    mean_contact_angle,
    size_resolved_angle_distribution,
)
from isostatic.observables.light_cone import LightCone, light_cone_angle
from isostatic.observables.noise import NoiseFunction, NoiseSlope, noise_function, noise_slope
from isostatic.observables.realisations import PackResponses, common_x_range, pack_responses
from isostatic.resampling import bootstrap, rows_of_units
from isostatic.seeding import derive_rng, derive_seed_sequence

from . import serial_map

__all__ = [
    "CURVE_BLOCK",
    "ISOTROPIC_EXPERIMENTS",
    "KAGOME_WINDOW_DEG",
    "NOISE_FIT_MIN",
    "SEQUENTIAL_EXPERIMENTS",
    "AngleFigures",
    "SwapPack",
    "SwapRun",
    "SwapSettings",
    "SwapSummary",
    "angle_figures",
    "experiment_summary",
    "isotropic_swaps",
    "kagome_mean_angle",
    "reference_cone_x",
    "sequential_swaps",
    "stage_summaries",
    "summarise_swaps",
    "swap_isotropic_pack",
    "swap_noise_function",
    "swap_sequential_pack",
    "two_peak_significance",
]

SEQUENTIAL_EXPERIMENTS = (
    "sequential_original",
    "sequential_flat",
    "sequential_restored",
    "hyperstatic_original",
    "hyperstatic_peaked",
)
ISOTROPIC_EXPERIMENTS = ("isotropic_ceiling_original", "isotropic_peaked")

#: Attempts per block of the acceptance curves in the swap records.
CURVE_BLOCK = 100

#: Smallest N_R of the noise-function slope fit: below it c stays near 1 for every ensemble.
NOISE_FIT_MIN = 4

#: Resamples of the two-peak contrast bootstrap and of the light-cone bootstrap (over packs).
CONTRAST_RESAMPLES = 500
CONE_RESAMPLES = 200

#: Folded angles (degrees) of the kagome contacts averaged for <theta>: neither the horizontal
#: (kagome_horizontal) nor the vertical (kagome_vertical) family of bonds.
KAGOME_WINDOW_DEG = (15.0, 75.0)

Mapper = Callable[[Callable[..., Any], Sequence[tuple]], list]


@dataclasses.dataclass(frozen=True)
class SwapSettings:
    """The ``contact_swaps`` config section (the schema documents each key and its default).

    Attributes
    ----------
    packs, forcings_per_pack : int
        Packs used and realisations per pack.
    bins : int
        Bins of the folded densities on [0, pi/2] (the target's length when one is given).
    neighbour_factor, hyperstatic_factor, hyperstatic_neighbour_factor : float
        Candidate-pair and hyperstatic-contact distances in units of ``r_i + r_j``.
    stop_rate : float
        Stop when the acceptance rate over ``window`` attempts falls below it.
    window, max_attempts : int
    target : tuple of float or None
        First-stage target density of the sequential packs (per radian); None: flat.
    """

    packs: int
    forcings_per_pack: int
    bins: int
    neighbour_factor: float
    hyperstatic_factor: float
    hyperstatic_neighbour_factor: float
    stop_rate: float
    window: int
    max_attempts: int
    target: tuple[float, ...] | None

    @classmethod
    def from_dict(cls, record: Mapping[str, Any]) -> SwapSettings:
        """Inverse of ``dataclasses.asdict`` (a rule's ``params.swaps``)."""
        target = record["target"]
        return cls(**{**record, "target": None if target is None else tuple(target)})

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> SwapSettings:
        """From a validated config (:func:`isostatic.workflow.config.validate_config`: the
        schema has filled every default)."""
        c = config["contact_swaps"]
        target = c["target"]
        return cls(
            packs=int(c["packs"]),
            forcings_per_pack=int(c["forcings_per_pack"]),
            bins=int(c["bins"]) if target is None else len(target),
            neighbour_factor=float(c["neighbour_factor"]),
            hyperstatic_factor=float(c["hyperstatic_factor"]),
            hyperstatic_neighbour_factor=float(c["hyperstatic_neighbour_factor"]),
            stop_rate=float(c["stop_rate"]),
            window=int(c["window"]),
            max_attempts=int(c["max_attempts"]),
            target=None if target is None else tuple(float(v) for v in target),
        )

    def target_density(self) -> np.ndarray:
        """The first-stage target of the sequential packs: flat, or the user's histogram."""
        from isostatic.packs.contact_swaps import flat_target

        return flat_target(self.bins) if self.target is None else np.asarray(self.target)

    def swap_kwargs(self, neighbours: float) -> dict[str, Any]:
        """Keyword arguments of :func:`~isostatic.packs.contact_swaps.swap_contacts`."""
        return dict(
            neighbours=neighbours,
            stop_rate=self.stop_rate,
            window=self.window,
            max_attempts=self.max_attempts,
        )


# ------------------------------------------------------------------------------ per pack
@dataclasses.dataclass(frozen=True)
class SwapPack:
    """The swap stages and responses of one pack (one task).

    Attributes
    ----------
    pack_index : int
    responses : dict str -> PackResponses
        Per experiment (every variant of the pack forced at the same beads).
    records : dict str -> dict
        Per swap stage its JSON-ready record (:func:`_record_json`), or ``{"failed": reason}``.
    mean_angle_deg, coordination : dict str -> float or None
        Per experiment <theta> (degrees, contacts touching no fixed bead) and Z = 2 C / N;
        None where the variant could not be made.
    """

    pack_index: int
    responses: dict
    records: dict
    mean_angle_deg: dict
    coordination: dict


def _record_json(record, network_before, network_after) -> dict[str, Any]:
    ends, rate = record.acceptance_curve(CURVE_BLOCK)
    return {
        **record.summary(),
        "curve_attempts": ends.tolist(),
        "curve_rate": rate.tolist(),
        "accepted_at": record.accepted_at.tolist(),
        "distance": record.distance.tolist(),
        "edges": record.edges.tolist(),
        "initial_density": record.initial_density.tolist(),
        "target": record.target.tolist(),
        "final_density": record.final_density.tolist(),
        "mean_angle_before_deg": _mean_angle(network_before),
        "mean_angle_after_deg": _mean_angle(network_after),
    }


def _mean_angle(network: ContactNetwork) -> float:
    """Mean folded contact angle (degrees) over contacts touching no fixed bead."""
    keep = ~network.fixed[network.contacts].any(axis=1)
    theta = contact_angles(network)[keep]
    return float(np.degrees(theta.mean())) if theta.size else math.nan


def _respond(
    networks: Mapping[str, ContactNetwork | None],
    settings: ResponseSettings,
    x_range,
    pack_index: int,
    seed: int,
    identity: tuple,
    failures: Mapping[str, str],
) -> dict[str, PackResponses]:
    """Responses of every variant of one pack at the same forcing beads."""
    reference = next(net for net in networks.values() if net is not None)
    rng = derive_rng(seed, "response", *identity, int(pack_index))
    beads = choose_forcings(forcing_candidates(reference, settings), settings.forcings, rng)
    none = np.zeros(1, np.int64)
    out = {}
    for name, net in networks.items():
        if net is None:
            out[name] = pack_responses(reference, none, settings, x_range, pack_index,
                                       pack_status=failures[name])  # fmt: skip
        elif beads.size == 0:
            out[name] = pack_responses(net, none, settings, x_range, pack_index,
                                       pack_status="no_candidate")  # fmt: skip
        else:
            out[name] = pack_responses(net, beads, settings, x_range, pack_index)
    return out


def _swap(network, target, seed_seq, kwargs):
    """swap_contacts, or (None, reason) when M lacks full row rank (the move set's premise)."""
    from isostatic.packs.contact_swaps import swap_contacts

    try:
        return swap_contacts(network, target, seed=seed_seq, **kwargs)
    except ValueError as exc:
        return None, f"swap_failed: {exc}"


def _pack_result(pack_index, nets, responses, records) -> SwapPack:
    return SwapPack(
        pack_index=int(pack_index),
        responses=responses,
        records=records,
        mean_angle_deg={n: (_mean_angle(v) if v is not None else None) for n, v in nets.items()},
        coordination={
            n: (2.0 * v.n_contacts / v.n_beads if v is not None else None) for n, v in nets.items()
        },
    )


def swap_sequential_pack(
    network: ContactNetwork,
    pack_index: int,
    settings: ResponseSettings,
    x_range,
    seed: int,
    point_id: str,
    swap: SwapSettings,
) -> SwapPack:
    """One task: the three swap stages and the responses of the five variants of one pack.

    Swap stage ``s`` is seeded with ``derive_seed_sequence(seed, "contact_swaps", point_id,
    pack_index, s)``; the forcing beads with ``derive_rng(seed, "response", "contact_swaps",
    point_id, pack_index)``. ``x_range``: the common profile range of the ensemble
    (:func:`~isostatic.observables.realisations.common_x_range`).
    """
    from isostatic.packs.contact_swaps import folded_density
    from isostatic.packs.hyperstatic import nearest_neighbour_contacts

    def seq(stage):
        return derive_seed_sequence(seed, "contact_swaps", point_id, int(pack_index), stage)

    own = folded_density(network, swap.bins).density
    kw = swap.swap_kwargs(swap.neighbour_factor)
    nets: dict[str, ContactNetwork | None] = {"sequential_original": network}
    failures: dict[str, str] = {}
    records: dict[str, Any] = {}
    flat, rec = _swap(network, swap.target_density(), seq("flat"), kw)
    stages = [("sequential_flat", network, flat, rec)]
    if flat is not None:
        restored, rec2 = _swap(flat, own, seq("restored"), kw)
    else:
        restored, rec2 = None, rec
    stages.append(("sequential_restored", flat, restored, rec2))
    hyper = nearest_neighbour_contacts(network, factor=swap.hyperstatic_factor)
    peaked, rec3 = _swap(
        hyper, own, seq("hyperstatic_peaked"), swap.swap_kwargs(swap.hyperstatic_neighbour_factor)
    )
    stages.append(("hyperstatic_peaked", hyper, peaked, rec3))
    for name, before, after, record in stages:
        nets[name] = after
        if after is None:
            failures[name] = record
            records[name] = {"failed": record}
        else:
            records[name] = _record_json(record, before, after)
    nets["hyperstatic_original"] = hyper
    nets = {name: nets[name] for name in SEQUENTIAL_EXPERIMENTS}
    responses = _respond(
        nets, settings, x_range, pack_index, seed, ("contact_swaps", point_id), failures
    )
    return _pack_result(pack_index, nets, responses, records)


def swap_isotropic_pack(
    network: ContactNetwork,
    pack_index: int,
    settings: ResponseSettings,
    x_range,
    seed: int,
    point_id: str,
    swap: SwapSettings,
    target: np.ndarray,
) -> SwapPack:
    """One task: floor cut + hard ceiling, the swap toward ``target`` (density per radian on
    [0, pi/2], shape (bins,)), and the responses of both variants."""
    prepared = ISOTROPIC_PREPARE["ceiling"](network)
    seed_seq = derive_seed_sequence(seed, "contact_swaps", point_id, int(pack_index), "peaked")
    peaked, rec = _swap(prepared, target, seed_seq, swap.swap_kwargs(swap.neighbour_factor))
    nets = {"isotropic_ceiling_original": prepared, "isotropic_peaked": peaked}
    failures = {} if peaked is not None else {"isotropic_peaked": rec}
    records = {
        "isotropic_peaked": {"failed": rec}
        if peaked is None
        else _record_json(rec, prepared, peaked)
    }
    responses = _respond(
        nets, settings, x_range, pack_index, seed, ("contact_swaps", point_id, "ceiling"), failures
    )
    return _pack_result(pack_index, nets, responses, records)


# ------------------------------------------------------------------------------ ensembles
@dataclasses.dataclass(frozen=True)
class SwapRun:
    """The packs of one family's swap experiments (:func:`sequential_swaps`,
    :func:`isotropic_swaps`).

    Attributes
    ----------
    point_id : str
        The sweep point the packs come from.
    experiments : tuple of str
        :data:`SEQUENTIAL_EXPERIMENTS` or :data:`ISOTROPIC_EXPERIMENTS`.
    packs : tuple of SwapPack
    target : ndarray or None
        The isotropic swaps' target density (per radian on [0, pi/2]); None for sequential.
    """

    point_id: str
    experiments: tuple
    packs: tuple
    target: np.ndarray | None = None

    def realisations(self, name: str) -> list[PackResponses]:
        """The per-pack responses of one experiment, in pack order."""
        return [p.responses[name] for p in self.packs]

    def failures(self, name: str) -> tuple[int, int, list[str]]:
        """(realisations attempted, failed, sorted failure reasons) of one experiment."""
        per_pack = self.realisations(name)
        n_att = sum(len(p.status) for p in per_pack)
        n_bad = sum(int((~p.ok).sum()) for p in per_pack)
        reasons = sorted(
            {p.reason[i] for p in per_pack for i in range(len(p.status)) if p.status[i] != "ok"}
        )
        return n_att, n_bad, reasons

    def mean_coordination(self, name: str) -> float | None:
        """Mean Z over the packs whose variant exists (None if none does)."""
        z = [p.coordination[name] for p in self.packs if p.coordination[name] is not None]
        return float(np.mean(z)) if z else None

    def angles(self) -> dict[str, Any]:
        """Per experiment <theta> (degrees) +- sem over packs, mean Z and the packs counted."""
        out = {}
        for name in self.experiments:
            v = np.array([p.mean_angle_deg[name] for p in self.packs
                          if p.mean_angle_deg[name] is not None], dtype=float)  # fmt: skip
            z = np.array([p.coordination[name] for p in self.packs
                          if p.coordination[name] is not None], dtype=float)  # fmt: skip
            out[name] = {
                "theta_mean_deg": float(v.mean()) if v.size else None,
                "theta_sem_deg": float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None,
                "coordination": float(z.mean()) if z.size else None,
                "n_packs": int(v.size),
            }
        return out

    def pack_records(self) -> list[dict[str, Any]]:
        """Per pack its swap-stage records (JSON-ready)."""
        return [{"pack_index": p.pack_index, "swaps": p.records} for p in self.packs]


def sequential_swaps(
    networks: Sequence[ContactNetwork],
    pack_indices: Sequence[int],
    settings: ResponseSettings,
    swap: SwapSettings,
    *,
    seed: int,
    point_id: str,
    mapper: Mapper | None = None,
) -> SwapRun:
    """The five sequential experiments on ``networks`` (one :func:`swap_sequential_pack` each).

    ``pack_indices``: each pack's index in its ensemble (the seeds' identity). ``mapper(func,
    arguments)`` returns ``[func(*a) for a in arguments]`` in order, possibly in parallel
    (default: serial).
    """
    x_range = common_x_range(list(networks), settings.bin_width)
    args = [(net, int(p), settings, x_range, int(seed), point_id, swap)
            for net, p in zip(networks, pack_indices, strict=True)]  # fmt: skip
    packs = (mapper or serial_map)(swap_sequential_pack, args)
    return SwapRun(point_id, SEQUENTIAL_EXPERIMENTS, tuple(packs))


def isotropic_swaps(
    networks: Sequence[ContactNetwork],
    pack_indices: Sequence[int],
    target_networks: Sequence[ContactNetwork],
    settings: ResponseSettings,
    swap: SwapSettings,
    *,
    seed: int,
    point_id: str,
    mapper: Mapper | None = None,
) -> SwapRun:
    """The two isotropic experiments; the target is the folded P(theta) pooled over every pack of
    ``target_networks`` (a sequential ensemble). Other arguments as :func:`sequential_swaps`."""
    from isostatic.packs.contact_swaps import folded_density

    target = folded_density(list(target_networks), swap.bins).density
    x_range = common_x_range(list(networks), settings.bin_width)
    args = [(net, int(p), settings, x_range, int(seed), point_id, swap, target)
            for net, p in zip(networks, pack_indices, strict=True)]  # fmt: skip
    packs = (mapper or serial_map)(swap_isotropic_pack, args)
    return SwapRun(point_id, ISOTROPIC_EXPERIMENTS, tuple(packs), target)


# ------------------------------------------------------------------------------ summary
def _pack_groups(pack_index: np.ndarray | None, r: int) -> tuple[np.ndarray, np.ndarray, str]:
    """(row order with each pack contiguous, CSR offsets, unit) of R realisations.

    Without a pack index, or with a single pack, each realisation is its own unit.
    """
    if pack_index is None or np.unique(np.asarray(pack_index)).size < 2:
        return np.arange(r, dtype=np.int64), np.arange(r + 1, dtype=np.int64), "realisations"
    packs = np.asarray(pack_index, dtype=np.int64).reshape(-1)
    order = np.argsort(packs, kind="stable").astype(np.int64)
    _, counts = np.unique(packs[order], return_counts=True)
    return order, np.concatenate([[0], np.cumsum(counts)]).astype(np.int64), "packs"


def _pack_light_cone(profiles, x, depth, pack_index, rng) -> tuple[LightCone, str]:
    """:func:`light_cone_angle` of the mean profile with its bootstrap over packs.

    The library's estimator is called without its own bootstrap inside
    :func:`isostatic.resampling.bootstrap`; the bin resolution is added in quadrature as the
    library does. Returns the cone (bootstrap fields holding the pack bootstrap) and the unit.
    """
    base = light_cone_angle(profiles, x, depth, n_bootstrap=0)
    order, offsets, unit = _pack_groups(pack_index, profiles.shape[0])
    grouped = profiles[order]

    def phi_and_two(units: np.ndarray) -> np.ndarray:
        sample = grouped[rows_of_units(offsets, units)]
        if not np.any(sample):
            return np.array([math.nan, 0.0])  # an all-zero resample has no cone to measure
        cone = light_cone_angle(sample, x, depth, n_bootstrap=0)
        return np.array([cone.phi, float(cone.status == "two_peaks")])

    est = bootstrap(phi_and_two, offsets.size - 1, unit=unit, n_resamples=CONE_RESAMPLES, rng=rng)
    phis = est.samples[:, 0]
    finite = phis[np.isfinite(phis)]
    boot_std = float(np.std(finite, ddof=1)) if finite.size > 1 else 0.0
    cone = dataclasses.replace(
        base,
        phi_error=float(np.hypot(boot_std, base.resolution)),
        bootstrap_std=boot_std,
        single_peak_fraction=float(np.mean(est.samples[:, 1] != 1.0)),
        n_bootstrap=CONE_RESAMPLES,
    )
    return cone, unit


def two_peak_significance(
    profiles: np.ndarray,
    x: np.ndarray,
    x_cone: float,
    rng: np.random.Generator,
    n_bootstrap: int = CONTRAST_RESAMPLES,
    pack_index: np.ndarray | None = None,
) -> tuple[float, float]:
    """(contrast, significance) of cones at ``+-x_cone`` against the centre (module docstring).

    Parameters
    ----------
    profiles : ndarray, shape (R, nbins)
        G_y per realisation (per unit force per mean diameter).
    x : ndarray, shape (nbins,)
        Bin centres (mean diameters from the forcing point).
    x_cone : float
        Where the cones are looked for (mean diameters).
    rng : numpy.random.Generator
    n_bootstrap : int
        Resamples of :func:`isostatic.resampling.bootstrap`.
    pack_index : ndarray of int, shape (R,), optional
        Pack of each realisation: packs are resampled (with none, or one pack, realisations).

    Returns
    -------
    contrast : float
        In units of G; NaN significance with fewer than 2 units.
    significance : float
    """
    g_rows = -np.asarray(profiles, dtype=float)
    order, offsets, unit = _pack_groups(pack_index, g_rows.shape[0])
    grouped = g_rows[order]

    def contrast(units: np.ndarray) -> float:
        g = grouped[rows_of_units(offsets, units)].mean(axis=0)
        return float(0.5 * (np.interp(-x_cone, x, g) + np.interp(x_cone, x, g))
                     - np.interp(0.0, x, g))  # fmt: skip

    c = contrast(np.arange(offsets.size - 1))
    try:
        est = bootstrap(contrast, offsets.size - 1, unit=unit, n_resamples=n_bootstrap, rng=rng)
    except InsufficientDataError:
        return c, math.nan
    err = float(est.error)
    return c, (c / err if err > 0 else math.nan)


def swap_noise_function(
    profiles: np.ndarray, rng: np.random.Generator, n_splits: int
) -> tuple[NoiseFunction | None, NoiseSlope | None, float]:
    """(noise function, its slope, c at the largest N_R) of G_y profiles, shape (R, nbins).

    c is computed for N_R = 1, 2, 4, ... <= R / 2; the slope is
    :func:`~isostatic.observables.noise.noise_slope` over N_R >= :data:`NOISE_FIT_MIN` (NaN with
    fewer than 3 such N_R). (None, None, NaN) when R < 4.
    """
    r = profiles.shape[0]
    sizes = [2**k for k in range(20) if 2**k <= r // 2]
    if len(sizes) < 2:
        return None, None, math.nan
    nf = noise_function(profiles, sizes, n_splits=n_splits, seed=rng)
    return nf, noise_slope(nf, min_size=NOISE_FIT_MIN), float(nf.mean[-1])


def _summarise_store(arrays, attrs, x_cone, seed, n_splits):
    """(summary row, light cone or None, noise function or None) of one experiment's responses."""
    name = str(attrs["experiment"])
    profiles = np.asarray(arrays["profiles"])[:, :, 1]
    x = np.asarray(arrays["bin_centres"], dtype=float)
    depth = float(attrs["depth"])
    r = profiles.shape[0]
    pack_index = arrays.get("pack_index")
    row: dict[str, Any] = {
        "experiment": name,
        "n_realisations": int(r),
        "n_failed": int(attrs["n_failed"]),
    }
    if r < 2:
        return {**row, "phi_deg": math.nan, "noise_slope": math.nan}, None, None
    cone, unit = _pack_light_cone(profiles, x, depth, pack_index,
                                  derive_rng(seed, "contact_swaps_cone", name))  # fmt: skip
    median = np.median(profiles, axis=0)
    # Where most realisations carry nothing in a bin the median is 0 there; a median that is 0
    # in every bin has no cone to measure (light_cone_angle refuses it).
    med = (
        light_cone_angle(median[None, :], x, depth, n_bootstrap=0) if np.any(median != 0) else None
    )
    nf, fit, c_last = swap_noise_function(
        profiles, derive_rng(seed, "contact_swaps_noise", name), n_splits
    )
    contrast, sig = two_peak_significance(profiles, x, x_cone,
                                          derive_rng(seed, "contact_swaps_contrast", name),
                                          pack_index=pack_index)  # fmt: skip
    nan = math.nan
    return (
        {
            **row,
            "phi_deg": cone.phi,
            "phi_err_deg": cone.phi_error,
            "phi_error_unit": unit,
            "cone_status": cone.status,
            "single_peak_fraction": cone.single_peak_fraction,
            "phi_median_deg": med.phi if med is not None else nan,
            "median_status": med.status if med is not None else "zero_everywhere",
            "noise_slope": fit.slope if fit is not None else nan,
            "noise_slope_err": fit.slope_error if fit is not None else nan,
            "noise_slope_chi2_dof": fit.chi2_dof if fit is not None else nan,
            "noise_c_at_max_n": c_last,
            "noise_max_n": int(2 ** int(math.log2(r // 2))) if r >= 2 else 0,
            "two_peak_contrast": contrast,
            "two_peak_significance": sig,
            "two_peak_error_unit": unit,
            "depth": depth,
            "mean_coordination": attrs.get("mean_coordination"),
            # Why a response stops averaging: swapped networks are ill-conditioned, forces are
            # heavy-tailed.
            "median_condition_estimate": float(np.median(arrays["condition_estimate"])),
            "median_max_abs_force": float(np.median(arrays["max_abs_force"])),
            "p90_max_abs_force": float(np.percentile(arrays["max_abs_force"], 90)),
        },
        cone,
        nf,
    )


def experiment_summary(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], x_cone: float, seed: int, n_splits: int
) -> dict[str, Any]:
    """Light cones (mean and median profile), noise slope and two-peak significance of one
    experiment's responses (module docstring).

    Parameters
    ----------
    arrays : mapping
        A response record: ``profiles`` (R, nbins, 2), ``bin_centres`` (nbins,),
        ``condition_estimate`` and ``max_abs_force`` (R,), optionally ``pack_index`` (R,) (the
        bootstrap unit: packs).
    attrs : mapping
        ``experiment`` (name), ``depth``, ``n_failed``, optionally ``mean_coordination``.
    x_cone : float
        Where the two-peak contrast looks for the cones (mean diameters).
    seed : int
        Config seed (bootstraps and noise splits, with the experiment's name).
    n_splits : int
        Random splits of the noise function.
    """
    return _summarise_store(arrays, attrs, x_cone, seed, n_splits)[0]


def reference_cone_x(arrays: Mapping[str, Any] | None, depth: float) -> tuple[float, float]:
    """(phi_ref, x_c): the reference packs' light-cone angle (45 degrees when they are not
    two-peaked or have fewer than 2 realisations) and ``depth tan(phi_ref)``."""
    phi_ref = 45.0
    if arrays is not None and arrays["profiles"].shape[0] >= 2:
        c = light_cone_angle(
            arrays["profiles"][:, :, 1], arrays["bin_centres"], depth, n_bootstrap=0
        )
        if c.status == "two_peaks":
            phi_ref = c.phi
    return phi_ref, depth * math.tan(math.radians(phi_ref))


def stage_summaries(swaps: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Mean over packs of each swap stage's acceptances, distances and final rate.

    ``swaps``: the swap records by family (``{"sequential_swaps": payload, ...}``, each payload
    with ``packs``: ``[{"pack_index", "swaps": {stage: record}}]``).
    """
    out = []
    for data in swaps.values():
        stages = sorted({s for p in data["packs"] for s in p["swaps"]})
        for stage in stages:
            recs = [p["swaps"][stage] for p in data["packs"] if "attempts" in p["swaps"][stage]]
            failed = sum(1 for p in data["packs"] if "failed" in p["swaps"][stage])

            def mean(key, recs=recs):
                v = np.array([r[key] for r in recs], dtype=float)
                return float(v.mean()) if v.size else math.nan

            keys = ("attempts", "acceptances", "initial_distance", "final_distance",
                    "final_acceptance_rate", "fallback_checks", "seconds",
                    "mean_angle_before_deg", "mean_angle_after_deg")  # fmt: skip
            out.append(
                {
                    "stage": stage,
                    "n_packs": len(recs),
                    "failed_packs": failed,
                    **{key: mean(key) for key in keys},
                    "stop_reasons": sorted({r["stop_reason"] for r in recs}),
                }
            )
    return out


#: The ``columns`` legend of summary.json.
SUMMARY_COLUMNS = {
    "experiment": "experiment name (isostatic.experiments.contact_swaps)",
    "theta_mean_deg": "<theta>: mean folded contact angle, degrees (+- theta_sem_deg over packs)",
    "phi_deg": "light-cone angle of the mean profile, degrees (+- phi_err_deg: bootstrap over "
    "phi_error_unit, bin resolution in quadrature)",
    "phi_median_deg": "light-cone angle of the median profile, degrees",
    "noise_slope": "slope of log c(N_R) against log N_R over N_R >= 4 (isostatic.observables."
    "noise.noise_slope, weighted; +- noise_slope_err) (-0.5: averages; 0: does not)",
    "noise_c_at_max_n": "c at the largest N_R (noise_max_n)",
    "two_peak_significance": "cone contrast at +-depth tan(reference_phi) over its bootstrap "
    "error (resampling two_peak_error_unit)",
}


@dataclasses.dataclass(frozen=True)
class SwapSummary:
    """The summary of every contact-swap experiment (:func:`summarise_swaps`).

    Attributes
    ----------
    reference_phi_deg, cone_x : float
        :func:`reference_cone_x`.
    rows : list of dict
        One :func:`experiment_summary` row per experiment with <theta>, Z and packs added.
    stage_rows : list of dict
        :func:`stage_summaries`.
    panels : dict str -> dict or None
        Per experiment the light-cone figure's panel: ``x``, ``mean`` and ``sem`` of G_y (sem
        over realisations, for the band only), ``depth``, ``cone`` (LightCone); None with fewer
        than 2 realisations.
    noise : list of (str, NoiseFunction)
        The noise functions of the experiments that have one.
    """

    reference_phi_deg: float
    cone_x: float
    rows: list
    stage_rows: list
    panels: dict
    noise: list

    def to_json(self) -> dict[str, Any]:
        """The summary.json payload."""
        return {
            "columns": dict(SUMMARY_COLUMNS),
            "reference_phi_deg": self.reference_phi_deg,
            "cone_x": self.cone_x,
            "rows": self.rows,
            "swap_stages": self.stage_rows,
        }


def summarise_swaps(
    stores: Mapping[str, tuple[Mapping[str, Any], Mapping[str, Any]]],
    swaps: Mapping[str, Any],
    *,
    seed: int,
    n_splits: int,
) -> SwapSummary:
    """Summary rows, stage means and figure panels of the contact-swap experiments.

    Parameters
    ----------
    stores : mapping str -> (arrays, attrs)
        Each experiment's response record (as :func:`experiment_summary` takes), by name.
    swaps : mapping str -> dict
        The swap records by family (``sequential_swaps``, ``isotropic_swaps``), each with
        ``experiments`` (:meth:`SwapRun.angles`) and ``packs`` (:meth:`SwapRun.pack_records`).
    seed, n_splits
        As :func:`experiment_summary`.
    """
    ref = stores.get("sequential_original")
    depth = float(next(iter(stores.values()))[1]["depth"])
    phi_ref, x_cone = reference_cone_x(ref[0] if ref is not None else None, depth)
    angles: dict[str, Any] = {}
    for data in swaps.values():
        angles.update(data["experiments"])
    rows, panels, noise = [], {}, []
    for name, (arrays, attrs) in stores.items():
        row, cone, nf = _summarise_store(arrays, attrs, x_cone, int(seed), int(n_splits))
        a = angles.get(name, {})
        for key in ("theta_mean_deg", "theta_sem_deg", "coordination", "n_packs"):
            row[key] = a.get(key)
        rows.append(row)
        p = np.asarray(arrays["profiles"])[:, :, 1]
        panels[name] = None
        if cone is not None:
            panels[name] = {"x": np.asarray(arrays["bin_centres"]), "mean": p.mean(axis=0),
                            "sem": p.std(axis=0, ddof=1) / math.sqrt(p.shape[0]),
                            "depth": float(attrs["depth"]), "cone": cone}  # fmt: skip
        if nf is not None:
            noise.append((name, nf))
    return SwapSummary(phi_ref, x_cone, rows, stage_summaries(swaps), panels, noise)


# ------------------------------------------------------------------------------ angle figures
def kagome_mean_angle(networks: Sequence[ContactNetwork]) -> tuple[float, float]:
    """Mean folded angle (degrees) of the contacts within :data:`KAGOME_WINDOW_DEG`, with its
    standard error over packs (NaN with fewer than 2 packs)."""
    lo, hi = (math.radians(v) for v in KAGOME_WINDOW_DEG)
    means = []
    for net in networks:
        keep = ~net.fixed[net.contacts].any(axis=1)
        theta = contact_angles(net)[keep]
        theta = theta[(theta > lo) & (theta < hi)]
        if theta.size:
            means.append(math.degrees(float(theta.mean())))
    m = np.asarray(means)
    if not m.size:
        return math.nan, math.nan
    return float(m.mean()), (float(m.std(ddof=1) / math.sqrt(m.size)) if m.size > 1 else math.nan)


@dataclasses.dataclass(frozen=True)
class AngleFigures:
    """What the contact-angle figures show (:func:`angle_figures`).

    Attributes
    ----------
    p_theta : list of (str, AngleDistribution)
        Fig. PeakedPofTheta: labelled P(theta) of the sequential and isotropic packs.
    size_resolved : SizeResolvedAngles or None
        Fig. VeryBidisperseAngles (None: no large-alpha bidisperse point).
    bidisperse_title : str
    kagome : list of dict
        Fig. KagomeAngles: per lattice ``label``, ``angles``, ``mean_angle`` and, with at least 2
        realisations, ``x``, ``mean``, ``sem``, ``depth``, ``cone`` (else ``x`` None).
    record : dict
        The JSON record (angle_figures.json).
    """

    p_theta: list
    size_resolved: Any
    bidisperse_title: str
    kagome: list
    record: dict


def _kagome_entry(label, kind, networks, arrays, attrs, cone) -> tuple[dict, dict]:
    mean, sem = kagome_mean_angle(networks)
    entry: dict[str, Any] = {"label": label, "angles": angle_distribution(networks, 90),
                             "mean_angle": mean}  # fmt: skip
    p = np.asarray(arrays["profiles"])[:, :, 1]
    entry["x"] = None
    if p.shape[0] >= 2:
        entry.update(x=arrays["bin_centres"], mean=p.mean(axis=0),
                     sem=p.std(axis=0, ddof=1) / math.sqrt(p.shape[0]),
                     depth=float(attrs["depth"]), cone=cone)  # fmt: skip
    record = {
        "theta_window_mean_deg": mean,
        "theta_window_sem_deg": sem,
        "phi_deg": None if cone is None else cone.phi,
        "phi_err_deg": None if cone is None else cone.phi_error,
        "cone_status": None if cone is None else cone.status,
        "n_realisations": int(p.shape[0]),
    }
    return entry, record


def angle_figures(
    ensembles: Mapping[str, Sequence[ContactNetwork]],
    kagome: Sequence[tuple] = (),
    *,
    sources: Mapping[str, str] | None = None,
) -> AngleFigures:
    """Contact-angle distributions of Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles.

    Parameters
    ----------
    ensembles : mapping str -> list of ContactNetwork
        Keys ``sequential``, ``isotropic`` (P(theta) and <theta>), ``bidisperse_large`` (the
        size-resolved P(theta)); each optional.
    kagome : sequence of (label, kind, networks, arrays, attrs, cone)
        Per kagome lattice its packs, its response record (``profiles``, ``bin_centres``;
        ``depth``) and its light-cone fit (a LightCone or None), as the angle table fits it.
    sources : mapping str -> str, optional
        Where each ensemble came from (recorded as ``store``).
    """
    sources = dict(sources or {})
    record: dict[str, Any] = {}
    curves = []
    for key, label in (("sequential", "sequential"), ("isotropic", "isotropic (periodic)")):
        nets = ensembles.get(key)
        if nets is None:
            continue
        dist, mean = angle_distribution(nets, 90), mean_contact_angle(nets)
        curves.append((f"{label}: {len(nets)} packs, <theta> = {mean.mean:.1f} deg", dist))
        record[key] = {"store": sources.get(key), "n_packs": len(nets), "theta_mean_deg": mean.mean,
                       "theta_sem_deg": mean.sem, "density": dist.density.tolist()}  # fmt: skip
    sr, title = None, ""
    nets = ensembles.get("bidisperse_large")
    if nets is not None:
        sr = size_resolved_angle_distribution(nets, 90)
        alpha = nets[0].info.get("parameters", {}).get("alpha", "?")
        title = f"Bidisperse alpha = {alpha} sequential packs ({len(nets)} packs)"
        record["bidisperse_large"] = {
            "store": sources.get("bidisperse_large"),
            "n_packs": len(nets),
            "fraction_large": sr.fraction_large,
        }
    entries = []
    for label, kind, k_nets, arrays, attrs, cone in kagome:
        entry, record[kind] = _kagome_entry(label, kind, k_nets, arrays, attrs, cone)
        entries.append(entry)
    record["kagome_window_deg"] = list(KAGOME_WINDOW_DEG)
    return AngleFigures(curves, sr, title, entries, record)
