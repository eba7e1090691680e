"""Analysis jobs that read stores only: the contact-angle against light-cone table (paper Table
AnglesVsPeakPositions), the light-cone figure and fit of each sweep point, the noise function
(Fig. NoiseFunction) and the hard-top response (Fig. HardTopResponse).

The estimators are the library's (:mod:`isostatic.observables.light_cone`,
:mod:`isostatic.observables.noise`, :mod:`isostatic.observables.angles`); figures are drawn by
:mod:`isostatic.plotting` and saved by :func:`isostatic.workflow.figures.save_figure`.

Why one long module: the angle table's columns (cones, tails, force carriers, noise slopes) and
the figure jobs read the same stores with the same point rules.
"""

from __future__ import annotations

import dataclasses
import math
import os
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from isostatic.network import ContactNetwork
from isostatic.seeding import derive_rng
from isostatic.workflow.config import SweepPoint
from isostatic.workflow.jobs.respond import _load, _quiet_snakemake_marker, read_responses
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.stores import read_scalars

__all__ = [
    "CENTRAL_WINDOW",
    "LATTICE_ANGLE_WINDOW",
    "PAPER_VALUES",
    "TABLE_COLUMNS",
    "angle_table_job",
    "angle_table_row",
    "contact_angle_summary",
    "depth_cone_fit",
    "force_carrying_summary",
    "hard_top_job",
    "light_cone_fit",
    "light_cone_job",
    "noise_curve",
    "noise_function_job",
    "noise_slopes",
    "packing_fraction_summary",
    "point_type",
    "response_map_job",
    "write_angle_table",
]


# ------------------------------------------------------------------------------ analysis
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


def point_type(point: SweepPoint) -> str:
    """Table "type": bidisperse / polydisperse / the lattice kind / isotropic."""
    p = point.parameters
    if point.family == "sequential":
        return str(p["dispersity"])
    if point.family == "lattice":
        return str(p["kind"])
    return "isotropic"


def contact_angle_summary(
    networks: Sequence[ContactNetwork], point: SweepPoint
) -> tuple[float, float, str]:
    """``(<theta>, standard error over packs, rule)`` in degrees for the angle table.

    Sequential bidisperse: the paper's large-bead downward angle
    (:func:`~isostatic.observables.angles.mean_downward_angle`); sequential polydisperse: the
    folded angle of
    all bead-bead contacts (:func:`~isostatic.observables.angles.mean_contact_angle`); lattices:
    the mean
    folded angle of the bonds inside :data:`LATTICE_ANGLE_WINDOW` (pack means, error over packs).
    """
    from isostatic.observables.angles import contact_angles, mean_contact_angle, mean_downward_angle

    if point.family == "sequential":
        if point.parameters["dispersity"] == "bidisperse" and point.parameters["alpha"] > 1:
            m = mean_downward_angle(networks, beads="large")
            return m.mean, m.sem, "large-bead downward contacts"
        m = mean_contact_angle(networks)
        return m.mean, m.sem, "all contacts"
    if point.family == "lattice":
        lo, hi = LATTICE_ANGLE_WINDOW[point.parameters["kind"]]
        means = []
        for net in networks:
            keep = ~net.fixed[net.contacts].any(axis=1)
            theta = np.degrees(contact_angles(net)[keep])
            theta = theta[(theta > lo) & (theta < hi)]
            if theta.size:
                means.append(float(theta.mean()))
        if not means:
            return math.nan, math.nan, f"bonds with theta in ({lo:g}, {hi:g}) deg"
        m = np.asarray(means)
        sem = float(m.std(ddof=1) / math.sqrt(m.size)) if m.size > 1 else math.nan
        return float(m.mean()), sem, f"bonds with theta in ({lo:g}, {hi:g}) deg"
    m = mean_contact_angle(networks)
    return m.mean, m.sem, "all contacts"


