"""Contact-swap experiments (paper Sec. VI, Fig. FixContactAngles; issue 15) and the contact-angle
figures (Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles).

Experiments (one response store each under ``results/contact_swaps/responses/``)
--------------------------------------------------------------------------------
From the first ``contact_swaps.packs`` packs of one sequential point (default: bidisperse alpha
1.4, N = 512):

* ``sequential_original``: the packs as built (the reference);
* ``sequential_flat``: swapped toward the flat P(theta) (or ``contact_swaps.target``);
* ``sequential_restored``: the flattened packs swapped back toward each pack's own original
  P(theta);
* ``hyperstatic_original``: contacts added between all pairs closer than ``hyperstatic_factor
  (r_i + r_j)`` (:func:`~isostatic.packs.hyperstatic.nearest_neighbour_contacts`);
* ``hyperstatic_peaked``: those hyperstatic packs swapped toward each pack's original (peaked)
  P(theta), with candidate pairs within ``hyperstatic_neighbour_factor (r_i + r_j)``.

From the first ``packs`` packs of one isotropic point (default: the largest N):

* ``isotropic_ceiling_original``: floor cut at y = 0 plus hard ceiling (the boundary beads fixed;
  :data:`~isostatic.floors.preparations.ISOTROPIC_PREPARE` ``"ceiling"``), the only isotropic
  variant whose M has full row rank (a floor cut alone leaves null modes);
* ``isotropic_peaked``: those networks swapped toward the pooled P(theta) of the whole
  sequential ensemble.

Every variant of a pack is forced at the same beads (one forcing identity per family), with the
family's forcing rule (:class:`~isostatic.forcing.ResponseSettings`), ``forcings_per_pack``
realisations per pack. One task per pack runs its swaps and all its responses.

Outputs
-------
``results/contact_swaps/{sequential,isotropic}_swaps.json``: per pack and swap stage the run's
summary, acceptance curve (blocks of 100 attempts), distance trace, the original, target and final
folded densities (45 bins on [0, pi/2], per radian); per experiment <theta> (degrees) and Z.
``results/contact_swaps/summary.json``: one row per experiment with ``experiment``,
``theta_mean_deg`` (+- sem over packs), ``phi_deg`` (light cone of the mean profile, +- error),
``phi_median_deg`` (of the median profile), ``noise_slope`` (d log c / d log N_R fitted over N_R =
4, 8, ... <= R / 2; -1/2 for a response that averages, 0 when it does not) and ``noise_c_at_max_n``,
``two_peak_significance`` (below) and context.

Two-peak significance
---------------------
The cones are looked for where the reference packs have them: ``x_c = depth tan(phi_ref)``, with
``phi_ref`` the light-cone angle of ``sequential_original`` (45 degrees if that is not two-peaked).
With ``g`` the mean ``-G_y`` profile (linear interpolation between bin centres), the contrast is
``C = (g(-x_c) + g(x_c)) / 2 - g(0)``: positive for cones, negative for a central peak. Its error
is the standard deviation of C over 500 bootstrap resamples of the realisations, and the
significance is ``C / error``. Fixing x_c from the reference (rather than taking the side maxima
of each profile) keeps a noisy flat profile from scoring positive.

Why one long module: the four swap experiments share their pack preparation, response measurement
and summary rows; each job body is short.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.network import ContactNetwork
from isostatic.observables.angles import contact_angles
from isostatic.observables.realisations import PackResponses, common_x_range, pack_responses
from isostatic.seeding import derive_rng, derive_seed_sequence
from isostatic.workflow.config import (
    SweepPoint,
    default_sequential_point,
    point_by_id,
    sweep_points,
    validate_config,
)
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger

__all__ = [
    "ISOTROPIC_EXPERIMENTS",
    "SEQUENTIAL_EXPERIMENTS",
    "SwapSettings",
    "angle_figures_job",
    "choose_points",
    "experiment_summary",
    "run_isotropic_swaps",
    "run_sequential_swaps",
    "store_path",
    "summary_job",
    "swap_response_settings",
]

SEQUENTIAL_EXPERIMENTS = (
    "sequential_original",
    "sequential_flat",
    "sequential_restored",
    "hyperstatic_original",
    "hyperstatic_peaked",
)
ISOTROPIC_EXPERIMENTS = ("isotropic_ceiling_original", "isotropic_peaked")

#: Bins of the folded densities on [0, pi/2] (2 degrees).
CURVE_BLOCK = 100


@dataclasses.dataclass(frozen=True)
class SwapSettings:
    """The ``contact_swaps`` config section (see the schema for each key)."""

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
        c = validate_config(config)["contact_swaps"]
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
        return dict(
            neighbours=neighbours,
            stop_rate=self.stop_rate,
            window=self.window,
            max_attempts=self.max_attempts,
        )


# ------------------------------------------------------------------------------ points
def choose_points(config: Mapping[str, Any]) -> tuple[SweepPoint | None, SweepPoint | None]:
    """(sequential point, isotropic point) of the experiments, None where the sweep has none.

    ``contact_swaps.sequential_point`` / ``isotropic_point`` name them; null: the sequential
    bidisperse point with alpha 1.4 (else the first sequential point) and the isotropic point with
    the most beads (the first such in config order).
    """
    config = validate_config(config)
    c = config["contact_swaps"]
    points = sweep_points(config)
    seq = [p for p in points if p.family == "sequential"]
    iso = [p for p in points if p.family == "isotropic"]
    if c["sequential_point"] is not None:
        s = point_by_id(config, c["sequential_point"])
    else:
        s = default_sequential_point(seq)
    if c["isotropic_point"] is not None:
        i = point_by_id(config, c["isotropic_point"])
    else:
        i = max(iso, key=lambda p: p.parameters["n_beads"]) if iso else None
    for point, family in ((s, "sequential"), (i, "isotropic")):
        if point is not None and point.family != family:
            raise ValueError(f"contact_swaps.{family}_point = {point.id!r}: not a {family} point")
    return s, i


def store_path(experiment: str) -> str:
    """Workflow path of an experiment's response store."""
    return f"results/contact_swaps/responses/{experiment}.zarr"


