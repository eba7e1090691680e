"""One row of the contact-angle against light-cone table (paper Table AnglesVsPeakPositions),
computed in memory from an ensemble and its per-realisation responses.

Columns (:data:`TABLE_COLUMNS`): the contact angle ``<theta>`` by the paper's rule for the row's
family (:func:`contact_angle_summary`), the light-cone angle phi by several estimators, the tail
of the response magnitudes, the force-carrying fractions, the noise-function slopes and the
paper's values (:data:`PAPER_VALUES`).

One estimator, named (design note; issue 27): the headline ``phi_deg`` is
:data:`PHI_ESTIMATOR`, the peak of the realisation-mean profile at the response depth (the
paper's); ``phi_depths_deg`` is :data:`DEPTH_FIT_ESTIMATOR`, the slope of the peak positions
against depth. Both can differ by many degrees on one ensemble, so every table row and every
figure that prints an angle names its estimator (:func:`phi_label`). Every phi error is a
bootstrap over packs (:mod:`isostatic.experiments.light_cones`), column ``phi_error_unit``.

The responses are a mapping of stacked per-realisation arrays (the layout of a response store:
``profiles`` (R, nbins, 2), ``bin_centres`` (nbins,), ``pack_index`` (R,), optional
``forcing_bead`` / ``forcing_position`` (R,) / (R, 2) and ``depth_profiles`` (R, D, nbins, 2)
with ``depths`` (D,)); :func:`stack_pack_responses` builds it from a list of
:class:`~isostatic.observables.realisations.PackResponses`.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.experiments.light_cones import error_unit, pack_light_cone, pack_light_cone_depths
from isostatic.experiments.phi_estimators import (
    PhiEstimates,
    compare_phi_estimators,
    estimator_error,
    headline_phi,
    packs_for_resolution,
)
from isostatic.network import ContactNetwork
from isostatic.observables.light_cone import (
    ConeDepthFit,
    LightCone,
    light_cone_angle,
    light_cone_depths,
)
from isostatic.seeding import derive_rng

__all__ = [
    "CENTRAL_WINDOW",
    "DEPTH_FIT_ESTIMATOR",
    "LATTICE_ANGLE_WINDOW",
    "PAPER_CARRYING",
    "PAPER_VALUES",
    "PHI_ESTIMATOR",
    "TABLE_COLUMNS",
    "LightConeFigure",
    "PointLightCone",
    "ResponseMap",
    "angle_table_markdown",
    "angle_table_row",
    "contact_angle_summary",
    "depth_cone_fit",
    "force_carrying_summary",
    "lattice_pack_angles",
    "light_cone_figure",
    "light_cone_fit",
    "light_cone_record",
    "noise_curve",
    "noise_slopes",
    "packing_fraction_summary",
    "paper_values",
    "phi_label",
    "point_light_cone",
    "point_phi_estimates",
    "point_type",
    "response_map",
    "stack_pack_responses",
    "usable_rows",
]

#: Paper values (Table AnglesVsPeakPositions and Sec. VI): point id stem -> (theta, err, phi, err).
PAPER_VALUES: dict[tuple[str, str, float], tuple[float, float, float, float]] = {
    ("sequential", "bidisperse", 1.4): (43.4, 0.6, 40.0, 3.0),
    ("sequential", "bidisperse", 2.0): (41.7, 0.6, 38.0, 4.0),
    ("sequential", "bidisperse", 2.5): (39.4, 1.0, 40.0, 5.0),
    ("sequential", "bidisperse", 3.0): (42.8, 1.1, 40.0, 5.0),
    ("sequential", "bidisperse", 3.5): (45.8, 1.1, 38.0, 4.0),
    ("sequential", "polydisperse", 1.1): (44.0, 0.4, 44.0, 2.0),
    ("sequential", "polydisperse", 2.0): (43.0, 0.4, 40.0, 3.0),
    ("sequential", "polydisperse", 3.0): (42.5, 0.6, 40.0, 5.0),
    ("sequential", "polydisperse", 6.0): (43.5, 0.6, 39.0, 4.0),
    ("lattice", "kagome_horizontal", 0.2): (30.0, 1.4, 30.0, 3.0),
    # The open-line variant of the same lattice: the paper's horizontal-bond kagome values.
    ("lattice", "kagome_horizontal_open", 0.2): (30.0, 1.4, 30.0, 3.0),
    ("lattice", "kagome_vertical", 0.2): (59.8, 2.9, 60.0, 3.0),
    ("lattice", "diagonal", 0.2): (45.0, math.nan, 45.0, math.nan),
}

#: Light-cone fits: half-width of the excluded central window as a fraction of the depth. The
#: vertical-strut kagome lattice has a central peak from forcings on the struts (paper Sec. VI)
#: besides its light cones at 60 degrees.
CENTRAL_WINDOW = {"kagome_vertical": 0.3}

#: Paper Sec. VI: "about 80% of the large beads ... only about 15% of the small beads" carry force.
PAPER_CARRYING = (0.80, 0.15)

#: Lattices: folded contact angles kept for <theta> (degrees): the non-horizontal and
#: non-vertical bond families, cut midway between the lattice's peaks.
LATTICE_ANGLE_WINDOW = {
    "diagonal": (0.0, 90.0),
    "kagome_horizontal": (0.0, 60.0),
    "kagome_horizontal_open": (0.0, 60.0),
    "kagome_vertical": (30.0, 90.0),
}

#: The headline phi of the table (column ``phi_deg``) and of the light-cone figure: the peak of
#: the realisation-mean profile at the response depth (the paper's estimator).
PHI_ESTIMATOR = "mean-profile peak"

#: The estimator of ``phi_depths_deg`` and of the response-map figure: the slope of the peak
#: positions against depth (a line through the forcing point).
DEPTH_FIT_ESTIMATOR = "peak-vs-depth fit"

#: Resampling unit of ``<theta>``'s standard error and of the packing fraction's.
THETA_ERROR_UNIT = "packs"

TABLE_COLUMNS = (
    "point", "family", "type", "parameter", "value", "N", "packs", "realisations",
    "placement", "floor",
    "theta_mean_deg", "theta_err_deg", "theta_rule", "theta_all_deg", "theta_all_err_deg",
    "phi_headline_deg", "phi_headline_err_deg", "phi_headline_estimator",
    "phi_headline_resolved", "phi_headline_reason", "phi_headline_packs_needed",
    "phi_deg", "phi_err_deg", "phi_status", "phi_estimator", "phi_error_unit",
    "phi_median_deg", "phi_median_err_deg", "phi_median_status",
    "phi_depths_deg", "phi_depths_err_deg", "phi_depths_chi2_dof", "phi_depths_used",
    "phi_depths_median_deg", "phi_depths_median_err_deg",
    "tail_alpha", "tail_alpha_err", "tail_k", "top1_share", "mean_dominated",
    "carry_point_large", "carry_point_small", "carry_uniform_large", "carry_uniform_small",
    "noise_slope_many", "noise_slope_many_err", "noise_slope_one_per_pack",
    "noise_slope_one_per_pack_err",
    "packing_fraction", "packing_fraction_err", "paper_theta_deg", "paper_theta_err_deg",
    "paper_phi_deg", "paper_phi_err_deg", "paper_carry_large", "paper_carry_small",
)  # fmt: skip


def phi_label(
    estimator: str, *, depth: float | None = None, depths: Sequence[float] | None = None,
    statistic: str = "mean",
) -> str:  # fmt: skip
    """Name of a phi estimator as the figures and the table print it.

    ``phi_label(PHI_ESTIMATOR, depth=5)`` -> ``"depth-5 mean-profile peak"``;
    ``phi_label(DEPTH_FIT_ESTIMATOR, depths=[3, 6, 12])`` -> ``"peak-vs-depth fit, mean
    profile, depths 3-12"``.
    """
    if estimator == PHI_ESTIMATOR:
        name = PHI_ESTIMATOR.replace("mean", statistic)
        return name if depth is None else f"depth-{depth:g} {name}"
    if estimator == DEPTH_FIT_ESTIMATOR:
        used = sorted({float(d) for d in (depths if depths is not None else [])})
        if len(used) > 1:
            span = f", depths {used[0]:g}-{used[-1]:g}"
        else:
            span = f", depth {used[0]:g}" if used else ""
        return f"{DEPTH_FIT_ESTIMATOR}, {statistic} profile{span}"
    raise ValueError(f"unknown phi estimator {estimator!r}")


def point_type(point: Any) -> str:
    """Table "type" of a sweep point (``.family``, ``.parameters``): bidisperse / polydisperse /
    the lattice kind / isotropic."""
    p = point.parameters
    if point.family == "sequential":
        return str(p["dispersity"])
    if point.family == "lattice":
        return str(p["kind"])
    return "isotropic"


def paper_values(point: Any) -> tuple[float, float, float, float]:
    """``(theta, theta_err, phi, phi_err)`` of the paper for a sweep point (NaN when absent)."""
    value = float(point.parameters.get("alpha", point.parameters.get("beta", math.nan)))
    return PAPER_VALUES.get((point.family, point_type(point), value), (math.nan,) * 4)


def lattice_pack_angles(networks: Sequence[ContactNetwork], kind: str) -> np.ndarray:
    """Per pack, the mean folded angle (degrees) of the free bonds inside
    :data:`LATTICE_ANGLE_WINDOW` of the lattice ``kind`` (NaN for a pack with none): the
    lattice rows' ``<theta>`` of :func:`contact_angle_summary`."""
    from isostatic.observables.angles import contact_angles

    lo, hi = LATTICE_ANGLE_WINDOW[kind]
    means = []
    for net in networks:
        keep = ~net.fixed[net.contacts].any(axis=1)
        theta = np.degrees(contact_angles(net)[keep])
        theta = theta[(theta > lo) & (theta < hi)]
        means.append(float(theta.mean()) if theta.size else math.nan)
    return np.asarray(means, dtype=np.float64)