def packing_fraction_summary(scalars: Mapping[str, np.ndarray]) -> tuple[float, float, str]:
    """Mean and standard error of the ensemble's packing fraction and its scalar name."""
    for name in ("packing_fraction", "phi"):
        if name in scalars:
            v = np.asarray(scalars[name], dtype=np.float64)
            v = v[np.isfinite(v)]
            if v.size:
                sem = float(v.std(ddof=1) / math.sqrt(v.size)) if v.size > 1 else math.nan
                return float(v.mean()), sem, name
    return math.nan, math.nan, ""


def _usable(
    arrays: Mapping[str, Any],
    networks: Sequence[ContactNetwork] | None = None,
    pack_ids: Sequence[int] | None = None,
):
    """Rows of a response store to analyse: all, or for networks that name a forcing window
    (``info["forcing_x_range"]``, the open-line kagome lattice) the forcings inside it.

    ``pack_ids[q]`` is the builder's pack index of ``networks[q]`` (the store's ``pack_index``
    values; default ``q``)."""
    r = int(np.asarray(arrays["profiles"]).shape[0])
    keep = np.ones(r, dtype=bool)
    if networks is None or r == 0:
        return keep
    windows = [net.info.get("forcing_x_range") for net in networks]
    if not any(w is not None for w in windows):
        return keep
    packs = np.asarray(arrays["pack_index"])
    x = np.asarray(arrays["forcing_position"])[:, 0]
    ids = range(len(networks)) if pack_ids is None else pack_ids
    for p, net, w in zip(ids, networks, windows, strict=True):
        if w is None:
            continue
        rows = packs == p
        xx = np.mod(x[rows], net.box[0])
        keep[rows] = (xx >= w[0]) & (xx <= w[1])
    return keep


def light_cone_fit(
    arrays: Mapping[str, Any],
    attrs: Mapping[str, Any],
    seed: int,
    kind: str = "",
    *,
    statistic: str = "mean",
    rows: np.ndarray | None = None,
):
    """:func:`~isostatic.observables.light_cone.light_cone_angle` of a response store's profiles
    (G_y) at the store's depth, of the mean (default) or the median profile.

    The bootstrap generator is ``derive_rng(seed, "light_cone", point id)`` (``"light_cone_median"``
    for the median). ``rows`` selects realisations (default all). Returns None when fewer than 2
    realisations are selected.
    """
    from isostatic.observables.light_cone import light_cone_angle

    profiles = np.asarray(arrays["profiles"])
    if rows is not None:
        profiles = profiles[rows]
    if profiles.shape[0] < 2:
        return None
    tag = "light_cone" if statistic == "mean" else f"light_cone_{statistic}"
    return light_cone_angle(
        profiles,
        arrays["bin_centres"],
        float(attrs["depth"]),
        seed=derive_rng(int(seed), tag, str(attrs["point_id"])),
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
        statistic=statistic,
    )


def depth_cone_fit(
    arrays: Mapping[str, Any],
    attrs: Mapping[str, Any],
    seed: int,
    kind: str = "",
    *,
    statistic: str = "mean",
    rows: np.ndarray | None = None,
    n_bootstrap: int = 100,
):
    """:func:`~isostatic.observables.light_cone.light_cone_depths` of a store's multi-depth
    profiles (arrays ``depth_profiles`` (R, D, nbins, 2) and ``depths`` (D,)); None when the store
    has none or fewer than 2 realisations are selected."""
    from isostatic.observables.light_cone import light_cone_depths

    if "depth_profiles" not in arrays or "depths" not in arrays:
        return None
    multi = np.asarray(arrays["depth_profiles"])
    if rows is not None:
        multi = multi[rows]
    depths = np.asarray(arrays["depths"], dtype=np.float64)
    if multi.shape[0] < 2 or depths.size < 2:
        return None
    return light_cone_depths(
        multi,
        arrays["bin_centres"],
        depths,
        statistic=statistic,
        seed=derive_rng(int(seed), f"light_cone_depths_{statistic}", str(attrs["point_id"])),
        central_window=CENTRAL_WINDOW.get(kind, 0.0),
        n_bootstrap=n_bootstrap,
    )