# ------------------------------------------------------------------------------ per pack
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
    out = {}
    for name, net in networks.items():
        if net is None:
            out[name] = pack_responses(
                reference,
                np.zeros(1, np.int64),
                settings,
                x_range,
                pack_index,
                pack_status=failures[name],
            )
        elif beads.size == 0:
            out[name] = pack_responses(
                net,
                np.zeros(1, np.int64),
                settings,
                x_range,
                pack_index,
                pack_status="no_candidate",
            )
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


def _sequential_task(
    network: ContactNetwork,
    pack_index: int,
    settings: ResponseSettings,
    x_range,
    seed: int,
    point_id: str,
    swap: SwapSettings,
) -> dict[str, Any]:
    """One task: the three swap stages and the responses of the five variants of one pack."""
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
    return {
        "pack_index": int(pack_index),
        "responses": responses,
        "records": records,
        "mean_angle_deg": {n: (_mean_angle(v) if v is not None else None) for n, v in nets.items()},
        "coordination": {
            n: (2.0 * v.n_contacts / v.n_beads if v is not None else None) for n, v in nets.items()
        },
    }


def _isotropic_task(
    network: ContactNetwork,
    pack_index: int,
    settings: ResponseSettings,
    x_range,
    seed: int,
    point_id: str,
    swap: SwapSettings,
    target: np.ndarray,
) -> dict[str, Any]:
    """One task: floor cut + hard ceiling, the swap toward the sequential P(theta), responses."""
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
    return {
        "pack_index": int(pack_index),
        "responses": responses,
        "records": records,
        "mean_angle_deg": {n: (_mean_angle(v) if v is not None else None) for n, v in nets.items()},
        "coordination": {
            n: (2.0 * v.n_contacts / v.n_beads if v is not None else None) for n, v in nets.items()
        },
    }


# ------------------------------------------------------------------------------ jobs
def _map(func, arguments, threads, scheduler, logger, label):
    from isostatic.workflow.tasks import map_tasks

    return map_tasks(
        func, arguments, threads=threads, scheduler=scheduler, logger=logger, label=label
    )


def _load(path, packs: int) -> tuple[list[ContactNetwork], np.ndarray]:
    from isostatic.workflow.stores import read_ensemble, read_scalars

    networks = read_ensemble(path)
    scalars = read_scalars(path)
    idx = np.asarray(scalars.get("pack_index", np.arange(len(networks))), dtype=np.int64)
    return networks[:packs], idx[:packs]