def contact_angle_summary(
    networks: Sequence[ContactNetwork], point: Any
) -> tuple[float, float, str]:
    """``(<theta>, standard error over packs, rule)`` in degrees for the angle table.

    Sequential bidisperse: the paper's large-bead downward angle
    (:func:`~isostatic.observables.angles.mean_downward_angle`); sequential polydisperse: the
    folded angle of all bead-bead contacts
    (:func:`~isostatic.observables.angles.mean_contact_angle`); lattices: the mean folded angle
    of the bonds inside :data:`LATTICE_ANGLE_WINDOW` (pack means, error over packs).
    """
    from isostatic.observables.angles import mean_contact_angle, mean_downward_angle

    if point.family == "sequential":
        if point.parameters["dispersity"] == "bidisperse" and point.parameters["alpha"] > 1:
            m = mean_downward_angle(networks, beads="large")
            return m.mean, m.sem, "large-bead downward contacts"
        m = mean_contact_angle(networks)
        return m.mean, m.sem, "all contacts"
    if point.family == "lattice":
        lo, hi = LATTICE_ANGLE_WINDOW[point.parameters["kind"]]
        m = lattice_pack_angles(networks, point.parameters["kind"])
        m = m[np.isfinite(m)]
        if not m.size:
            return math.nan, math.nan, f"bonds with theta in ({lo:g}, {hi:g}) deg"
        sem = float(m.std(ddof=1) / math.sqrt(m.size)) if m.size > 1 else math.nan
        return float(m.mean()), sem, f"bonds with theta in ({lo:g}, {hi:g}) deg"
    m = mean_contact_angle(networks)
    return m.mean, m.sem, "all contacts"


def packing_fraction_summary(scalars: Mapping[str, np.ndarray]) -> tuple[float, float, str]:
    """Mean and standard error (over packs) of the ensemble's packing fraction, and its name."""
    for name in ("packing_fraction", "phi"):
        if name in scalars:
            v = np.asarray(scalars[name], dtype=np.float64)
            v = v[np.isfinite(v)]
            if v.size:
                sem = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
                return float(v.mean()), sem, name
    return math.nan, math.nan, ""