def force_carrying_summary(
    networks: Sequence[ContactNetwork],
    arrays: Mapping[str, Any],
    threshold: float = 1e-9,
    pack_ids: Sequence[int] | None = None,
) -> dict[str, float]:
    """Fractions of large and small free beads carrying ``|f| > threshold`` per unit load.

    ``point``: under the store's point forces (same packs and forcing beads), averaged over
    realisations; ``uniform``: under a unit downward load shared equally by the beads of the top
    surface layer (:func:`~isostatic.floors.cuts.top_surface_beads`, tops within one diameter of
    the local top), averaged over packs. Size classes
    by :func:`~isostatic.observables.angles.large_beads`. One factorisation per pack
    (sequential packs of a few hundred beads: milliseconds). ``pack_ids[q]`` is the builder's
    pack index of ``networks[q]`` (default ``q``).
    """
    from isostatic.floors.cuts import top_surface_beads
    from isostatic.mechanics.solvers import ForceSolver
    from isostatic.observables.angles import force_carrying_fractions

    # A store without forcing beads (e.g. a synthetic one) gives the uniform load only.
    packs = np.asarray(arrays.get("pack_index", np.zeros(0, np.int64)))
    beads = np.asarray(arrays.get("forcing_bead", np.zeros(0, np.int64)))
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


def _fmt(mean: float, err: float, digits: int = 1) -> str:
    if not math.isfinite(mean):
        return "-"
    if not math.isfinite(err):
        return f"{mean:.{digits}f}"
    return f"{mean:.{digits}f} +- {err:.{digits}f}"