def _write(
    results: Sequence[dict[str, Any]],
    experiments: Sequence[str],
    out_paths,
    point,
    seed: int,
    max_failure_rate: float,
    settings: ResponseSettings,
    logger,
) -> None:
    from isostatic.workflow.jobs.respond import ResponseFailureError, write_responses

    max_rate = float(max_failure_rate)
    for name in experiments:
        per_pack = [r["responses"][name] for r in results]
        n_att = sum(len(p.status) for p in per_pack)
        n_bad = sum(int((~p.ok).sum()) for p in per_pack)
        rate = n_bad / n_att if n_att else 1.0
        logger.info("%s: %d realisations, %d failed", name, n_att - n_bad, n_bad)
        if rate > max_rate:
            reasons = sorted(
                {p.reason[i] for p in per_pack for i in range(len(p.status)) if p.status[i] != "ok"}
            )
            raise ResponseFailureError(
                f"contact_swaps [{name}]: {n_bad} of {n_att} realisations failed (rate "
                f"{rate:.3f} > ensemble.max_failure_rate {max_rate}); reasons: {reasons[:3]}"
            )
        z = [r["coordination"][name] for r in results if r["coordination"][name] is not None]
        attrs = {
            "family": point.family,
            "experiment": name,
            "point_id": f"contact_swaps/{name}",
            "source_point": point.id,
            "parameters": dict(point.parameters),
            "config_seed": int(seed),
            "depth": settings.depth,
            "requested_bin_width": settings.bin_width,
            "strip_height": settings.strip_height,
            "forcings_per_pack": settings.forcings,
            "forcing_rule": settings.describe(),
            "max_failure_rate": max_rate,
            "skipped": "",
            "mean_coordination": float(np.mean(z)) if z else None,
        }
        write_responses(out_paths[name], per_pack, attrs)


def _angles_json(results, experiments) -> dict[str, Any]:
    out = {}
    for name in experiments:
        v = np.array(
            [r["mean_angle_deg"][name] for r in results if r["mean_angle_deg"][name] is not None],
            dtype=float,
        )
        z = np.array(
            [r["coordination"][name] for r in results if r["coordination"][name] is not None],
            dtype=float,
        )
        out[name] = {
            "theta_mean_deg": float(v.mean()) if v.size else None,
            "theta_sem_deg": float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else None,
            "coordination": float(z.mean()) if z.size else None,
            "n_packs": int(v.size),
        }
    return out


def swap_response_settings(config: Mapping[str, Any], family: str) -> ResponseSettings:
    """The response settings of a swap experiment: the family's, with ``forcings_per_pack`` from
    ``contact_swaps`` (what the rules pass as ``params.settings``)."""
    config = validate_config(config)
    return dataclasses.replace(
        ResponseSettings.from_config(config, family),
        forcings=int(config["contact_swaps"]["forcings_per_pack"]),
    )


def run_sequential_swaps(
    point: SweepPoint,
    swap: SwapSettings,
    settings: ResponseSettings,
    ensemble_path,
    out_paths: Mapping[str, Any],
    json_path,
    *,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path=None,
    scheduler: str | None = None,
) -> Path:
    """Body of the rule ``contact_swaps_sequential``: experiments 1, 3 and 4 (module docstring).

    Every value that shapes the result arrives as an argument (the rule's ``params``: the sweep
    point, :class:`SwapSettings`, the response settings of :func:`swap_response_settings`, the
    config seed and ``ensemble.max_failure_rate``), so an edit of any of them re-runs the job.
    ``out_paths`` maps each name of :data:`SEQUENTIAL_EXPERIMENTS` to its response store path.
    """
    if point.family != "sequential":
        raise ValueError(f"contact_swaps_sequential: {point.id!r} is not a sequential point")
    with job_logger(log_path) as logger:
        networks, idx = _load(ensemble_path, swap.packs)
        x_range = common_x_range(networks, settings.bin_width)
        logger.info("contact swaps on %d packs of %s; %s", len(networks), point.id, swap)
        args = [
            (net, int(p), settings, x_range, int(seed), point.id, swap)
            for net, p in zip(networks, idx, strict=True)
        ]
        results = _map(
            _sequential_task, args, threads, scheduler, logger, "contact_swaps sequential pack"
        )
        _write(
            results, SEQUENTIAL_EXPERIMENTS, out_paths, point, seed, max_failure_rate, settings,
            logger,
        )  # fmt: skip
        payload = {
            "point": point.id,
            "settings": dataclasses.asdict(swap),
            "experiments": _angles_json(results, SEQUENTIAL_EXPERIMENTS),
            "packs": [{"pack_index": r["pack_index"], "swaps": r["records"]} for r in results],
        }
        return write_json_atomic(json_path, payload, safe=True)