def usable_rows(
    responses: Mapping[str, Any],
    networks: Sequence[ContactNetwork] | None = None,
    pack_ids: Sequence[int] | None = None,
) -> np.ndarray:
    """Rows (bool, shape (R,)) of the responses to analyse: all, or for networks that name a
    forcing window (``info["forcing_x_range"]``, the open-line kagome lattice) the forcings
    inside it. ``pack_ids[q]`` is the builder's pack index of ``networks[q]`` (default ``q``)."""
    r = int(np.asarray(responses["profiles"]).shape[0])
    keep = np.ones(r, dtype=bool)
    if networks is None or r == 0:
        return keep
    windows = [net.info.get("forcing_x_range") for net in networks]
    if not any(w is not None for w in windows):
        return keep
    packs = np.asarray(responses["pack_index"])
    x = np.asarray(responses["forcing_position"])[:, 0]
    ids = range(len(networks)) if pack_ids is None else pack_ids
    for p, net, w in zip(ids, networks, windows, strict=True):
        if w is None:
            continue
        rows = packs == p
        xx = np.mod(x[rows], net.box[0])
        keep[rows] = (xx >= w[0]) & (xx <= w[1])
    return keep


def _analysed(point, networks, responses, attrs, pack_ids) -> tuple[dict, str, np.ndarray]:
    """What the angle table, the light-cone figure and the response map of one sweep point all
    analyse: ``attrs`` with the point's id (it names the bootstrap generators), the row type
    (:func:`point_type`) and the realisations (:func:`usable_rows`)."""
    attrs = {"point_id": point.id, **attrs}
    return attrs, point_type(point), usable_rows(responses, networks, pack_ids)


def _pack_index(responses: Mapping[str, Any], rows: np.ndarray | None) -> np.ndarray | None:
    if "pack_index" not in responses:
        return None  # no pack labels: every realisation is its own unit (named so)
    packs = np.asarray(responses["pack_index"])
    return packs if rows is None else packs[rows]


def light_cone_fit(
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    seed: int,
    kind: str = "",
    *,
    statistic: str = "mean",
    rows: np.ndarray | None = None,
    estimates: PhiEstimates | None = None,
) -> LightCone | None:
    """:data:`PHI_ESTIMATOR` of the responses' G_y at ``attrs["depth"]``, of the mean (default)
    or the median profile: the cone of all selected realisations with the error of the table's
    estimates (:func:`phi_estimates`: bootstrap over packs and bin resolution in quadrature),
    so a figure prints the table's numbers.

    ``estimates`` passes estimates already computed for the same rows. Without multi-depth
    profiles or with a single pack, the error is a bootstrap over realisations
    (:func:`~isostatic.experiments.light_cones.pack_light_cone`, generator
    ``derive_rng(seed, "light_cone", attrs["point_id"])``; ``"light_cone_median"`` for the
    median). ``single_peak_fraction`` is NaN with pack errors (the shared resamples do not
    record it). Returns None when fewer than 2 realisations are selected.
    """
    profiles = np.asarray(responses["profiles"])
    if rows is not None:
        profiles = profiles[rows]
    if profiles.shape[0] < 2:
        return None
    attrs = {"point_id": "", **attrs}
    window = CENTRAL_WINDOW.get(kind, 0.0)
    sel = np.ones(np.asarray(responses["profiles"]).shape[0], bool) if rows is None else rows
    est = estimates if estimates is not None else phi_estimates(responses, attrs, sel, seed, kind)
    if est is None:
        tag = "light_cone" if statistic == "mean" else f"light_cone_{statistic}"
        return pack_light_cone(
            profiles, responses["bin_centres"], float(attrs["depth"]),
            _pack_index(responses, rows), rng=derive_rng(int(seed), tag, str(attrs["point_id"])),
            n_resamples=HEADLINE_RESAMPLES, central_window=window, statistic=statistic,
        )  # fmt: skip
    name = {"mean": "mean_profile_peak", "median": "median_profile_peak"}[statistic]
    base = light_cone_angle(profiles, responses["bin_centres"], float(attrs["depth"]),
                            n_bootstrap=0, central_window=window, statistic=statistic)  # fmt: skip
    e = est.estimates[name]
    return dataclasses.replace(
        base, phi_error=estimator_error(est, name)[0],
        bootstrap_std=float(e.error), single_peak_fraction=math.nan,
        n_bootstrap=HEADLINE_RESAMPLES,
    )  # fmt: skip


@dataclasses.dataclass(frozen=True, eq=False)
class LightConeFigure:
    """What the light-cone figure of one sweep point draws, over the realisations the angle
    table analyses (:func:`usable_rows`).

    Attributes
    ----------
    mean, sem : ndarray, shape (nbins,)
        Mean G_y profile at the responses' depth and its standard error over realisations.
    cone : LightCone or None
        :func:`light_cone_fit` of the same rows (None for fewer than 2).
    headline : dict or None
        ``{"estimator", "phi_deg", "phi_err_deg", "resolved"}`` of the table's headline rule
        (:func:`~isostatic.experiments.phi_estimators.headline_phi`; None without pack
        estimates).
    n_analysed, n_stored : int
        Realisations analysed and stored (fewer analysed on the open-line kagome lattice).
    estimator : str
        :func:`phi_label` of the cone.
    error_unit : str
        Resampling unit of the errors.
    central_window : float
        :data:`CENTRAL_WINDOW` of the point's row type (diameters; 0 for none).
    """

    mean: np.ndarray
    sem: np.ndarray
    cone: LightCone | None
    headline: dict[str, Any] | None
    n_analysed: int
    n_stored: int
    estimator: str
    error_unit: str
    central_window: float


def light_cone_record(point: Any, fig: LightConeFigure, attrs: Mapping[str, Any]) -> dict:
    """The JSON record of a light-cone figure: the point, the depth and bin width of the
    responses (``attrs``, mean diameters), the realisations analysed, stored and failed, the
    cone (:class:`~isostatic.observables.light_cone.LightCone` fields), its estimator and
    error unit, the headline phi and the paper's phi with its error (degrees)."""
    paper = paper_values(point)
    return {
        "point": point.id, "depth": float(attrs["depth"]), "bin_width": attrs["bin_width"],
        "n_realisations": fig.n_analysed, "n_stored_realisations": fig.n_stored,
        "n_failed": attrs["n_failed"], "central_window": fig.central_window,
        "fit": None if fig.cone is None else dataclasses.asdict(fig.cone),
        "phi_estimator": fig.estimator, "error_unit": fig.error_unit, "paper_phi": paper[2],
        "paper_phi_err": paper[3], "headline": fig.headline,
    }  # fmt: skip


