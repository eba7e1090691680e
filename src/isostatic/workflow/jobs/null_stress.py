"""The null-stress test (issue 14): stress maps (Fig. HardTopContours), stress ratios at random
locations (Fig. NullStress), the uniform top load of Head et al., and pulling at an angle (Fig.
PullAtAngle). Job bodies of the rules ``null_stress`` and ``pull_at_angle``.

The physics is :mod:`isostatic.observables.stress_maps`, :mod:`isostatic.observables.null_stress`
and :mod:`isostatic.observables.elastic_strip`; this module chooses the realisations, maps one
task per pack (:func:`~isostatic.workflow.tasks.map_tasks`), writes the JSON, the store and the
figures.

Realisations (every random draw from ``derive_rng(config seed, "null_stress", experiment, point
id, pack index)``):

* ``sequential`` (free top, the paper's Fig. NullStress diamonds): unit downward point forces on
  the :mod:`isostatic.forcing` ``"surface"`` beads (the response experiments' rule);
* ``sequential_ceiling`` (Fig. HardTopContours, right): the same packs with a hard ceiling (their
  top surface layer fixed, :func:`~isostatic.floors.cuts.hard_ceiling`), forced at free beads
  within ``forcing_band`` of mid-height;
* ``isotropic_ceiling`` (Fig. HardTopContours left, Fig. NullStress squares): the isotropic packs
  with floor cut and hard ceiling (``ISOTROPIC_PREPARE["ceiling"]``), forced at mid-height; a
  force that is not balanceable on its own (floppy modes) is spread with ``cluster_force``;
* ``uniform`` (Head et al.): every top-surface bead of the sequential packs loaded with the same
  force, total 1, at each angle; bulk stress averaged over the full width, ``uniform_margin``
  inside the floor and top lines;
* ``pull_at_angle``: unit point forces at each angle on the ``"surface"`` beads of the sequential
  point; G_y ``response.depth`` below.

Poisson ratio of the elastic strip: from the moduli JSON of the isotropic point
(``results/moduli/isotropic/<point>.json``, :func:`isostatic.observables.moduli.effective_moduli`
per pack): ``nu = (<K> - <G>) / (<K> + <G>)`` over the packs with status ok (the ratio of the
ensemble moduli, as the paper's Fig. ModulusDecay fits K and G; the mean of the per-pack nu is
recorded beside it). Strip width = the packs' periodic width, height = their floor-to-ceiling
distance, source at mid-height.

Light-cone angle: ``phi`` of the sequential point's light-cone fit JSON
(``results/fits/light_cone/sequential/<point>.json``).

Stress-ratio locations: :func:`~isostatic.observables.null_stress.sample_locations` (at least w +
1 from the source, w from the walls, uniform), in the frame of the forcing point; for the free
top the window is floor line to source height (the pack carries no stress above the source).
The same locations serve every pack of a system; the mean stress there is the average over all
realisations whose walls enclose the location.
For the packs, a location is also dropped when its mean |sigma_yy| is below ``min_sigma_yy_z``
standard errors (bootstrap over packs): far from the source the mean sigma_yy is zero within the
noise of a finite ensemble and the ratios there are noise (the paper leaves such points out of
its figure). eta is the mean of sigma_xx / sigma_yy over the kept locations; its error is the
standard deviation over bootstrap resamples of the packs (same locations). The zero-shear
branches are reported twice: clusters of the scatter at |sigma_xy / sigma_yy| <=
``zero_shear_tol`` (:func:`~isostatic.observables.null_stress.zero_shear_branches`), and the
ratio along the two symmetry lines x = 0 and x = W/2 (every 1 d), where the mean sigma_xy
vanishes by the left-right symmetry of the ensemble.

Stress-map store ``results/null_stress/stress_maps.zarr`` (:func:`write_arrays`):

======================================  ================  ========================================
array                                   shape             meaning
======================================  ================  ========================================
``<system>/x``, ``<system>/y``          (nx,), (ny,)      grid relative to the forcing point
``<system>/sigma``                      (ny, nx, 2, 2)    mean coarse-grained stress (w = w_map),
                                                          compression positive, per unit force
``<system>/count``                      (ny, nx)          realisations averaged at each point
======================================  ================  ========================================

for systems ``isotropic_ceiling``, ``sequential_ceiling`` and ``elastic_strip`` (count: 1 where
evaluated, 0 within w of a wall). Attributes: ``nu``, ``w_map``, point ids, realisation counts.

Why one long module: the stress maps, the null-stress scatter, the uniform load and the pull at an
angle share one job's packs, forcings and elastic-strip reference; each experiment is a section.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
import time
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.floors.cuts import hard_ceiling
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.elastic_strip import elastic_strip
from isostatic.observables.null_stress import (
    fit_null_stress,
    sample_locations,
    stress_ratio_sample,
    stress_ratios,
    zero_shear_branches,
)
from isostatic.observables.realisations import common_x_range
from isostatic.observables.stress_maps import (
    StressSum,
    angle_profiles,
    cone_height_ratio,
    constant_chi2,
    mid_height_beads,
    pack_walls,
    realisation_forces,
    relative_grid,
    relative_stress_sum,
    side_peaks,
    smooth_profile,
    uniform_bulk_stress,
    uniform_top_load,
)
from isostatic.seeding import derive_rng
from isostatic.workflow.config import (
    SweepPoint,
    default_sequential_point,
    point_by_id,
    sweep_points,
    validate_config,
)
from isostatic.workflow.jsonfile import write_json_atomic
from isostatic.workflow.logs import job_logger
from isostatic.workflow.stores import read_ensemble, write_arrays
from isostatic.workflow.tasks import map_tasks

__all__ = [
    "PAPER",
    "NullStressSettings",
    "choose_points",
    "run_null_stress_job",
    "run_pull_at_angle_job",
]

STORE_SCHEMA = "isostatic.null_stress_maps"

#: The paper's numbers (Sec. V, Fig. NullStress caption; Fig. PullAtAngle; Fig. ModulusDecay).
PAPER = {
    "null_stress_realisations_sequential": 12474,
    "stress_map_realisations_isotropic": 15254,
    "pull_at_angle_realisations": 4500,
    "sequential_ratio_variation": 0.25,
    "isotropic_zero_shear_branches": [0.4, 10.0],
    "nu_isotropic_N500": 0.9,
    "uniform_load_constant_up_to_shear_ratio": 0.3,
    "pull_at_angle": "cone positions do not move with theta, only their relative heights",
}


@dataclasses.dataclass(frozen=True)
class NullStressSettings:
    """The ``null_stress`` config section (schema descriptions in
    :mod:`isostatic.workflow.config`)."""

    packs: int | None = None
    forcings_per_pack: int = 10
    angles: tuple[float, ...] = (0.0, 15.0, 30.0, 45.0, 60.0)
    w_map: float = 1.0
    w_ratio: float = 4.0
    n_locations: int = 300
    grid_spacing: float = 0.5
    forcing_band: float = 1.0
    load_width: float = 0.5
    min_sigma_yy_fraction: float = 0.01
    branch_min_sigma_yy_fraction: float = 0.001
    zero_shear_tol: float = 0.05
    uniform_margin: float = 4.0
    bootstrap: int = 200
    min_sigma_yy_z: float = 3.0
    peak_smoothing: float = 1.0
    peak_window: float = 1.0

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> NullStressSettings:
        c = dict(config["null_stress"])
        for key in ("enabled", "sequential_point", "isotropic_point"):
            c.pop(key, None)
        c["angles"] = tuple(float(a) for a in c["angles"])
        return cls(**c)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["angles"] = list(self.angles)
        return d


def choose_points(config: Mapping[str, Any]) -> tuple[SweepPoint | None, SweepPoint | None]:
    """(sequential point, isotropic point) of the experiments; None where the sweep has none.

    ``null_stress.sequential_point`` / ``isotropic_point`` name them; null: the sequential
    bidisperse alpha 1.4 point (else the first sequential point) and the isotropic point with
    n_beads nearest 500 (the paper's N = 500; ties: the smaller).
    """
    config = validate_config(config)
    c = config["null_stress"]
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
        key = lambda p: (abs(p.parameters["n_beads"] - 500), p.parameters["n_beads"])  # noqa: E731
        i = min(iso, key=key) if iso else None
    for point, family in ((s, "sequential"), (i, "isotropic")):
        if point is not None and point.family != family:
            raise ValueError(f"null_stress.{family}_point = {point.id!r}: not a {family} point")
    return s, i


# ------------------------------------------------------------------------------ inputs
def _networks(path, packs: int | None) -> list[ContactNetwork]:
    import warnings

    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*snakemake_timestamp.*")
        nets = read_ensemble(path)
    return nets if packs is None else nets[:packs]


def poisson_ratio(moduli_json: str | os.PathLike) -> dict[str, Any]:
    """nu of the isotropic packs from a moduli JSON (module docstring)."""
    with open(moduli_json) as fh:
        data = json.load(fh)
    ok = [r for r in data["packs"] if r.get("status") == "ok"]
    if not ok:
        raise IsostaticError(f"{moduli_json}: no pack with status ok; no Poisson ratio")
    k = np.array([r["K"] for r in ok], dtype=np.float64)
    g = np.array([r["G"] for r in ok], dtype=np.float64)
    nus = np.array([r["nu"] for r in ok], dtype=np.float64)
    nu = float((k.mean() - g.mean()) / (k.mean() + g.mean()))
    return {
        "value": nu,
        "mean_of_pack_nu": float(nus.mean()),
        "pack_nu_stderr": float(nus.std(ddof=1) / math.sqrt(nus.size)) if nus.size > 1 else None,
        "K_mean": float(k.mean()),
        "G_mean": float(g.mean()),
        "n_packs": len(ok),
        "source": str(moduli_json),
        "rule": "(<K> - <G>) / (<K> + <G>) over packs with status ok",
    }


def light_cone_phi(fit_json: str | os.PathLike) -> dict[str, Any]:
    """phi (degrees) of a light-cone fit JSON and tan(phi) with its propagated error."""
    with open(fit_json) as fh:
        data = json.load(fh)
    fit = data.get("fit")
    if not fit or fit.get("phi") is None:
        raise IsostaticError(f"{fit_json}: no light-cone fit")
    phi, err = float(fit["phi"]), float(fit["phi_error"])
    t = math.tan(math.radians(phi))
    return {
        "phi": phi,
        "phi_error": err,
        "status": fit.get("status"),
        "tan_phi": t,
        "tan_phi_error": math.radians(err) * (1.0 + t * t),
        "source": str(fit_json),
    }


# ------------------------------------------------------------------------------ per-pack tasks
def _choose(network, beads_all, n, seed, experiment, point_id, pack_index):
    rng = derive_rng(seed, "null_stress", experiment, point_id, int(pack_index))
    return choose_forcings(beads_all, n, rng)


def _stress_task(
    network: ContactNetwork,
    beads: np.ndarray,
    point_sets: Sequence[tuple[np.ndarray, float]],
    uniform_angles: Sequence[float],
    uniform_margin: float,
) -> dict[str, Any]:
    """One pack: forces of the point forces on ``beads``; a StressSum per (points, radius);
    the bulk stress of each uniform load (empty ``uniform_angles``: none)."""
    start = time.process_time()
    out: dict[str, Any] = {"failures": [], "sums": None, "uniform": None}
    try:
        solver = ForceSolver(network)
    except IsostaticError as exc:
        out["failures"] = [(-1, f"factorisation: {type(exc).__name__}: {exc}")]
        return out
    if len(beads):
        rf = realisation_forces(network, beads, 0.0, solver=solver)
        out["failures"] = list(rf.failures)
        out["n"] = int(rf.beads.size)
        out["cluster_beads"] = rf.cluster_beads.tolist()
        walls = pack_walls(network)
        out["sums"] = [
            relative_stress_sum(network, rf.forces, rf.origins, pts, w, walls=walls)
            for pts, w in point_sets
        ]
    if uniform_angles:
        loads = np.stack([uniform_top_load(network, a)[0] for a in uniform_angles])
        try:
            f = solver.solve(loads).forces
            out["uniform"] = uniform_bulk_stress(network, f, margin=uniform_margin)
        except IsostaticError as exc:
            out["failures"].append((-1, f"uniform load: {type(exc).__name__}: {exc}"))
    out["seconds"] = time.process_time() - start
    return out


def _pull_task(network, beads, angles, rs: ResponseSettings, x_range) -> dict[str, Any]:
    """One pack: G profiles at every angle (sums over the pack's realisations of G_y)."""
    try:
        prof = angle_profiles(
            network,
            beads,
            angles,
            depth=rs.depth,
            bin_width=rs.bin_width,
            strip_height=rs.strip_height,
            x_range=x_range,
        )
    except IsostaticError as exc:
        return {"error": f"{type(exc).__name__}: {exc}"}
    return {
        "sum": prof[..., 1].sum(axis=1),
        "sumsq": (prof[..., 1] ** 2).sum(axis=1),
        "n": int(prof.shape[1]),
    }


# ------------------------------------------------------------------------------ helpers
def _sum(parts: Sequence[StressSum | None]) -> StressSum:
    parts = [p for p in parts if p is not None]
    total = parts[0]
    for p in parts[1:]:
        total = total + p
    return total


def _bootstrap_means(per_pack: Sequence[StressSum], n_boot: int, rng) -> np.ndarray:
    """Pooled mean stress of ``n_boot`` resamples of the packs, shape (B, P, 2, 2)."""
    totals = np.stack([p.total for p in per_pack])
    counts = np.stack([p.count for p in per_pack])
    out = np.empty((n_boot, *totals.shape[1:]))
    for b in range(n_boot):
        rows = rng.integers(0, len(per_pack), len(per_pack))
        c = counts[rows].sum(axis=0)
        with np.errstate(invalid="ignore", divide="ignore"):
            out[b] = totals[rows].sum(axis=0) / np.where(c > 0, c, np.nan)[:, None, None]
    return out


def _ratio_block(
    points: np.ndarray,
    sigma: np.ndarray,
    s: NullStressSettings,
    *,
    boot: np.ndarray | None = None,
    source: tuple[float, float] = (0.0, 0.0),
) -> dict[str, Any]:
    """Ratios, the eta fit, the zero-shear branches and the scatter of one system.

    ``boot`` (B, P, 2, 2): bootstrap means over packs; then locations whose |sigma_yy| is below
    ``min_sigma_yy_z`` standard errors are dropped as well (before the fraction rule), and eta's
    standard error is also taken over the resamples (same locations).
    """
    finite = np.all(np.isfinite(sigma.reshape(sigma.shape[0], -1)), axis=1)
    se_yy = None
    if boot is not None:
        se_yy = np.nanstd(boot[:, :, 1, 1], axis=0, ddof=1)
        finite &= np.abs(sigma[:, 1, 1]) >= s.min_sigma_yy_z * se_yy
    pts, sig = points[finite], sigma[finite]
    rxx, rxy, keep = stress_ratios(sig, s.min_sigma_yy_fraction)
    bxx, bxy, _ = stress_ratios(sig, s.branch_min_sigma_yy_fraction)
    fit = fit_null_stress(rxx, rxy) if rxx.size >= 3 and np.ptp(rxy) > 0 else None
    dist = np.hypot(pts[keep, 0] - source[0], pts[keep, 1] - source[1])
    near_far = None
    if rxx.size >= 3:
        from scipy.stats import spearmanr

        rho = spearmanr(dist, rxx)
        near_far = {
            "spearman_rho_ratio_xx_vs_distance": float(rho.statistic),
            "p_value": float(rho.pvalue),
        }
    out = {
        "n_locations": int(points.shape[0]),
        "n_kept": int(keep.sum()),
        "n_dropped_noise": int(points.shape[0] - finite.sum()),
        "n_dropped_small_sigma_yy": int((~keep).sum()),
        "fit": None if fit is None else fit.as_dict(),
        "median_ratio_xx": float(np.median(rxx)) if rxx.size else None,
        "zero_shear_branches": [
            dataclasses.asdict(b) for b in zero_shear_branches(bxx, bxy, s.zero_shear_tol)
        ],
        "ratio_vs_distance": near_far,
        "points": pts[keep],
        "ratio_xx": rxx,
        "ratio_xy": rxy,
    }
    if boot is not None and fit is not None:
        idx = np.flatnonzero(finite)[keep]
        b_sig = boot[:, idx]
        etas = np.nanmean(b_sig[:, :, 0, 0] / b_sig[:, :, 1, 1], axis=1)
        etas = etas[np.isfinite(etas)]
        out["eta_bootstrap_stderr"] = float(etas.std(ddof=1)) if etas.size > 1 else None
        out["n_bootstrap"] = int(etas.size)
    return out


def _symmetry_lines(width: float, y_range: tuple[float, float], w: float) -> np.ndarray:
    """Points every 1 d on x = 0 and x = width / 2 inside ``y_range`` shrunk by w, at least
    w + 1 from the source (the sampling rule of the scatter), shape (m, 2)."""
    ys = np.arange(np.ceil(y_range[0] + w), np.floor(y_range[1] - w) + 0.5, 1.0)
    axis = ys[np.abs(ys) >= w + 1.0]
    return np.concatenate(
        [
            np.column_stack([np.zeros_like(axis), axis]),
            np.column_stack([np.full_like(ys, 0.5 * width), ys]),
        ]
    )


def _line_ratios(points: np.ndarray, sigma: np.ndarray, se_yy: np.ndarray | None, z: float):
    """sigma_xx / sigma_yy along one symmetry line (where the mean sigma_xy vanishes)."""
    ok = np.isfinite(sigma[:, 1, 1]) & (sigma[:, 1, 1] != 0)
    if se_yy is not None:
        ok &= np.abs(sigma[:, 1, 1]) >= z * se_yy
    r = sigma[ok, 0, 0] / sigma[ok, 1, 1]
    return {
        "y": points[ok, 1],
        "ratio_xx": r,
        "ratio_xy": sigma[ok, 0, 1] / sigma[ok, 1, 1],
        "median_ratio_xx": float(np.median(r)) if r.size else None,
        "n": int(r.size),
    }


def _walls_of(networks):
    return np.array([pack_walls(n) for n in networks])


# ------------------------------------------------------------------------------ null_stress job
def run_null_stress_job(
    sequential_point: SweepPoint,
    isotropic_point: SweepPoint,
    sequential_store: str | os.PathLike,
    isotropic_store: str | os.PathLike,
    moduli_json: str | os.PathLike,
    light_cone_json: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike],
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Body of the rule ``null_stress``: stress maps, stress ratios, uniform load.

    ``outputs`` has keys ``json``, ``store``, ``figure`` (Fig. NullStress with the uniform-load
    panel) and ``maps_figure`` (Fig. HardTopContours). Returns the JSON record.
    """
    from isostatic import __version__

    s = settings
    with job_logger(log_path) as logger:
        t0 = time.process_time()
        nu = poisson_ratio(moduli_json)
        cone = light_cone_phi(light_cone_json)
        logger.info(
            "nu = %.4f (%s); phi = %.2f +- %.2f",
            nu["value"],
            moduli_json,
            cone["phi"],
            cone["phi_error"],
        )
        seq = _networks(sequential_store, s.packs)
        iso_raw = _networks(isotropic_store, s.packs)
        iso, iso_index = [], []
        for i, net in enumerate(iso_raw):
            try:
                iso.append(ISOTROPIC_PREPARE["ceiling"](net))
                iso_index.append(i)
            except IsostaticError as exc:
                logger.warning("isotropic pack %d: no floor and ceiling: %s", i, exc)
        seq_ceiling = [hard_ceiling(n) for n in seq]
        if not (seq and iso):
            raise IsostaticError("null_stress needs sequential and isotropic packs")

        # Forcing beads (cheap; chosen here so that the sampling windows follow them).
        free_rule = dataclasses.replace(response, forcings=s.forcings_per_pack, rule="surface")
        b_free = [
            _choose(
                n,
                forcing_candidates(n, free_rule),
                s.forcings_per_pack,
                seed,
                "free",
                sequential_point.id,
                i,
            )
            for i, n in enumerate(seq)
        ]
        b_seqc = [
            _choose(
                n,
                mid_height_beads(n, s.forcing_band),
                s.forcings_per_pack,
                seed,
                "sequential_ceiling",
                sequential_point.id,
                i,
            )
            for i, n in enumerate(seq_ceiling)
        ]
        b_iso = [
            _choose(
                n,
                mid_height_beads(n, s.forcing_band),
                s.forcings_per_pack,
                seed,
                "isotropic_ceiling",
                isotropic_point.id,
                i,
            )
            for i, n in zip(iso_index, iso, strict=True)
        ]

        # Geometry: widths, walls, windows relative to the source.
        w_seq = float(min(n.box[0] for n in seq))
        w_iso = float(min(n.box[0] for n in iso))
        walls_seq = _walls_of(seq)
        walls_seqc = _walls_of(seq_ceiling)
        walls_iso = _walls_of(iso)
        src_free = np.concatenate(
            [
                n.positions[b, 1] - walls_seq[i, 0]
                for i, (n, b) in enumerate(zip(seq, b_free, strict=True))
            ]
        )
        depth_free = float(np.median(src_free))  # source height above the floor line
        h_seqc = float(np.median(walls_seqc[:, 1] - walls_seqc[:, 0]))
        h_iso = float(np.median(walls_iso[:, 1] - walls_iso[:, 0]))
        logger.info(
            "widths %.3f / %.3f; free-top source %.3f above floor; heights %.3f / %.3f",
            w_seq,
            w_iso,
            depth_free,
            h_seqc,
            h_iso,
        )

        xs_s, ys_s, grid_s = relative_grid(
            (-w_seq / 2, w_seq / 2), (-h_seqc / 2, h_seqc / 2), s.grid_spacing
        )
        xs_i, ys_i, grid_i = relative_grid(
            (-w_iso / 2, w_iso / 2), (-h_iso / 2, h_iso / 2), s.grid_spacing
        )
        loc_free = sample_locations(
            derive_rng(seed, "null_stress", "locations", "sequential"),
            s.n_locations,
            x_range=(-w_seq / 2, w_seq / 2),
            y_range=(-depth_free, 0.0),
            coarse_graining_radius=s.w_ratio,
            period=w_seq,
        )
        loc_iso = sample_locations(
            derive_rng(seed, "null_stress", "locations", "isotropic_ceiling"),
            s.n_locations,
            x_range=(-w_iso / 2, w_iso / 2),
            y_range=(-h_iso / 2, h_iso / 2),
            coarse_graining_radius=s.w_ratio,
            period=w_iso,
        )
        # Symmetry lines x = 0 and x = W/2 (the mean sigma_xy vanishes there): the zero-shear
        # branches measured directly, every 1 d within the sampling rule's window.
        lines_free = _symmetry_lines(w_seq, (-depth_free, 0.0), s.w_ratio)
        lines_iso = _symmetry_lines(w_iso, (-h_iso / 2, h_iso / 2), s.w_ratio)

        args = (
            [
                (n, b, [(loc_free, s.w_ratio), (lines_free, s.w_ratio)], s.angles, s.uniform_margin)
                for n, b in zip(seq, b_free, strict=True)
            ]
            + [
                (n, b, [(grid_s, s.w_map)], (), 0.0)
                for n, b in zip(seq_ceiling, b_seqc, strict=True)
            ]
            + [
                (n, b, [(grid_i, s.w_map), (loc_iso, s.w_ratio), (lines_iso, s.w_ratio)], (), 0.0)
                for n, b in zip(iso, b_iso, strict=True)
            ]
        )
        results = map_tasks(
            _stress_task,
            args,
            threads=threads,
            scheduler=scheduler,
            logger=logger,
            label="null_stress pack",
        )
        r_free = results[: len(seq)]
        r_seqc = results[len(seq) : 2 * len(seq)]
        r_iso = results[2 * len(seq) :]
        failures = {
            name: [f for r in rs for f in r["failures"]]
            for name, rs in (
                ("sequential", r_free),
                ("sequential_ceiling", r_seqc),
                ("isotropic_ceiling", r_iso),
            )
        }
        for name, fl in failures.items():
            if fl:
                logger.warning("%s: %d failed realisations, e.g. %s", name, len(fl), fl[:2])

        def realisations(rs):
            return int(sum(r.get("n", 0) for r in rs))

        free_packs = [r["sums"][0] for r in r_free if r["sums"] is not None]
        iso_ratio_packs = [r["sums"][1] for r in r_iso if r["sums"] is not None]
        map_seqc = _sum([r["sums"][0] for r in r_seqc if r["sums"] is not None])
        map_iso = _sum([r["sums"][0] for r in r_iso if r["sums"] is not None])
        free_sum = _sum(free_packs)
        iso_sum = _sum(iso_ratio_packs)

        # Elastic strip at the measured nu, the isotropic packs' geometry.
        strip = elastic_strip(nu["value"], w_iso, h_iso, s.load_width)
        inner = np.abs(grid_i[:, 1]) <= h_iso / 2 - s.w_map
        strip_map = np.full((grid_i.shape[0], 2, 2), np.nan)
        strip_map[inner] = strip.averaged_stress(grid_i[inner], s.w_map)
        strip_sample = stress_ratio_sample(
            lambda p: strip.averaged_stress(p, s.w_ratio),
            derive_rng(seed, "null_stress", "locations", "elastic_strip"),
            s.n_locations,
            x_range=(-w_iso / 2, w_iso / 2),
            y_range=(-h_iso / 2, h_iso / 2),
            coarse_graining_radius=s.w_ratio,
            period=w_iso,
            min_sigma_yy_fraction=s.min_sigma_yy_fraction,
        )

        rng_b = derive_rng(seed, "null_stress", "bootstrap")
        free_lines = [r["sums"][1] for r in r_free if r["sums"] is not None]
        iso_lines = [r["sums"][2] for r in r_iso if r["sums"] is not None]
        boot_free = _bootstrap_means(free_packs, s.bootstrap, rng_b)
        boot_iso = _bootstrap_means(iso_ratio_packs, s.bootstrap, rng_b)
        seq_block = _ratio_block(loc_free, free_sum.mean, s, boot=boot_free)
        iso_block = _ratio_block(loc_iso, iso_sum.mean, s, boot=boot_iso)
        strip_block = _ratio_block(strip_sample.points, strip_sample.sigma, s)
        for block, per_pack, pts, stress in (
            (seq_block, free_lines, lines_free, None),
            (iso_block, iso_lines, lines_iso, None),
            (strip_block, None, lines_iso, lambda p: strip.averaged_stress(p, s.w_ratio)),
        ):
            if per_pack is not None:
                mean = _sum(per_pack).mean
                se = np.nanstd(
                    _bootstrap_means(per_pack, s.bootstrap, rng_b)[:, :, 1, 1], axis=0, ddof=1
                )
            else:
                mean, se = stress(pts), None
            on_axis = np.abs(pts[:, 0]) < 1e-12
            block["symmetry_lines"] = {
                "x = 0": _line_ratios(
                    pts[on_axis],
                    mean[on_axis],
                    None if se is None else se[on_axis],
                    s.min_sigma_yy_z,
                ),
                "x = W/2": _line_ratios(
                    pts[~on_axis],
                    mean[~on_axis],
                    None if se is None else se[~on_axis],
                    s.min_sigma_yy_z,
                ),
            }

        # sqrt(eta) against tan(phi).
        comparison = None
        if seq_block["fit"] is not None and seq_block["fit"]["eta"] > 0:
            eta = seq_block["fit"]["eta"]
            se = seq_block.get("eta_bootstrap_stderr") or seq_block["fit"]["eta_stderr"]
            root = math.sqrt(eta)
            root_se = se / (2.0 * root)
            err = math.hypot(root_se, cone["tan_phi_error"])
            comparison = {
                "sqrt_eta": root,
                "sqrt_eta_stderr": root_se,
                "tan_phi": cone["tan_phi"],
                "tan_phi_error": cone["tan_phi_error"],
                "difference": root - cone["tan_phi"],
                "z": (root - cone["tan_phi"]) / err if err > 0 else math.nan,
                "phi_from_eta": math.degrees(math.atan(root)),
                "phi_measured": cone["phi"],
                "eta_from_phi": cone["tan_phi"] ** 2,
                "note": "sqrt_eta_stderr from the bootstrap over packs of the mean ratio",
            }

        # Uniform load (Head et al.).
        uni = np.stack([r["uniform"] for r in r_free if r["uniform"] is not None])  # (P, A, 2, 2)
        uni_mean = uni.mean(axis=0)
        uni_se = uni.std(axis=0, ddof=1) / math.sqrt(uni.shape[0]) if uni.shape[0] > 1 else None
        # Ratio of the pack-mean stresses, its error from resampling packs (a per-pack ratio is
        # ruled by the packs whose bulk sigma_yy happens to be small).
        rng_u = derive_rng(seed, "null_stress", "bootstrap_uniform")
        boot_u = np.stack(
            [
                uni[rng_u.integers(0, uni.shape[0], uni.shape[0])].mean(axis=0)
                for _ in range(s.bootstrap)
            ]
        )
        boot_ratio = boot_u[:, :, 0, 0] / boot_u[:, :, 1, 1]
        pack_ratio = uni[:, :, 0, 0] / uni[:, :, 1, 1]
        uniform_rows = []
        for a_i, angle in enumerate(s.angles):
            m = uni_mean[a_i]
            uniform_rows.append(
                {
                    "angle": float(angle),
                    "ratio_xx": float(m[0, 0] / m[1, 1]),
                    "ratio_xx_stderr": float(boot_ratio[:, a_i].std(ddof=1)),
                    "pack_ratio_xx_median": float(np.median(pack_ratio[:, a_i])),
                    "ratio_xy": float(m[0, 1] / m[1, 1]),
                    "expected_ratio_xy": -math.tan(math.radians(angle)),
                    "sigma": m,
                    "sigma_stderr": None if uni_se is None else uni_se[a_i],
                }
            )
        # Elastic strip, uniform load: the uniform mode (load_width >> width) gives the
        # vertical part (sigma_xx / sigma_yy = nu); a uniform tangential load on the same strip
        # adds only sigma_xy (u_x linear in y, u_xx = u_yy = 0), split between the two halves in
        # the same proportion as the vertical load (equal halves), so sigma_xy / sigma_yy =
        # -tan(theta) exactly, whatever nu.
        wide = elastic_strip(nu["value"], w_iso, h_iso, load_width=100.0 * w_iso, modes=0)
        bulk = np.array([[0.0, -h_iso / 4]])
        sv = wide.stress(bulk)[0]
        strip_uniform = [
            {
                "angle": float(a),
                "ratio_xx": float(sv[0, 0] / sv[1, 1]),
                "ratio_xy": -math.tan(math.radians(a)),
            }
            for a in s.angles
        ]
        eta_uniform = np.array([r["ratio_xx"] for r in uniform_rows])

        record = {
            "sequential_point": sequential_point.id,
            "isotropic_point": isotropic_point.id,
            "settings": s.to_dict(),
            "response": {
                "surface_band": response.surface_band,
                "floor_margin": response.floor_margin,
                "depth": response.depth,
            },
            "config_seed": int(seed),
            "nu": nu,
            "light_cone": cone,
            "geometry": {
                "sequential_width": w_seq,
                "sequential_source_above_floor": depth_free,
                "sequential_ceiling_height": h_seqc,
                "isotropic_width": w_iso,
                "isotropic_height": h_iso,
                "elastic_strip_modes": strip.modes,
                "sampling_rule": "uniform; >= w + 1 from the source (minimum image in x), >= w "
                "from floor and ceiling (free top: from the source height); |sigma_yy| >= "
                "min_sigma_yy_fraction * max |sigma_yy|",
            },
            "realisations": {
                "sequential": realisations(r_free),
                "sequential_ceiling": realisations(r_seqc),
                "isotropic_ceiling": realisations(r_iso),
                "sequential_packs": len(seq),
                "isotropic_packs": len(iso),
                "failed": {k: len(v) for k, v in failures.items()},
                "failure_examples": {k: v[:3] for k, v in failures.items()},
                "isotropic_cluster_beads_max": max(
                    (max(r.get("cluster_beads") or [1]) for r in r_iso), default=1
                ),
            },
            "sequential": seq_block,
            "isotropic_ceiling": iso_block,
            "elastic_strip": strip_block,
            "sqrt_eta_vs_tan_phi": comparison,
            "uniform_load": {
                "sequential": uniform_rows,
                "sequential_ratio_xx_range": [float(eta_uniform.min()), float(eta_uniform.max())],
                "elastic_strip": strip_uniform,
                "bulk_margin": s.uniform_margin,
                "packs": int(uni.shape[0]),
            },
            "paper": PAPER,
            "package_version": __version__,
        }

        # Store of the maps.
        def grid(sum_: StressSum, xs, ys):
            return (sum_.mean.reshape(len(ys), len(xs), 2, 2), sum_.count.reshape(len(ys), len(xs)))

        sig_i, cnt_i = grid(map_iso, xs_i, ys_i)
        sig_s, cnt_s = grid(map_seqc, xs_s, ys_s)
        arrays = {
            "isotropic_ceiling/x": xs_i,
            "isotropic_ceiling/y": ys_i,
            "isotropic_ceiling/sigma": sig_i,
            "isotropic_ceiling/count": cnt_i,
            "sequential_ceiling/x": xs_s,
            "sequential_ceiling/y": ys_s,
            "sequential_ceiling/sigma": sig_s,
            "sequential_ceiling/count": cnt_s,
            "elastic_strip/x": xs_i,
            "elastic_strip/y": ys_i,
            "elastic_strip/sigma": strip_map.reshape(len(ys_i), len(xs_i), 2, 2),
            "elastic_strip/count": inner.astype(np.int64).reshape(len(ys_i), len(xs_i)),
        }
        store_attrs = {
            "sequential_point": sequential_point.id,
            "isotropic_point": isotropic_point.id,
            "nu": nu["value"],
            "w_map": s.w_map,
            "grid_spacing": s.grid_spacing,
            "forcing_band": s.forcing_band,
            "load_width": s.load_width,
            "realisations": {
                "sequential_ceiling": realisations(r_seqc),
                "isotropic_ceiling": realisations(r_iso),
            },
            "units": {
                "length": "mean bead diameter",
                "stress": "force per length per unit applied force, compression positive",
            },
        }
        write_arrays(outputs["store"], arrays, store_attrs, overwrite=True, schema=STORE_SCHEMA)
        record["stress_maps"] = {
            "store": str(outputs["store"]),
            "summary": _map_summary(
                {
                    "isotropic_ceiling": (xs_i, ys_i, sig_i),
                    "sequential_ceiling": (xs_s, ys_s, sig_s),
                    "elastic_strip": (xs_i, ys_i, arrays["elastic_strip/sigma"]),
                }
            ),
        }
        record["seconds_cpu_main"] = round(time.process_time() - t0, 3)
        record["seconds_cpu_tasks"] = round(sum(r.get("seconds", 0.0) for r in results), 3)
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        logger.info("wrote %s", outputs["json"])
        _null_stress_figures(record, arrays, outputs)
        logger.info("figures %s, %s", outputs["figure"], outputs["maps_figure"])
        return record


def _map_summary(maps: Mapping[str, tuple]) -> dict[str, Any]:
    """Where sigma_yy peaks on the row 5 d below the source, and its value on the axis: a
    single central maximum (elastic-like) or two side peaks (light cones)."""
    out = {}
    for name, (xs, ys, sig) in maps.items():
        iy = int(np.argmin(np.abs(ys + 5.0)))
        row = sig[iy, :, 1, 1]
        if not np.any(np.isfinite(row)):
            continue
        k = int(np.nanargmax(row))
        centre = int(np.argmin(np.abs(xs)))
        out[name] = {
            "y": float(ys[iy]),
            "x_of_max": float(xs[k]),
            "max_sigma_yy": float(row[k]),
            "sigma_yy_on_axis": float(row[centre]),
            "x_peaks_either_side": list(side_peaks(np.nan_to_num(row), xs)),
        }
    return out


def _null_stress_figures(record, arrays, outputs) -> None:
    from isostatic.plotting.null_stress import plot_null_stress, plot_stress_maps
    from isostatic.workflow.figures import save_figure

    maps = {
        name: (arrays[f"{name}/x"], arrays[f"{name}/y"], arrays[f"{name}/sigma"][..., 1, 1])
        for name in ("isotropic_ceiling", "sequential_ceiling", "elastic_strip")
    }
    n = record["realisations"]
    titles = {
        "isotropic_ceiling": f"isotropic + ceiling ({n['isotropic_ceiling']} realisations)",
        "sequential_ceiling": f"sequential + ceiling ({n['sequential_ceiling']} realisations)",
        "elastic_strip": f"elastic strip, nu = {record['nu']['value']:.2f}",
    }
    axes = plot_stress_maps(maps, titles=titles)
    save_figure(axes.flat[0].figure, outputs["maps_figure"])
    axes = plot_null_stress(record)
    save_figure(axes.flat[0].figure, outputs["figure"])


# ------------------------------------------------------------------------------ pull at angle
def run_pull_at_angle_job(
    point: SweepPoint,
    ensemble_store: str | os.PathLike,
    outputs: Mapping[str, str | os.PathLike],
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    threads: int = 1,
    log_path: str | os.PathLike | None = None,
    scheduler: str | None = None,
) -> dict[str, Any]:
    """Body of the rule ``pull_at_angle`` (Fig. PullAtAngle).

    Unit point forces at each of ``settings.angles`` on the same ``"surface"`` beads of every
    pack; G_y ``response.depth`` below. The two cone positions at each angle are the maxima of
    |mean G_y| on either side of the source after a Gaussian running mean of standard deviation
    ``settings.peak_smoothing``, outside ``|x| <= settings.peak_window`` (the forced bead's near
    field) (:func:`~isostatic.observables.stress_maps.side_peaks`);
    their uncertainties and covariances across angles come from ``settings.bootstrap`` resamples
    of the packs (all angles resampled together: the estimates share packs and beads). The test
    of Fig. PullAtAngle: ``chi^2`` of each cone's positions against one constant with the full
    bootstrap covariance (:func:`~isostatic.observables.stress_maps.constant_chi2`), dof = A - 1.
    ``outputs``: ``json`` and ``figure``.
    """
    from isostatic import __version__

    s = settings
    with job_logger(log_path) as logger:
        t0 = time.process_time()
        nets = _networks(ensemble_store, s.packs)
        rule = dataclasses.replace(response, forcings=s.forcings_per_pack, rule="surface")
        x_range = common_x_range(nets, response.bin_width)
        beads = [
            _choose(
                n,
                forcing_candidates(n, rule),
                s.forcings_per_pack,
                seed,
                "pull_at_angle",
                point.id,
                i,
            )
            for i, n in enumerate(nets)
        ]
        args = [
            (n, b, s.angles, response, x_range) for n, b in zip(nets, beads, strict=True) if len(b)
        ]
        res = map_tasks(
            _pull_task,
            args,
            threads=threads,
            scheduler=scheduler,
            logger=logger,
            label="pull_at_angle pack",
        )
        bad = [r["error"] for r in res if "error" in r]
        good = [r for r in res if "error" not in r]
        if not good:
            raise IsostaticError(f"pull_at_angle: every pack failed, e.g. {bad[:2]}")
        sums = np.stack([r["sum"] for r in good])  # (P, A, nbins)
        sumsq = np.stack([r["sumsq"] for r in good])
        counts = np.array([r["n"] for r in good], dtype=np.float64)
        nbins = sums.shape[-1]
        edges = np.linspace(x_range[0], x_range[1], nbins + 1)
        x = 0.5 * (edges[:-1] + edges[1:])
        n_tot = counts.sum()
        mean = sums.sum(axis=0) / n_tot
        sem = np.sqrt(np.clip(sumsq.sum(axis=0) / n_tot - mean**2, 0, None) / max(n_tot - 1, 1))
        n_angles = len(s.angles)
        peaks = np.array(
            [
                side_peaks(mean[a], x, s.peak_window, smoothing=s.peak_smoothing)
                for a in range(n_angles)
            ]
        )  # (A, 2)
        rng = derive_rng(seed, "null_stress", "pull_at_angle_bootstrap", point.id)
        boot = np.empty((s.bootstrap, n_angles, 2))
        for b in range(s.bootstrap):
            rows = rng.integers(0, len(good), len(good))
            m = sums[rows].sum(axis=0) / counts[rows].sum()
            boot[b] = [
                side_peaks(m[a], x, s.peak_window, smoothing=s.peak_smoothing)
                for a in range(n_angles)
            ]
        err = boot.std(axis=0, ddof=1)
        # Relative cone heights: the smoothed profiles read at the theta = 0 cone positions,
        # against the null-stress prediction with c from those positions.
        x0 = peaks[0]
        c0 = 0.5 * (abs(x0[0]) + x0[1]) / response.depth

        def heights(m):
            sm = [smooth_profile(m[a], x, s.peak_smoothing) for a in range(n_angles)]
            return np.array([np.interp(x0[0], x, p) / np.interp(x0[1], x, p) for p in sm])

        ratio = heights(mean)
        ratio_boot = np.array(
            [
                heights(sums[r].sum(axis=0) / counts[r].sum())
                for r in (rng.integers(0, len(good), len(good)) for _ in range(s.bootstrap))
            ]
        )
        ratio_err = ratio_boot.std(axis=0, ddof=1)
        rows = []
        for a, angle in enumerate(s.angles):
            rows.append(
                {
                    "angle": float(angle),
                    "x_left": float(peaks[a, 0]),
                    "x_left_error": float(err[a, 0]),
                    "x_right": float(peaks[a, 1]),
                    "x_right_error": float(err[a, 1]),
                    "G_y_left": float(np.interp(peaks[a, 0], x, mean[a])),
                    "G_y_right": float(np.interp(peaks[a, 1], x, mean[a])),
                    "height_ratio_left_right": float(ratio[a]),
                    "height_ratio_error": float(ratio_err[a]),
                    "height_ratio_null_stress": cone_height_ratio(angle, c0),
                }
            )
        tests = {}
        for side, name in ((0, "left"), (1, "right")):
            cov = np.cov(boot[:, :, side], rowvar=False, ddof=1)
            # A peak that sits on the same bin in every resample has zero variance: the bin
            # quantisation (h^2 / 12) is the floor of any position error.
            cov = cov + np.eye(n_angles) * (response.bin_width**2 / 12.0)
            t = constant_chi2(peaks[:, side], cov)
            tests[name] = dataclasses.asdict(t)
        agree = all(t["p_value"] > 0.05 for t in tests.values())
        record = {
            "point": point.id,
            "depth": response.depth,
            "bin_width": float(x[1] - x[0]),
            "angles": list(s.angles),
            "n_packs": len(good),
            "n_failed_packs": len(bad),
            "n_realisations_per_angle": int(n_tot),
            "n_bootstrap": s.bootstrap,
            "peaks": rows,
            "constancy_test": tests,
            "positions_agree_across_angles": agree,
            "speed_of_light_theta0": c0,
            "height_ratio_rule": "G_y(left) / G_y(right) of the smoothed mean profile at the "
            "theta = 0 cone positions; null-stress prediction cone_height_ratio(theta, c) with c "
            "= mean |x_peak| / depth at theta = 0",
            "peak_smoothing": s.peak_smoothing,
            "peak_window": s.peak_window,
            "test_rule": "chi^2 of the A peak positions of each cone against their GLS constant, "
            "covariance from the joint bootstrap over packs plus the bin quantisation h^2/12 on "
            "the diagonal; agree when p > 0.05 for both cones",
            "x": x,
            "mean_G_y": mean,
            "sem_G_y": sem,
            "paper": {
                "realisations": PAPER["pull_at_angle_realisations"],
                "statement": PAPER["pull_at_angle"],
            },
            "package_version": __version__,
            "seconds_cpu_main": round(time.process_time() - t0, 3),
        }
        write_json_atomic(outputs["json"], record, safe=True, indent=1)
        from isostatic.plotting.null_stress import plot_pull_at_angle
        from isostatic.workflow.figures import save_figure

        ax = plot_pull_at_angle(
            x, mean, sem, s.angles, peaks, err, depth=response.depth, n_realisations=int(n_tot)
        )
        save_figure(ax.figure, outputs["figure"])
        logger.info("wrote %s and %s", outputs["json"], outputs["figure"])
        return record


def output_paths() -> dict[str, dict[str, str]]:
    """Workflow paths of the two rules' outputs."""
    return {
        "null_stress": {
            "json": "results/null_stress/null_stress.json",
            "store": "results/null_stress/stress_maps.zarr",
            "figure": "results/figures/null_stress.png",
            "maps_figure": "results/figures/stress_maps.png",
        },
        "pull_at_angle": {
            "json": "results/pull_at_angle/pull_at_angle.json",
            "figure": "results/figures/pull_at_angle.png",
        },
    }