TABLE_COLUMNS = (
    "point", "family", "type", "parameter", "value", "N", "packs", "realisations",
    "placement", "floor",
    "theta_mean_deg", "theta_err_deg", "theta_rule", "theta_all_deg", "theta_all_err_deg",
    "phi_deg", "phi_err_deg", "phi_status",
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


def angle_table_row(
    point: SweepPoint, ensemble_path: str | os.PathLike, response_path: str | os.PathLike
) -> dict[str, Any]:
    """One row of ``contact_angle_vs_light_cone`` (see :data:`TABLE_COLUMNS`).

    Light cones at the store's depth from the mean and the median profile, from the peaks at
    all stored depths (mean and median; NaN when the store has no multi-depth profiles), the
    Hill tail exponent (k = round(sqrt(R))) and top-1 % share of the per-realisation magnitudes
    sum|G_y| dx with the dominance flag (:func:`~isostatic.observables.light_cone.response_tail`),
    force-carrying fractions (bidisperse sequential rows, :func:`force_carrying_summary`) and the
    noise-function slopes (sequential rows, :func:`noise_slopes`). On the open-line kagome
    lattice only forcings inside ``info["forcing_x_range"]`` are analysed.
    """
    from isostatic.observables.angles import mean_contact_angle
    from isostatic.observables.light_cone import response_tail

    networks, pack_ids = _load(ensemble_path)
    with _quiet_snakemake_marker():
        scalars = read_scalars(ensemble_path)
    arrays, attrs = read_responses(response_path)
    theta, theta_err, rule = contact_angle_summary(networks, point)
    # The folded angle of every bead-bead contact, beside the paper's rule, for comparison.
    theta_all = mean_contact_angle(networks)
    kind = point_type(point)
    seed = attrs["config_seed"]
    rows = _usable(arrays, networks, pack_ids)
    cone = light_cone_fit(arrays, attrs, seed, kind, rows=rows)
    median = light_cone_fit(arrays, attrs, seed, kind, statistic="median", rows=rows)
    multi = depth_cone_fit(arrays, attrs, seed, kind, rows=rows)
    multi_median = depth_cone_fit(arrays, attrs, seed, kind, statistic="median", rows=rows)
    profiles = np.asarray(arrays["profiles"])[rows]
    tail = response_tail(profiles, float(attrs["bin_width"])) if profiles.shape[0] >= 3 else None
    pf, pf_err, _ = packing_fraction_summary(scalars)
    p = point.parameters
    value = float(p["alpha"] if point.family == "sequential" else p["beta"])
    paper = PAPER_VALUES.get((point.family, kind, value), (math.nan,) * 4)
    nan = math.nan
    carrying = dict.fromkeys(
        ("carry_point_large", "carry_point_small", "carry_uniform_large", "carry_uniform_small"),
        nan,
    )
    slopes = dict.fromkeys(
        ("noise_slope_many", "noise_slope_many_err", "noise_slope_one_per_pack",
         "noise_slope_one_per_pack_err"), nan,
    )  # fmt: skip
    if point.family == "sequential":
        if p["dispersity"] == "bidisperse" and p["alpha"] > 1:
            carrying = force_carrying_summary(networks, arrays, pack_ids=pack_ids)
        slopes = noise_slopes(arrays, seed, point.id)
    return {
        "point": point.id,
        "family": point.family,
        "type": kind,
        "parameter": "alpha" if point.family == "sequential" else "beta",
        "value": value,
        "N": int(p["n_beads"]),
        "packs": len(networks),
        "realisations": int(profiles.shape[0]),
        "placement": p.get("placement", "from_above") if point.family == "sequential" else "",
        "floor": p.get("floor", "bumpy") if point.family == "sequential" else "",
        "theta_mean_deg": theta,
        "theta_err_deg": theta_err,
        "theta_rule": rule,
        "theta_all_deg": theta_all.mean,
        "theta_all_err_deg": theta_all.sem,
        "phi_deg": cone.phi if cone else nan,
        "phi_err_deg": cone.phi_error if cone else nan,
        "phi_status": cone.status if cone else "too few realisations",
        "phi_median_deg": median.phi if median else nan,
        "phi_median_err_deg": median.phi_error if median else nan,
        "phi_median_status": median.status if median else "too few realisations",
        "phi_depths_deg": multi.phi if multi else nan,
        "phi_depths_err_deg": multi.phi_error if multi else nan,
        "phi_depths_chi2_dof": multi.chi2_dof if multi else nan,
        "phi_depths_used": (" ".join(f"{d:g}" for d in multi.depths[multi.used]) if multi else ""),
        "phi_depths_median_deg": multi_median.phi if multi_median else nan,
        "phi_depths_median_err_deg": multi_median.phi_error if multi_median else nan,
        "tail_alpha": tail.alpha if tail else nan,
        "tail_alpha_err": tail.alpha_error if tail else nan,
        "tail_k": tail.k if tail else 0,
        "top1_share": tail.top_share if tail else nan,
        "mean_dominated": bool(tail.dominated) if tail else False,
        **carrying,
        **slopes,
        "packing_fraction": pf,
        "packing_fraction_err": pf_err,
        "paper_theta_deg": paper[0],
        "paper_theta_err_deg": paper[1],
        "paper_phi_deg": paper[2],
        "paper_phi_err_deg": paper[3],
        "paper_carry_large": PAPER_CARRYING[0] if point.family == "sequential" else nan,
        "paper_carry_small": PAPER_CARRYING[1] if point.family == "sequential" else nan,
    }


def _pct(v: float) -> str:
    return "-" if not math.isfinite(v) else f"{100 * v:.0f} %"


def write_angle_table(rows: Sequence[Mapping[str, Any]], csv_path, md_path) -> None:
    """The angle table as CSV (all columns, full precision) and Markdown (rounded)."""
    import csv

    for path in (csv_path, md_path):
        Path(path).parent.mkdir(parents=True, exist_ok=True)
    with open(csv_path, "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=TABLE_COLUMNS)
        writer.writeheader()
        for row in rows:
            writer.writerow({k: ("" if isinstance(v, float) and math.isnan(v) else v)
                             for k, v in row.items()})  # fmt: skip
    head = ("family", "type", "alpha / beta", "N", "packs", "realisations", "<theta> (deg)",
            "theta from", "<theta> all contacts", "phi (deg)", "phi median profile",
            "phi from depths", "tail exponent (top 1 % share)", "force carriers large / small "
            "(point; uniform)", "packing fraction", "paper <theta>", "paper phi")  # fmt: skip
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]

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
            cone(r["phi_deg"], r["phi_err_deg"], r["phi_status"]),
            cone(r["phi_median_deg"], r["phi_median_err_deg"], r["phi_median_status"]),
            _fmt(r["phi_depths_deg"], r["phi_depths_err_deg"]),
            tail, carriers,
            _fmt(r["packing_fraction"], r["packing_fraction_err"], 4),
            _fmt(r["paper_theta_deg"], r["paper_theta_err_deg"]),
            _fmt(r["paper_phi_deg"], r["paper_phi_err_deg"], 0),
        ]  # fmt: skip
        lines.append("| " + " | ".join(cells) + " |")
    note = (
        "\n\nErrors: <theta> standard error over packs; phi bootstrap over realisations combined "
        "with the bin resolution h cos^2(phi) / (sqrt(12) depth) "
        "(isostatic.observables.light_cone.light_cone_angle), at the store's depth, of the mean "
        "and of the bin-wise median profile; 'phi from depths': slope of the mean profile's "
        "peak positions against depth (line through the forcing point, joint bootstrap, "
        "light_cone_depths). Tail exponent: Hill's estimator of the per-realisation sum|G_y| dx "
        "with k = round(sqrt(R)), in brackets the share of the total carried by the largest "
        "1 % of realisations; 'mean dominated': share > 0.5 or exponent < 2 (the variance "
        "diverges: the mean's error bar is unreliable; the median profile is the estimator where "
        "every realisation spreads, as on lattices, not where single realisations are a few "
        "force chains, as in sequential packs). Force carriers: free beads with a contact "
        "|f| > 1e-9 per unit load, under the table's point forces and under a uniform load on "
        "the top surface (paper: ~80 % of "
        "large and ~15 % of small beads). Packing fraction standard error over packs "
        "(sequential: bulk packing fraction; lattices: none).\n"
    )
    Path(md_path).write_text("\n".join(lines) + note)