def light_cone_figure(
    point: Any,
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
) -> LightConeFigure:
    """The light-cone figure of one sweep point: the mean profile at ``attrs["depth"]``, the
    cone of :data:`PHI_ESTIMATOR` and the headline phi, all of the angle table's rows and
    resamples, so that the figure prints the table's numbers (arguments as
    :func:`response_map`; :func:`point_light_cone` gives both figures from one bootstrap)."""
    return point_light_cone(point, networks, responses, attrs, seed=seed, pack_ids=pack_ids,
                            response_map=False).figure  # fmt: skip


@dataclasses.dataclass(frozen=True, eq=False)
class PointLightCone:
    """Everything one sweep point's light-cone job makes, from one pack bootstrap.

    Attributes
    ----------
    estimates : PhiEstimates or None
        :func:`point_phi_estimates` (None without multi-depth profiles of >= 2 packs).
    figure : LightConeFigure
        :func:`light_cone_figure`.
    response_map : ResponseMap or None
        :func:`response_map`, when asked for.
    """

    estimates: PhiEstimates | None
    figure: LightConeFigure
    response_map: ResponseMap | None


def point_light_cone(
    point: Any,
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
    response_map: bool = True,
) -> PointLightCone:
    """:func:`point_phi_estimates`, :func:`light_cone_figure` and (``response_map``)
    :func:`response_map` of one sweep point, the same numbers, with the pack bootstrap that
    all three share run once (it is most of their cost; arguments as :func:`angle_table_row`).
    With the map, raises :class:`~isostatic.errors.InsufficientDataError` without
    ``depth_profiles``, before any work."""
    if response_map:
        _require_depth_profiles(point, responses)
    analysed = _analysed(point, networks, responses, attrs, pack_ids)
    attrs, kind, rows = analysed
    est = phi_estimates(responses, attrs, rows, seed, kind)
    fig = _light_cone_figure(responses, analysed, seed, lambda: est)
    rmap = _response_map(point, responses, analysed, seed, lambda: est) if response_map else None
    return PointLightCone(est, fig, rmap)


def point_phi_estimates(
    point: Any,
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
) -> PhiEstimates | None:
    """Every light-cone estimator of one sweep point (:func:`phi_estimates`) on the rows the
    angle table, both figures and the relation study analyse (arguments as
    :func:`angle_table_row`): computed once, it can be handed to the table and the relation
    study as their ``estimates``."""
    attrs, kind, rows = _analysed(point, networks, responses, attrs, pack_ids)
    return phi_estimates(responses, attrs, rows, seed, kind)


def _estimates_once(responses, analysed, seed) -> Callable[[], PhiEstimates | None]:
    """:func:`phi_estimates` of the analysed rows, computed on the first call only."""
    attrs, kind, rows = analysed
    return functools.cache(lambda: phi_estimates(responses, attrs, rows, seed, kind))


def _light_cone_figure(responses, analysed, seed, estimates) -> LightConeFigure:
    from isostatic.experiments.hard_top import mean_profile

    attrs, kind, rows = analysed
    est = estimates() if rows.sum() >= 2 else None
    cone = light_cone_fit(responses, attrs, seed, kind, rows=rows, estimates=est)
    keys = ("estimator", "phi_deg", "phi_err_deg", "resolved")
    headline = None if est is None else dict(zip(keys, headline_phi(est)[:4], strict=True))
    mean, sem = mean_profile(np.asarray(responses["profiles"])[rows])
    return LightConeFigure(
        mean=mean, sem=sem, cone=cone, headline=headline, n_analysed=int(rows.sum()),
        n_stored=int(rows.size), estimator=phi_label(PHI_ESTIMATOR, depth=float(attrs["depth"])),
        error_unit=error_unit(_pack_index(responses, rows)),
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
    )  # fmt: skip


def depth_cone_fit(
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    seed: int,
    kind: str = "",
    *,
    statistic: str = "mean",
    rows: np.ndarray | None = None,
    n_bootstrap: int = 100,
) -> ConeDepthFit | None:
    """:data:`DEPTH_FIT_ESTIMATOR` of the multi-depth profiles (``depth_profiles``
    (R, D, nbins, 2), ``depths`` (D,)) with a bootstrap over packs
    (:func:`~isostatic.experiments.light_cones.pack_light_cone_depths`, ``n_bootstrap``
    resamples); None without multi-depth profiles or with fewer than 2 selected realisations."""
    if "depth_profiles" not in responses or "depths" not in responses:
        return None
    multi = np.asarray(responses["depth_profiles"])
    if rows is not None:
        multi = multi[rows]
    depths = np.asarray(responses["depths"], dtype=np.float64)
    if multi.shape[0] < 2 or depths.size < 2:
        return None
    return pack_light_cone_depths(
        multi, responses["bin_centres"], depths, _pack_index(responses, rows),
        rng=derive_rng(int(seed), f"light_cone_depths_{statistic}", str(attrs["point_id"])),
        n_resamples=n_bootstrap, central_window=CENTRAL_WINDOW.get(kind, 0.0),
        statistic=statistic,
    )  # fmt: skip