def run_isotropic_swaps(
    point: SweepPoint,
    target_point: SweepPoint,
    swap: SwapSettings,
    settings: ResponseSettings,
    ensemble_path,
    sequential_ensemble_path,
    out_paths: Mapping[str, Any],
    json_path,
    *,
    seed: int,
    max_failure_rate: float,
    threads: int = 1,
    log_path=None,
    scheduler: str | None = None,
) -> Path:
    """Body of the rule ``contact_swaps_isotropic``: experiment 2 (module docstring).

    The target is the folded P(theta) pooled over every pack of the sequential ensemble at
    ``sequential_ensemble_path`` (the point ``target_point``). Arguments as
    :func:`run_sequential_swaps`.
    """
    from isostatic.packs.contact_swaps import folded_density
    from isostatic.workflow.stores import read_ensemble

    if point.family != "isotropic" or target_point.family != "sequential":
        raise ValueError(
            f"contact_swaps_isotropic needs an isotropic and a sequential point; got {point.id!r} "
            f"and {target_point.id!r}"
        )
    with job_logger(log_path) as logger:
        target = folded_density(read_ensemble(sequential_ensemble_path), swap.bins).density
        networks, idx = _load(ensemble_path, swap.packs)
        x_range = common_x_range(networks, settings.bin_width)
        logger.info(
            "contact swaps on %d packs of %s toward %s", len(networks), point.id, target_point.id
        )
        args = [
            (net, int(p), settings, x_range, int(seed), point.id, swap, target)
            for net, p in zip(networks, idx, strict=True)
        ]
        results = _map(
            _isotropic_task, args, threads, scheduler, logger, "contact_swaps isotropic pack"
        )
        _write(
            results, ISOTROPIC_EXPERIMENTS, out_paths, point, seed, max_failure_rate, settings,
            logger,
        )  # fmt: skip
        payload = {
            "point": point.id,
            "target_point": target_point.id,
            "target": target.tolist(),
            "settings": dataclasses.asdict(swap),
            "experiments": _angles_json(results, ISOTROPIC_EXPERIMENTS),
            "packs": [{"pack_index": r["pack_index"], "swaps": r["records"]} for r in results],
        }
        return write_json_atomic(json_path, payload, safe=True)


# ------------------------------------------------------------------------------ summary
def _interp(x: np.ndarray, g: np.ndarray, at: float) -> float:
    return float(np.interp(at, x, g))


def two_peak_significance(
    profiles: np.ndarray,
    x: np.ndarray,
    x_cone: float,
    rng: np.random.Generator,
    n_bootstrap: int = 500,
) -> tuple[float, float]:
    """(contrast, significance) of cones at ``+-x_cone`` against the centre (module docstring).

    ``profiles`` (R, nbins) of G_y; the contrast is in units of G (per unit force per diameter).
    """
    g_rows = -np.asarray(profiles, dtype=float)
    r = g_rows.shape[0]

    def contrast(g):
        return 0.5 * (_interp(x, g, -x_cone) + _interp(x, g, x_cone)) - _interp(x, g, 0.0)

    c = contrast(g_rows.mean(axis=0))
    if r < 2:
        return c, math.nan
    boot = np.array(
        [contrast(g_rows[rng.integers(0, r, r)].mean(axis=0)) for _ in range(n_bootstrap)]
    )
    err = float(boot.std(ddof=1))
    return c, (c / err if err > 0 else math.nan)


#: Smallest N_R of the noise-function slope fit: below it c stays near 1 for every ensemble.
NOISE_FIT_MIN = 4