def noise_curve(
    arrays: Mapping[str, Any],
    seed: int,
    label: str,
    n_splits: int = 25,
    sizes=None,
    *,
    one_per_pack: bool = False,
):
    """:func:`~isostatic.observables.noise.noise_function` of a store's G_y profiles.

    ``sizes`` default: powers of two up to R // 2 (or, ``one_per_pack``, up to half the number
    of packs: each set then takes one random realisation from each of distinct packs, so the
    realisations of a set are independent). Returns None when fewer than 2 realisations (packs)
    are available.
    """
    from isostatic.observables.noise import noise_function

    profiles = np.asarray(arrays["profiles"])
    groups = np.asarray(arrays["pack_index"]) if one_per_pack else None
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
    arrays: Mapping[str, Any], seed: int, label: str, n_splits: int = 25
) -> dict[str, float]:
    """Log-log slopes of c(N_R) with many realisations per pack and with one per pack.

    :func:`~isostatic.observables.noise.noise_slope` over the powers of two of
    :func:`noise_curve` (the paper's law is a slope of -1/2). NaN when fewer than 3 sizes.
    """
    from isostatic.observables.noise import noise_slope

    out = {}
    for key, one in (("many", False), ("one_per_pack", True)):
        nf = noise_curve(arrays, seed, label, n_splits, one_per_pack=one)
        fit = noise_slope(nf) if nf is not None else None
        out[f"noise_slope_{key}"] = fit.slope if fit else math.nan
        out[f"noise_slope_{key}_err"] = fit.slope_error if fit else math.nan
    return out