def force_carrying_summary(
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    threshold: float = 1e-9,
    pack_ids: Sequence[int] | None = None,
) -> dict[str, float]:
    """Fractions of large and small free beads carrying ``|f| > threshold`` per unit load.

    ``point``: under the responses' point forces (same packs and forcing beads), averaged over
    realisations; ``uniform``: under a unit downward load shared equally by the beads of the top
    surface layer (:func:`~isostatic.floors.cuts.top_surface_beads`, tops within one diameter of
    the local top), averaged over packs. Size classes by
    :func:`~isostatic.observables.angles.large_beads`. One factorisation per pack (sequential
    packs of a few hundred beads: milliseconds). ``pack_ids[q]`` is the builder's pack index of
    ``networks[q]`` (default ``q``).
    """
    from isostatic.floors.cuts import top_surface_beads
    from isostatic.mechanics.solvers import ForceSolver
    from isostatic.observables.angles import force_carrying_fractions

    # Responses without forcing beads (e.g. synthetic ones) give the uniform load only.
    packs = np.asarray(responses.get("pack_index", np.zeros(0, np.int64)))
    beads = np.asarray(responses.get("forcing_bead", np.zeros(0, np.int64)))
    if beads.shape != packs.shape:
        packs = beads = np.zeros(0, np.int64)
    pl, ps, ul, us = [], [], [], []
    ids = range(len(networks)) if pack_ids is None else pack_ids
    for p, net in zip(ids, networks, strict=True):
        solver = ForceSolver(net)
        mine = beads[packs == p]
        if mine.size:
            loads = np.zeros((mine.size, net.n_beads, 2))
            loads[np.arange(mine.size), mine, 1] = -1.0
            a, b = force_carrying_fractions(net, solver.solve(loads).forces, threshold=threshold)
            pl.extend(np.atleast_1d(a))
            ps.extend(np.atleast_1d(b))
        top = top_surface_beads(net)
        if top.size:
            load = np.zeros((net.n_beads, 2))
            load[top, 1] = -1.0 / top.size
            a, b = force_carrying_fractions(net, solver.solve(load).forces, threshold=threshold)
            ul.append(a)
            us.append(b)

    def avg(v):
        v = np.asarray(v, dtype=np.float64)
        v = v[np.isfinite(v)]
        return float(v.mean()) if v.size else math.nan

    return {
        "carry_point_large": avg(pl),
        "carry_point_small": avg(ps),
        "carry_uniform_large": avg(ul),
        "carry_uniform_small": avg(us),
    }