def noise_slope(profiles: np.ndarray, seed, n_splits: int) -> tuple[Any, float, float]:
    """(NoiseFunction or None, slope, c at the largest N_R) of G_y profiles (R, nbins).

    c is computed for N_R = 1, 2, 4, ... <= R / 2; the slope of log c against log N_R is fitted
    over N_R >= :data:`NOISE_FIT_MIN` (-1/2 for a response that averages, 0 when it does not).
    """
    from isostatic.observables.noise import noise_function

    r = profiles.shape[0]
    sizes = [2**k for k in range(20) if 2**k <= r // 2]
    if len(sizes) < 2:
        return None, math.nan, math.nan
    nf = noise_function(profiles, sizes, n_splits=n_splits, seed=seed)
    n = np.asarray(nf.n_realisations, dtype=float)
    ok = np.isfinite(nf.mean) & (nf.mean > 0) & (n >= NOISE_FIT_MIN)
    c_last = float(nf.mean[-1])
    if ok.sum() < 2:
        return nf, math.nan, c_last
    slope = np.polyfit(np.log(n[ok]), np.log(nf.mean[ok]), 1)[0]
    return nf, float(slope), c_last


def experiment_summary(
    arrays: Mapping[str, Any], attrs: Mapping[str, Any], x_cone: float, seed: int, n_splits: int
) -> dict[str, Any]:
    """Light cones (mean and median profile), noise slope and two-peak significance of a store."""
    from isostatic.observables.light_cone import light_cone_angle

    name = str(attrs["experiment"])
    profiles = np.asarray(arrays["profiles"])[:, :, 1]
    x = np.asarray(arrays["bin_centres"], dtype=float)
    depth = float(attrs["depth"])
    r = profiles.shape[0]
    row: dict[str, Any] = {
        "experiment": name,
        "n_realisations": int(r),
        "n_failed": int(attrs["n_failed"]),
    }
    if r < 2:
        return {**row, "phi_deg": math.nan, "noise_slope": math.nan}
    cone = light_cone_angle(profiles, x, depth, seed=derive_rng(seed, "contact_swaps_cone", name))
    median = np.median(profiles, axis=0)
    # Where most realisations carry nothing in a bin the median is 0 there; a median that is 0
    # in every bin has no cone to measure (light_cone_angle refuses it).
    med = (
        light_cone_angle(median[None, :], x, depth, n_bootstrap=0) if np.any(median != 0) else None
    )
    _, slope, c_last = noise_slope(
        profiles, derive_rng(seed, "contact_swaps_noise", name), n_splits
    )
    contrast, sig = two_peak_significance(
        profiles, x, x_cone, derive_rng(seed, "contact_swaps_contrast", name)
    )
    return {
        **row,
        "phi_deg": cone.phi,
        "phi_err_deg": cone.phi_error,
        "cone_status": cone.status,
        "single_peak_fraction": cone.single_peak_fraction,
        "phi_median_deg": med.phi if med is not None else math.nan,
        "median_status": med.status if med is not None else "zero_everywhere",
        "noise_slope": slope,
        "noise_c_at_max_n": c_last,
        "noise_max_n": int(2 ** int(math.log2(r // 2))) if r >= 2 else 0,
        "two_peak_contrast": contrast,
        "two_peak_significance": sig,
        "depth": depth,
        "mean_coordination": attrs.get("mean_coordination"),
        # Why a response stops averaging: swapped networks are ill-conditioned, forces heavy-tailed.
        "median_condition_estimate": float(np.median(arrays["condition_estimate"])),
        "median_max_abs_force": float(np.median(arrays["max_abs_force"])),
        "p90_max_abs_force": float(np.percentile(arrays["max_abs_force"], 90)),
    }


def summary_job(
    response_paths: Mapping[str, Any],
    swap_json_paths: Sequence[Any],
    summary_path,
    figure_paths: Mapping[str, Any],
    *,
    seed: int,
    n_splits: int,
    log_path=None,
) -> list[dict[str, Any]]:
    """Body of ``contact_swaps_summary``: summary.json and the swap figures.

    ``figure_paths`` keys: ``light_cones``, ``noise``, ``fix_contact_angles``, ``progress``.
    ``seed`` (the config seed: bootstrap and noise-function splits) and ``n_splits``
    (``response.isotropic_n_splits``) are the rule's params.
    """
    import json

    from isostatic.plotting.angles import plot_fix_contact_angles, plot_swap_progress
    from isostatic.plotting.response import plot_light_cone, plot_noise_function
    from isostatic.workflow.figures import save_figure
    from isostatic.workflow.jobs.respond import read_responses

    seed = int(seed)
    n_splits = int(n_splits)
    swaps: dict[str, Any] = {}
    for path in swap_json_paths:
        with open(path) as fh:
            data = json.load(fh)
        swaps[Path(path).stem] = data
    with job_logger(log_path) as logger:
        stores = {name: read_responses(path) for name, path in response_paths.items()}
        ref = stores.get("sequential_original")
        phi_ref = 45.0
        depth = float(next(iter(stores.values()))[1]["depth"])
        if ref is not None and ref[0]["profiles"].shape[0] >= 2:
            from isostatic.observables.light_cone import light_cone_angle

            c = light_cone_angle(
                ref[0]["profiles"][:, :, 1], ref[0]["bin_centres"], depth, n_bootstrap=0
            )
            if c.status == "two_peaks":
                phi_ref = c.phi
        x_cone = depth * math.tan(math.radians(phi_ref))
        angles = {}
        for data in swaps.values():
            angles.update(data["experiments"])
        rows = []
        for name, (arrays, attrs) in stores.items():
            row = experiment_summary(arrays, attrs, x_cone, seed, n_splits)
            a = angles.get(name, {})
            row["theta_mean_deg"] = a.get("theta_mean_deg")
            row["theta_sem_deg"] = a.get("theta_sem_deg")
            row["coordination"] = a.get("coordination")
            row["n_packs"] = a.get("n_packs")
            rows.append(row)
            logger.info("%s", row)
        stage_rows = _stage_summaries(swaps)
        write_json_atomic(
            summary_path,
            {
                "columns": {
                    "experiment": "experiment name (workflow.jobs.contact_swaps)",
                    "theta_mean_deg": "<theta>: mean folded contact angle, degrees (+- "
                    "theta_sem_deg over packs)",
                    "phi_deg": "light-cone angle of the mean profile, degrees (+- phi_err_deg)",
                    "phi_median_deg": "light-cone angle of the median profile, degrees",
                    "noise_slope": "slope of log c(N_R) against log N_R over N_R >= 4 (-0.5: "
                    "averages; 0: does not)",
                    "noise_c_at_max_n": "c at the largest N_R (noise_max_n)",
                    "two_peak_significance": "cone contrast at +-depth tan(reference_phi) "
                    "over its bootstrap error",
                },
                "reference_phi_deg": phi_ref,
                "cone_x": x_cone,
                "rows": rows,
                "swap_stages": stage_rows,
            },
            safe=True,
        )
        _light_cone_figure(
            stores,
            rows,
            seed,
            n_splits,
            figure_paths,
            plot_light_cone,
            plot_noise_function,
            save_figure,
        )
        _swap_figures(swaps, figure_paths, plot_fix_contact_angles, plot_swap_progress, save_figure)
    return rows


def _stage_summaries(swaps: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Mean over packs of each swap stage's acceptances, distances and final rate."""
    out = []
    for data in swaps.values():
        stages = sorted({s for p in data["packs"] for s in p["swaps"]})
        for stage in stages:
            recs = [p["swaps"][stage] for p in data["packs"] if "attempts" in p["swaps"][stage]]
            failed = sum(1 for p in data["packs"] if "failed" in p["swaps"][stage])

            def mean(key, recs=recs):
                v = np.array([r[key] for r in recs], dtype=float)
                return float(v.mean()) if v.size else math.nan

            out.append(
                {
                    "stage": stage,
                    "n_packs": len(recs),
                    "failed_packs": failed,
                    "attempts": mean("attempts"),
                    "acceptances": mean("acceptances"),
                    "initial_distance": mean("initial_distance"),
                    "final_distance": mean("final_distance"),
                    "final_acceptance_rate": mean("final_acceptance_rate"),
                    "fallback_checks": mean("fallback_checks"),
                    "seconds": mean("seconds"),
                    "mean_angle_before_deg": mean("mean_angle_before_deg"),
                    "mean_angle_after_deg": mean("mean_angle_after_deg"),
                    "stop_reasons": sorted({r["stop_reason"] for r in recs}),
                }
            )
    return out


def _light_cone_figure(
    stores, rows, seed, n_splits, paths, plot_light_cone, plot_noise_function, save_figure
) -> None:
    import matplotlib.pyplot as plt

    from isostatic.observables.light_cone import light_cone_angle

    names = list(stores)
    ncol = 4
    nrow = math.ceil(len(names) / ncol)
    fig, grid = plt.subplots(
        nrow, ncol, figsize=(5.2 * ncol, 3.9 * nrow), layout="constrained", squeeze=False
    )
    by_name = {r["experiment"]: r for r in rows}
    curves = []
    for ax, name in zip(grid.flat, names, strict=False):
        arrays, attrs = stores[name]
        p = np.asarray(arrays["profiles"])[:, :, 1]
        depth = float(attrs["depth"])
        if p.shape[0] < 2:
            ax.text(
                0.5, 0.5, f"{name}: fewer than 2 realisations", ha="center", transform=ax.transAxes
            )
            continue
        cone = light_cone_angle(
            p, arrays["bin_centres"], depth, seed=derive_rng(seed, "contact_swaps_cone", name)
        )
        sem = p.std(axis=0, ddof=1) / math.sqrt(p.shape[0])
        row = by_name[name]
        plot_light_cone(
            arrays["bin_centres"],
            p.mean(axis=0),
            sem,
            depth,
            cone,
            title=f"{name}\ntwo-peak significance {row['two_peak_significance']:.1f}, "
            f"noise slope {row['noise_slope']:.2f}",
            ax=ax,
        )
        nf, _, _ = noise_slope(p, derive_rng(seed, "contact_swaps_noise", name), n_splits)
        if nf is not None:
            curves.append((name, nf))
    for ax in list(grid.flat)[len(names) :]:
        ax.set_visible(False)
    save_figure(fig, paths["light_cones"])
    ax = plot_noise_function(curves, title="Noise function c(N_R) of the contact-swap experiments")
    save_figure(ax.figure, paths["noise"])


def _swap_figures(swaps, paths, plot_fix_contact_angles, plot_swap_progress, save_figure) -> None:
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 3, figsize=(16.5, 4.2), layout="constrained")
    panels = [
        (
            "sequential_swaps",
            "sequential_flat",
            ("original (sequential)", "target (flat)", "after swaps"),
        ),
        (
            "sequential_swaps",
            "sequential_restored",
            ("flattened", "target (original)", "after swaps back"),
        ),
        (
            "isotropic_swaps",
            "isotropic_peaked",
            ("original (isotropic, ceiling)", "target (sequential ensemble)", "after swaps"),
        ),
    ]
    for ax, (source, stage, labels) in zip(axes, panels, strict=True):
        data = swaps.get(source)
        recs = (
            []
            if data is None
            else [
                p["swaps"][stage] for p in data["packs"] if "attempts" in p["swaps"].get(stage, {})
            ]
        )
        if not recs:
            ax.text(0.5, 0.5, f"no {stage} run", ha="center", transform=ax.transAxes)
            continue
        r = recs[0]
        plot_fix_contact_angles(
            np.asarray(r["edges"]),
            r["initial_density"],
            r["target"],
            r["final_density"],
            labels=labels,
            title=f"{stage}, pack {data['packs'][0]['pack_index']}:\ndistance "
            f"{r['initial_distance']:.3f} -> {r['final_distance']:.3f} in {r['acceptances']} "
            f"accepted of {r['attempts']} attempts",
            ax=ax,
        )
    save_figure(fig, paths["fix_contact_angles"])
    runs = []
    for data in swaps.values():
        for stage in sorted({s for p in data["packs"] for s in p["swaps"]}):
            recs = [p["swaps"][stage] for p in data["packs"] if "attempts" in p["swaps"][stage]]
            if recs:
                runs.append((f"{stage} (pack {data['packs'][0]['pack_index']})", recs[0]))
    grid = plot_swap_progress(runs)
    save_figure(grid[0, 0].figure, paths["progress"])


# ------------------------------------------------------------------------------ angle figures
#: Folded angles (degrees) of the kagome contacts averaged for <theta>: neither the horizontal
#: (kagome_horizontal) nor the vertical (kagome_vertical) family of bonds.
KAGOME_WINDOW_DEG = (15.0, 75.0)


def _kagome_mean_angle(networks: Sequence[ContactNetwork]) -> tuple[float, float]:
    """Mean folded angle (degrees) of the contacts within :data:`KAGOME_WINDOW_DEG`, with its
    standard error over packs."""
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


def angle_figures_job(
    inputs: Mapping[str, Any], outputs: Mapping[str, Any], *, seed: int, log_path=None
) -> dict[str, Any]:
    """Body of ``angle_figures``: Figs. PeakedPofTheta, VeryBidisperseAngles, KagomeAngles.

    ``inputs`` keys (each optional except ``sequential``): ``sequential``, ``isotropic``,
    ``bidisperse_large`` (ensemble stores), ``kagome`` (list of (label, kind, ensemble, response
    store)). ``outputs``: ``peaked``, ``bidisperse``, ``kagome`` (PNG paths), ``json``.
    ``seed``: the config seed (the rule's param; bootstrap of the kagome light cones).
    """
    from isostatic.observables.angles import (
        angle_distribution,
        mean_contact_angle,
        size_resolved_angle_distribution,
    )
    from isostatic.plotting.angles import plot_kagome_angles, plot_p_theta, plot_size_resolved
    from isostatic.workflow.figures import save_figure
    from isostatic.workflow.jobs.analyse import light_cone_fit
    from isostatic.workflow.jobs.respond import read_responses
    from isostatic.workflow.stores import read_ensemble

    seed = int(seed)
    record: dict[str, Any] = {}
    with job_logger(log_path) as logger:
        curves = []
        for key, label in (("sequential", "sequential"), ("isotropic", "isotropic (periodic)")):
            path = inputs.get(key)
            if path is None:
                continue
            nets = read_ensemble(path)
            dist = angle_distribution(nets, 90)
            mean = mean_contact_angle(nets)
            curves.append((f"{label}: {len(nets)} packs, <theta> = {mean.mean:.1f} deg", dist))
            record[key] = {
                "store": str(path),
                "n_packs": len(nets),
                "theta_mean_deg": mean.mean,
                "theta_sem_deg": mean.sem,
                "density": dist.density.tolist(),
            }
        ax = plot_p_theta(curves, title="Contact-angle distribution P(theta) (Fig. PeakedPofTheta)")
        save_figure(ax.figure, outputs["peaked"])
        path = inputs.get("bidisperse_large")
        if path is not None:
            nets = read_ensemble(path)
            sr = size_resolved_angle_distribution(nets, 90)
            alpha = nets[0].info.get("parameters", {}).get("alpha", "?")
            ax = plot_size_resolved(
                sr, title=f"Bidisperse alpha = {alpha} sequential packs ({len(nets)} packs)"
            )
            record["bidisperse_large"] = {
                "store": str(path),
                "n_packs": len(nets),
                "fraction_large": sr.fraction_large,
            }
        else:
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(6, 4))
            ax.text(
                0.5,
                0.5,
                "no bidisperse sequential point with large alpha in the sweep",
                ha="center",
                transform=ax.transAxes,
            )
        save_figure(ax.figure, outputs["bidisperse"])
        data = []
        for label, kind, ens_path, resp_path in inputs.get("kagome", []):
            nets = read_ensemble(ens_path)
            mean, sem = _kagome_mean_angle(nets)
            entry: dict[str, Any] = {
                "label": label,
                "angles": angle_distribution(nets, 90),
                "mean_angle": mean,
            }
            arrays, attrs = read_responses(resp_path)
            p = np.asarray(arrays["profiles"])[:, :, 1]
            cone = light_cone_fit(arrays, attrs, seed, kind)
            if p.shape[0] >= 2:
                entry.update(
                    x=arrays["bin_centres"],
                    mean=p.mean(axis=0),
                    sem=p.std(axis=0, ddof=1) / math.sqrt(p.shape[0]),
                    depth=float(attrs["depth"]),
                    cone=cone,
                )
            else:
                entry["x"] = None
            data.append(entry)
            record[kind] = {
                "theta_window_mean_deg": mean,
                "theta_window_sem_deg": sem,
                "phi_deg": None if cone is None else cone.phi,
                "phi_err_deg": None if cone is None else cone.phi_error,
                "cone_status": None if cone is None else cone.status,
                "n_realisations": int(p.shape[0]),
            }
            logger.info(
                "%s: <theta> in %s = %.1f +- %.1f; %s",
                kind,
                KAGOME_WINDOW_DEG,
                mean,
                sem,
                record[kind],
            )
        if data:
            grid = plot_kagome_angles(data)
            fig = grid[0, 0].figure
        else:
            import matplotlib.pyplot as plt

            fig, ax = plt.subplots(figsize=(6, 4))
            ax.text(0.5, 0.5, "no kagome point in the sweep", ha="center", transform=ax.transAxes)
        save_figure(fig, outputs["kagome"])
        record["kagome_window_deg"] = list(KAGOME_WINDOW_DEG)
        write_json_atomic(outputs["json"], record, safe=True)
    return record