# ------------------------------------------------------------------------------ analysis jobs
def _mean_profile(profiles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean and standard error of G_y over realisations (nan error for one realisation)."""
    g = np.asarray(profiles)[:, :, 1]
    if g.shape[0] == 0:
        nb = g.shape[1]
        return np.full(nb, np.nan), np.full(nb, np.nan)
    sem = g.std(axis=0, ddof=1) / math.sqrt(g.shape[0]) if g.shape[0] > 1 else 0 * g[0]
    return g.mean(axis=0), sem


def response_map_job(point: SweepPoint, ensemble_path, response_path, png_path) -> None:
    """Map of ``-G_y(x, depth)`` of one sweep point (the cones at all stored depths) with the
    cone of the multi-depth fit and the paper's angle.

    The mean over realisations, or the bin-wise median where the mean is dominated by a few
    realisations (:func:`~isostatic.observables.light_cone.response_tail` at the store's depth).
    Needs a store with ``depth_profiles`` and ``depths``; raises ValueError without them.
    """
    from isostatic.observables.light_cone import response_tail
    from isostatic.plotting.light_cone_map import plot_response_map
    from isostatic.workflow.figures import save_figure

    networks, pack_ids = _load(ensemble_path)
    arrays, attrs = read_responses(response_path)
    if "depth_profiles" not in arrays:
        raise ValueError(f"{str(response_path)!r} holds no depth_profiles (response.depths)")
    kind = point_type(point)
    value = float(point.parameters.get("alpha", point.parameters.get("beta", math.nan)))
    paper = PAPER_VALUES.get((point.family, kind, value), (math.nan,) * 4)
    rows = _usable(arrays, networks, pack_ids)
    profiles = np.asarray(arrays["profiles"])[rows]
    dominated = (
        profiles.shape[0] >= 3 and response_tail(profiles, float(attrs["bin_width"])).dominated
    )
    statistic = "median" if dominated else "mean"
    fit = depth_cone_fit(arrays, attrs, attrs["config_seed"], kind, statistic=statistic, rows=rows)
    ax = plot_response_map(
        np.asarray(arrays["depth_profiles"])[rows], arrays["bin_centres"], arrays["depths"],
        statistic=statistic, phi=fit.phi if fit else None, paper_phi=paper[2],
        title=f"{point.id}: {statistic} of {int(rows.sum())} realisations"
        + (" (mean dominated by a few)" if dominated else ""),
    )  # fmt: skip
    save_figure(ax.figure, png_path)


def light_cone_job(point: SweepPoint, response_path, png_path, json_path) -> None:
    """Averaged light-cone profile figure and its fit (JSON) of one sweep point."""
    from isostatic.plotting.response import plot_light_cone
    from isostatic.workflow.figures import save_figure

    arrays, attrs = read_responses(response_path)
    kind = point_type(point)
    cone = light_cone_fit(arrays, attrs, attrs["config_seed"], kind)
    value = float(point.parameters.get("alpha", point.parameters.get("beta", math.nan)))
    paper = PAPER_VALUES.get((point.family, kind, value), (math.nan,) * 4)
    mean, sem = _mean_profile(arrays["profiles"])
    depth = float(attrs["depth"])
    ax = plot_light_cone(
        arrays["bin_centres"], mean, sem, depth, cone,
        title=f"{point.id}: response at depth {depth:g} diameters",
        paper_phi=paper[2],
    )  # fmt: skip
    save_figure(ax.figure, png_path)
    write_json_atomic(
        json_path,
        {
            "point": point.id,
            "depth": depth,
            "bin_width": attrs["bin_width"],
            "n_realisations": int(np.asarray(arrays["profiles"]).shape[0]),
            "n_failed": attrs["n_failed"],
            "central_window": CENTRAL_WINDOW.get(kind, 0.0),
            "fit": None if cone is None else dataclasses.asdict(cone),
            "paper_phi": paper[2],
            "paper_phi_err": paper[3],
        },
        safe=True,
    )


def angle_table_job(
    points: Sequence[SweepPoint], ensemble_paths, response_paths, csv_path, md_path
) -> list[dict[str, Any]]:
    """The contact-angle vs light-cone table of the sequential and lattice points."""
    rows = [
        angle_table_row(p, e, r)
        for p, e, r in zip(points, ensemble_paths, response_paths, strict=True)
    ]
    write_angle_table(rows, csv_path, md_path)
    return rows


def noise_function_job(
    labelled_paths: Sequence[tuple[str, str | os.PathLike]],
    seed: int,
    n_splits: int,
    png_path,
    json_path,
) -> None:
    """Fig. NoiseFunction: c(N_R) of each store's G_y profiles, one curve each."""
    from isostatic.plotting.response import plot_noise_function
    from isostatic.workflow.figures import save_figure

    curves, record, depth = [], [], None
    for label, path in labelled_paths:
        arrays, attrs = read_responses(path)
        depth = attrs["depth"]
        nf = noise_curve(arrays, seed, label, n_splits=n_splits)
        entry = {
            "label": label,
            "store": str(path),
            "n_realisations_total": int(np.asarray(arrays["profiles"]).shape[0]),
            "skipped": attrs.get("skipped", ""),
        }
        if nf is not None and nf.n_realisations.size:
            curves.append((label, nf))
            entry.update(N_R=nf.n_realisations.tolist(), c_mean=nf.mean.tolist(),
                         c_std=nf.std.tolist())  # fmt: skip
            if nf.n_realisations.size >= 2:
                ok = np.isfinite(nf.mean) & (nf.mean > 0)
                slope = np.polyfit(np.log(nf.n_realisations[ok]), np.log(nf.mean[ok]), 1)[0]
                entry["log_log_slope"] = float(slope)
        record.append(entry)
    ax = plot_noise_function(
        curves, title=f"Noise function of the response at depth {depth:g} diameters"
    )
    save_figure(ax.figure, png_path)
    write_json_atomic(json_path, {"n_splits": n_splits, "curves": record}, safe=True)


def _profile_entry(arrays: Mapping[str, Any], attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Peak, concentration and cluster size of a response store's averaged -G_y (JSON)."""
    r = int(np.asarray(arrays["profiles"]).shape[0])
    entry: dict[str, Any] = {
        "n_realisations": r,
        "n_failed": attrs.get("n_failed"),
        "skipped": attrs.get("skipped", ""),
        "mean_coordination": attrs.get("mean_coordination"),
    }
    if r:
        mean, _ = _mean_profile(arrays["profiles"])
        x = np.asarray(arrays["bin_centres"])
        depth = float(attrs["depth"])
        k = int(np.argmax(-mean))
        total = float(-mean.sum())
        near = float(-mean[np.abs(x) <= depth].sum())
        entry.update(
            peak_x=float(x[k]),
            peak_value=float(-mean[k]),
            fraction_within_one_depth=near / total if total else math.nan,
            mean_cluster_beads=float(np.mean(arrays["cluster_beads"])),
            max_residual=float(np.max(arrays["residual"])),
        )
    return entry


def hard_top_job(
    point: SweepPoint, ceiling_path, floor_path, png_path, json_path, hyperstatic_path=None
) -> None:
    """Fig. HardTopResponse: averaged profiles with a hard ceiling, and with a free top.

    Left panel: the isostatic packs with a hard ceiling and (``hyperstatic_path``) the
    hyperstatic comparison packs with a hard ceiling, each ``-G_y`` normalised to its own
    maximum (the paper's normalisation); right panel: the free top on its own scale (its average
    does not converge and is far larger). The JSON holds, per experiment, the peak position and
    height (unnormalised), the fraction of the line integral within one depth of the forcing
    point, the mean cluster size, the largest residual and the mean coordination Z = 2n/N.
    """
    from isostatic.plotting.response import ProfileCurve, plot_hard_top
    from isostatic.workflow.figures import save_figure

    record: dict[str, Any] = {"point": point.id}
    depth = math.nan

    def curve(label: str, key: str, path) -> ProfileCurve:
        nonlocal depth
        arrays, attrs = read_responses(path)
        depth = float(attrs["depth"])
        entry = _profile_entry(arrays, attrs)
        record[key] = entry
        mean, sem = _mean_profile(arrays["profiles"])
        z = attrs.get("mean_coordination")
        return ProfileCurve(
            label, np.asarray(arrays["bin_centres"]), mean, sem, entry["n_realisations"],
            coordination=float(z) if isinstance(z, (int, float)) else None,
        )  # fmt: skip

    ceiling = [curve("isostatic, hard ceiling", "hard_ceiling", ceiling_path)]
    if hyperstatic_path is not None:
        ceiling.append(
            curve("hyperstatic, hard ceiling", "hyperstatic_hard_ceiling", hyperstatic_path)
        )
    free_top = curve("isostatic, free top", "free_top", floor_path)
    axes = plot_hard_top(
        ceiling, free_top, depth,
        title=f"{point.id}: floor-cut packs, response at depth {depth:g} diameters "
        "(shaded: standard error)",
    )  # fmt: skip
    save_figure(axes[0].figure, png_path)
    write_json_atomic(json_path, record, safe=True)