def noise_curve(
    responses: Mapping[str, Any],
    seed: int,
    label: str,
    n_splits: int = 25,
    sizes=None,
    *,
    one_per_pack: bool = False,
):
    """:func:`~isostatic.observables.noise.noise_function` of the responses' G_y profiles.

    ``sizes`` default: powers of two up to R // 2 (or, ``one_per_pack``, up to half the number
    of packs: each set then takes one random realisation from each of distinct packs, so the
    realisations of a set are independent). Generator ``derive_rng(seed, "noise", label)``
    (``label + "/one_per_pack"``). Returns None when fewer than 2 realisations (packs) are
    available.
    """
    from isostatic.observables.noise import noise_function

    profiles = np.asarray(responses["profiles"])
    groups = np.asarray(responses["pack_index"]) if one_per_pack else None
    units = int(np.unique(groups).size) if one_per_pack else profiles.shape[0]
    if units < 2:
        return None
    if sizes is None:
        sizes = [2**k for k in range(int(math.log2(units // 2)) + 1)]
    sizes = [int(s) for s in sizes if 1 <= int(s) <= units // 2]
    tag = f"{label}/one_per_pack" if one_per_pack else label
    return noise_function(
        profiles, sizes, n_splits=n_splits, seed=derive_rng(int(seed), "noise", tag),
        groups=groups, one_per_group=one_per_pack,
    )  # fmt: skip


def noise_slopes(
    responses: Mapping[str, Any], seed: int, label: str, n_splits: int = 25
) -> dict[str, float]:
    """Log-log slopes of c(N_R) with many realisations per pack and with one per pack.

    :func:`~isostatic.observables.noise.noise_slope` over the powers of two of
    :func:`noise_curve` (the paper's law is a slope of -1/2). NaN when fewer than 3 sizes.
    """
    from isostatic.observables.noise import noise_slope

    out = {}
    for key, one in (("many", False), ("one_per_pack", True)):
        nf = noise_curve(responses, seed, label, n_splits, one_per_pack=one)
        fit = noise_slope(nf) if nf is not None else None
        out[f"noise_slope_{key}"] = fit.slope if fit else math.nan
        out[f"noise_slope_{key}_err"] = fit.slope_error if fit else math.nan
    return out


def stack_pack_responses(packs: Sequence[Any], depth: float) -> tuple[dict, dict]:
    """``(responses, attrs)`` of :func:`angle_table_row` from per-pack responses.

    Parameters
    ----------
    packs : sequence of :class:`~isostatic.observables.realisations.PackResponses`
        Failed realisations (status other than ``"ok"``) are left out, as a response store
        leaves them out.
    depth : float
        Depth of the profiles below the forcing points (mean diameters).
    """
    ok = [np.asarray([s == "ok" for s in p.status], dtype=bool) for p in packs]
    edges = np.asarray(packs[0].bin_edges, dtype=np.float64)
    responses: dict[str, Any] = {
        "profiles": np.concatenate([p.profiles[k] for p, k in zip(packs, ok, strict=True)]),
        "bin_centres": 0.5 * (edges[1:] + edges[:-1]),
        "pack_index": np.concatenate(
            [np.full(int(k.sum()), p.pack_index, np.int64) for p, k in zip(packs, ok, strict=True)]
        ),
        "forcing_bead": np.concatenate([p.forcing_bead[k] for p, k in zip(packs, ok, strict=True)]),
        "forcing_position": np.concatenate(
            [p.forcing_position[k] for p, k in zip(packs, ok, strict=True)]
        ),
    }
    if all(p.depth_profiles is not None for p in packs):
        responses["depth_profiles"] = np.concatenate(
            [p.depth_profiles[k] for p, k in zip(packs, ok, strict=True)]
        )
        responses["depths"] = np.asarray(packs[0].depths, dtype=np.float64)
    return responses, {"depth": float(depth), "bin_width": float(packs[0].bin_width)}


def _cone_columns(prefix: str, cone: LightCone | None) -> dict[str, Any]:
    return {
        f"{prefix}_deg": cone.phi if cone else math.nan,
        f"{prefix}_err_deg": cone.phi_error if cone else math.nan,
        f"{prefix}_status": cone.status if cone else "too few realisations",
    }


def _depth_columns(multi: ConeDepthFit | None, median: ConeDepthFit | None) -> dict[str, Any]:
    nan = math.nan
    return {
        "phi_depths_deg": multi.phi if multi else nan,
        "phi_depths_err_deg": multi.phi_error if multi else nan,
        "phi_depths_chi2_dof": multi.chi2_dof if multi else nan,
        "phi_depths_used": (" ".join(f"{d:g}" for d in multi.depths[multi.used]) if multi else ""),
        "phi_depths_median_deg": median.phi if median else nan,
        "phi_depths_median_err_deg": median.phi_error if median else nan,
    }


#: Bootstrap resamples over packs of every estimator behind the headline phi.
HEADLINE_RESAMPLES = 200


def phi_estimates(responses, attrs, rows, seed, kind: str = "") -> PhiEstimates | None:
    """Every estimator of :mod:`~isostatic.experiments.phi_estimators` on the selected rows,
    bootstrapped over packs (:data:`HEADLINE_RESAMPLES` resamples, generator
    ``derive_rng(seed, "headline_phi", point_id)``); None without multi-depth profiles or with
    fewer than 2 packs (the table then falls back to :func:`light_cone_fit`'s bootstrap over
    realisations, named in ``phi_error_unit``)."""
    packs = _pack_index(responses, rows)
    if packs is None or "depth_profiles" not in responses or np.unique(packs).size < 2:
        return None
    order = np.argsort(packs, kind="stable")
    _, counts = np.unique(packs[order], return_counts=True)
    return compare_phi_estimators(
        np.asarray(responses["profiles"])[rows][order],
        np.asarray(responses["depth_profiles"])[rows][order],
        np.concatenate([[0], np.cumsum(counts)]), np.asarray(responses["bin_centres"]),
        float(attrs["depth"]), np.asarray(responses["depths"]),
        bin_width=float(attrs["bin_width"]), n_resamples=HEADLINE_RESAMPLES,
        rng=derive_rng(seed, "headline_phi", str(attrs["point_id"])),
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
    )  # fmt: skip


def _depths_used(responses, rows, kind) -> np.ndarray:
    fit = light_cone_depths(
        np.asarray(responses["depth_profiles"])[rows], np.asarray(responses["bin_centres"]),
        np.asarray(responses["depths"], dtype=np.float64), n_bootstrap=0,
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
    )  # fmt: skip
    return fit.depths[fit.used]


def _estimate_columns(prefix: str, est: PhiEstimates, name: str) -> dict[str, Any]:
    """Value, error (pack bootstrap and bin resolution in quadrature) and status of one
    estimator."""
    e = est.estimates[name]
    return {
        f"{prefix}_deg": float(e.estimate),
        f"{prefix}_err_deg": estimator_error(est, name)[0],
        f"{prefix}_status": est.status[name],
    }


def _phi_columns(responses, attrs, rows, seed, kind, est=None) -> dict[str, Any]:
    """The headline phi by :data:`~isostatic.experiments.phi_estimators.HEADLINE_RULE` and the
    mean-profile, median-profile and depth-fit columns, all from one set of estimates on the
    same realisations and pack resamples (:func:`phi_estimates`, unless given as ``est``)."""
    est = est if est is not None else phi_estimates(responses, attrs, rows, seed, kind)
    median_depths = depth_cone_fit(responses, attrs, seed, kind, statistic="median", rows=rows)
    if est is None:
        out = {"phi_headline_deg": math.nan, "phi_headline_err_deg": math.nan,
               "phi_headline_estimator": "", "phi_headline_resolved": False,
               "phi_headline_reason": "needs multi-depth profiles of >= 2 packs",
               "phi_headline_packs_needed": math.nan,
               **_cone_columns("phi", light_cone_fit(responses, attrs, seed, kind, rows=rows)),
               **_cone_columns("phi_median", light_cone_fit(
                   responses, attrs, seed, kind, statistic="median", rows=rows)),
               **_depth_columns(depth_cone_fit(responses, attrs, seed, kind, rows=rows),
                                median_depths)}  # fmt: skip
        return out
    name, phi, err, resolved, why = headline_phi(est)
    fit = est.estimates["depth_fit"]
    # The depths whose mean profile has two peaks on all realisations (the fit's own choice).
    used = _depths_used(responses, rows, kind)
    return {
        "phi_headline_deg": phi, "phi_headline_err_deg": err, "phi_headline_estimator": name,
        "phi_headline_resolved": resolved, "phi_headline_reason": why,
        "phi_headline_packs_needed": packs_for_resolution(est),
        **_estimate_columns("phi", est, "mean_profile_peak"),
        **_estimate_columns("phi_median", est, "median_profile_peak"),
        **_depth_columns(None, median_depths),
        "phi_depths_deg": float(fit.estimate),
        "phi_depths_err_deg": estimator_error(est, "depth_fit")[0],
        "phi_depths_chi2_dof": est.extra.get("depth_fit_chi2_dof", math.nan),
        "phi_depths_used": " ".join(f"{d:g}" for d in used),
    }  # fmt: skip


def _sequential_columns(point, networks, responses, pack_ids, seed) -> dict[str, float]:
    """Force carriers (bidisperse sequential rows) and noise slopes (sequential rows); NaN
    elsewhere."""
    out = dict.fromkeys(
        ("carry_point_large", "carry_point_small", "carry_uniform_large", "carry_uniform_small",
         "noise_slope_many", "noise_slope_many_err", "noise_slope_one_per_pack",
         "noise_slope_one_per_pack_err"), math.nan,
    )  # fmt: skip
    p = point.parameters
    if point.family == "sequential":
        if p["dispersity"] == "bidisperse" and p["alpha"] > 1:
            out.update(force_carrying_summary(networks, responses, pack_ids=pack_ids))
        out.update(noise_slopes(responses, seed, point.id))
    return out


def angle_table_row(
    point: Any,
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
    scalars: Mapping[str, np.ndarray] | None = None,
    estimates: PhiEstimates | None = None,
) -> dict[str, Any]:
    """One row of ``contact_angle_vs_light_cone`` (see :data:`TABLE_COLUMNS`).

    Parameters
    ----------
    point : SweepPoint-like
        ``.id``, ``.family`` and ``.parameters`` of the sweep point.
    networks : sequence of ContactNetwork
        The ensemble's packs.
    responses : mapping
        Stacked per-realisation responses (module docstring).
    attrs : mapping
        ``depth`` and ``bin_width`` of the responses (mean diameters); ``point_id`` (default
        ``point.id``) names the bootstrap generators.
    seed : int
        Config seed of the generators.
    pack_ids : sequence of int, optional
        Builder's pack index of each network (the responses' ``pack_index`` values).
    scalars : mapping, optional
        Per-pack scalars of the ensemble (``packing_fraction``).
    estimates : PhiEstimates, optional
        :func:`point_phi_estimates` of the same arguments, computed earlier (by default they
        are computed here).

    Light cones at the depth by :data:`PHI_ESTIMATOR` from the mean and the median profile, by
    :data:`DEPTH_FIT_ESTIMATOR` (mean and median; NaN without multi-depth profiles), all with
    errors over packs; the Hill tail exponent (k = round(sqrt(R))) and top-1 % share of the
    per-realisation magnitudes with the dominance flag
    (:func:`~isostatic.observables.light_cone.response_tail`); force-carrying fractions and
    noise-function slopes of the sequential rows. On the open-line kagome lattice only forcings
    inside ``info["forcing_x_range"]`` are analysed.
    """
    from isostatic.observables.angles import mean_contact_angle
    from isostatic.observables.light_cone import response_tail

    attrs, kind, rows = _analysed(point, networks, responses, attrs, pack_ids)
    theta, theta_err, rule = contact_angle_summary(networks, point)
    # The folded angle of every bead-bead contact, beside the paper's rule, for comparison.
    theta_all = mean_contact_angle(networks)
    profiles = np.asarray(responses["profiles"])[rows]
    tail = response_tail(profiles, float(attrs["bin_width"])) if profiles.shape[0] >= 3 else None
    pf, pf_err, _ = packing_fraction_summary(scalars or {})
    p = point.parameters
    paper = paper_values(point)
    nan = math.nan
    sequential = point.family == "sequential"
    return {
        "point": point.id,
        "family": point.family,
        "type": kind,
        "parameter": "alpha" if sequential else "beta",
        "value": float(p["alpha"] if sequential else p["beta"]),
        "N": int(p["n_beads"]),
        "packs": len(networks),
        "realisations": int(profiles.shape[0]),
        "placement": p.get("placement", "from_above") if sequential else "",
        "floor": p.get("floor", "bumpy") if sequential else "",
        "theta_mean_deg": theta,
        "theta_err_deg": theta_err,
        "theta_rule": rule,
        "theta_all_deg": theta_all.mean,
        "theta_all_err_deg": theta_all.sem,
        **_phi_columns(responses, attrs, rows, seed, kind, estimates),
        "phi_estimator": phi_label(PHI_ESTIMATOR, depth=float(attrs["depth"])),
        "phi_error_unit": error_unit(_pack_index(responses, rows)),
        "tail_alpha": tail.alpha if tail else nan,
        "tail_alpha_err": tail.alpha_error if tail else nan,
        "tail_k": tail.k if tail else 0,
        "top1_share": tail.top_share if tail else nan,
        "mean_dominated": bool(tail.dominated) if tail else False,
        **_sequential_columns(point, networks, responses, pack_ids, seed),
        "packing_fraction": pf,
        "packing_fraction_err": pf_err,
        "paper_theta_deg": paper[0],
        "paper_theta_err_deg": paper[1],
        "paper_phi_deg": paper[2],
        "paper_phi_err_deg": paper[3],
        "paper_carry_large": PAPER_CARRYING[0] if sequential else nan,
        "paper_carry_small": PAPER_CARRYING[1] if sequential else nan,
    }


def _fmt(mean: float, err: float, digits: int = 1) -> str:
    if not math.isfinite(mean):
        return "-"
    if not math.isfinite(err):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} +- {err:.{digits}f}"


def _pct(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{100 * v:.0f} %"


_MARKDOWN_HEAD = (
    "family", "type", "alpha / beta", "N", "packs", "realisations", "<theta> (deg)",
    "theta from", "<theta> all contacts", "headline phi (deg)", "headline estimator",
    "paper's phi (deg)", "paper's estimator", "phi median profile",
    "phi from depths", "tail exponent (top 1 % share)", "force carriers large / small "
    "(point; uniform)", "packing fraction", "paper <theta>", "paper phi",
)  # fmt: skip

_MARKDOWN_NOTE = (
    "\n\nErrors: <theta> standard error over packs; every phi error is a bootstrap over packs "
    "(column phi_error_unit; the realisations of one pack are correlated; "
    "isostatic.experiments.light_cones) combined with the bin resolution "
    "h cos^2(phi) / (sqrt(12) depth). 'headline phi' follows the stated rule of "
    "isostatic.experiments.phi_estimators.HEADLINE_RULE (docs/light_cones.md), its estimator "
    "named in 'headline estimator'; '(unresolved)': its error exceeds 3 deg. 'paper's phi' is "
    f"the paper's estimator ({PHI_ESTIMATOR} of the realisation-mean profile at the store's "
    "depth), kept for comparison; 'phi median profile' the same peak of the bin-wise median "
    "profile; "
    f"'phi from depths': {DEPTH_FIT_ESTIMATOR} of the mean profile's peak positions (line "
    "through the forcing point, every depth weighted alike: the headline rule's depth_fit). "
    "Tail exponent: "
    "Hill's estimator of the per-realisation sum|G_y| dx with k = round(sqrt(R)), in brackets "
    "the share of the total carried by the largest 1 % of realisations; 'mean dominated': "
    "share > 0.5 or exponent < 2 (the variance diverges: the mean's error bar is unreliable; "
    "the median profile is the estimator where every realisation spreads, as on lattices, not "
    "where single realisations are a few force chains, as in sequential packs). Force "
    "carriers: free beads with a contact |f| > 1e-9 per unit load, under the table's point "
    "forces and under a uniform load on the top surface (paper: ~80 % of large and ~15 % of "
    "small beads). Noise slopes (CSV): isostatic.observables.noise.noise_slope, weighted fit "
    "of log c against log N_R, error scaled by sqrt(chi^2/dof) when above 1. Packing fraction "
    "standard error over packs (sequential: bulk packing fraction; lattices: none).\n"
)


def _unresolved(row: Mapping[str, Any]) -> str:
    """The headline's flag in the Markdown table: empty, or unresolved with the packs needed."""
    if row["phi_headline_resolved"]:
        return ""
    n = float(row.get("phi_headline_packs_needed", math.nan))
    if math.isfinite(n):
        return f" (unresolved; ~{n:.0f} packs for 3 deg)"
    return " (unresolved; the bin resolution exceeds 3 deg)" if n == math.inf else " (unresolved)"


def angle_table_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The angle table as Markdown (rounded), with a note on every estimator and error."""
    lines = ["| " + " | ".join(_MARKDOWN_HEAD) + " |", "|" + "---|" * len(_MARKDOWN_HEAD)]

    def cone(phi, err, status):
        return _fmt(phi, err) + ("" if status == "two_peaks" else f" ({status})")

    for r in rows:
        variant = "" if r["family"] != "sequential" else f" ({r['placement']}, {r['floor']})"
        dominated = " mean dominated" if r["mean_dominated"] else ""
        carriers = (
            f"{_pct(r['carry_point_large'])} / {_pct(r['carry_point_small'])}; "
            f"{_pct(r['carry_uniform_large'])} / {_pct(r['carry_uniform_small'])}"
            if math.isfinite(r["carry_point_large"]) else "-"
        )  # fmt: skip
        tail = (f"{r['tail_alpha']:.2f} +- {r['tail_alpha_err']:.2f} ({r['top1_share']:.2f})"
                f"{dominated}" if math.isfinite(r["tail_alpha"]) else "-")  # fmt: skip
        cells = [
            r["family"], r["type"] + variant, f"{r['parameter']} = {r['value']:g}", str(r["N"]),
            str(r["packs"]), str(r["realisations"]),
            _fmt(r["theta_mean_deg"], r["theta_err_deg"]), r["theta_rule"],
            _fmt(r["theta_all_deg"], r["theta_all_err_deg"]),
            _fmt(r["phi_headline_deg"], r["phi_headline_err_deg"])
            + _unresolved(r),
            r["phi_headline_estimator"] or "-",
            cone(r["phi_deg"], r["phi_err_deg"], r["phi_status"]),
            f"{r['phi_estimator']} (error over {r['phi_error_unit']})",
            cone(r["phi_median_deg"], r["phi_median_err_deg"], r["phi_median_status"]),
            _fmt(r["phi_depths_deg"], r["phi_depths_err_deg"]),
            tail, carriers,
            _fmt(r["packing_fraction"], r["packing_fraction_err"], 4),
            _fmt(r["paper_theta_deg"], r["paper_theta_err_deg"]),
            _fmt(r["paper_phi_deg"], r["paper_phi_err_deg"], 0),
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + _MARKDOWN_NOTE


@dataclasses.dataclass(frozen=True, eq=False)
class ResponseMap:
    """What the response-map figure of one sweep point draws.

    Attributes
    ----------
    depth_profiles : ndarray, shape (R, D, nbins, 2)
        The analysed realisations (:func:`usable_rows`).
    statistic : str
        ``"median"`` where the mean is dominated by a few realisations, else ``"mean"``.
    dominated : bool
    fit : ConeDepthFit or None
        :data:`DEPTH_FIT_ESTIMATOR` of the combined profiles, errors over packs.
    estimator : str
        :func:`phi_label` of the fit.
    error_unit : str
    paper_phi : float
        The paper's phi (degrees; NaN when absent).
    """

    depth_profiles: np.ndarray
    statistic: str
    dominated: bool
    fit: ConeDepthFit | None
    estimator: str
    error_unit: str
    paper_phi: float


def response_map(
    point: Any,
    networks: Sequence[ContactNetwork],
    responses: Mapping[str, Any],
    attrs: Mapping[str, Any],
    *,
    seed: int,
    pack_ids: Sequence[int] | None = None,
) -> ResponseMap:
    """The response map of one sweep point: the mean over realisations, or the bin-wise median
    where the mean is dominated by a few realisations
    (:func:`~isostatic.observables.light_cone.response_tail` at the responses' depth), and the
    depth fit of the same statistic. Needs ``depth_profiles``; raises
    :class:`~isostatic.errors.InsufficientDataError` without them."""
    _require_depth_profiles(point, responses)
    analysed = _analysed(point, networks, responses, attrs, pack_ids)
    estimates = _estimates_once(responses, analysed, seed)
    return _response_map(point, responses, analysed, seed, estimates)


def _require_depth_profiles(point: Any, responses: Mapping[str, Any]) -> None:
    from isostatic.errors import InsufficientDataError

    if "depth_profiles" not in responses:
        raise InsufficientDataError(f"{point.id}: the responses hold no depth_profiles")


def _response_map(point, responses, analysed, seed, estimates) -> ResponseMap:
    from isostatic.observables.light_cone import response_tail

    attrs, kind, rows = analysed
    profiles = np.asarray(responses["profiles"])[rows]
    dominated = bool(
        profiles.shape[0] >= 3 and response_tail(profiles, float(attrs["bin_width"])).dominated
    )
    statistic = "median" if dominated else "mean"
    fit = depth_cone_fit(responses, attrs, seed, kind, statistic=statistic, rows=rows)
    mean_fit = fit is not None and statistic == "mean"
    est = estimates() if mean_fit else None
    if est is not None:
        # The mean map's cone is the table's depth_fit: print the table's error (its 200 pack
        # resamples and bin resolution), not a second bootstrap of the same estimator.
        fit = dataclasses.replace(fit, phi_error=estimator_error(est, "depth_fit")[0])
    used = fit.depths[fit.used] if fit is not None else None
    return ResponseMap(
        depth_profiles=np.asarray(responses["depth_profiles"])[rows], statistic=statistic,
        dominated=dominated, fit=fit,
        estimator=phi_label(DEPTH_FIT_ESTIMATOR, depths=used, statistic=statistic),
        error_unit=error_unit(_pack_index(responses, rows)), paper_phi=paper_values(point)[2],
    )  # fmt: skip
