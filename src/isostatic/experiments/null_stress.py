"""The null-stress experiment (issue 14; paper Sec. V): stress maps (Fig. HardTopContours),
stress ratios at random locations (Fig. NullStress) and the uniform top load of Head et al.,
in memory: packs in, a frozen :class:`NullStressResult` out.

The physics is :mod:`isostatic.observables.stress_maps`, :mod:`isostatic.observables.null_stress`
and :mod:`isostatic.observables.elastic_strip`; the statistics are
:mod:`isostatic.experiments.stress_ratios`. Pulling at an angle is
:mod:`isostatic.experiments.pull_at_angle`.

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
  inside the floor and top lines.

Poisson ratio of the elastic strip (:func:`poisson_ratio`): ``nu = (<K> - <G>) / (<K> + <G>)``
over the isotropic packs with status ok (the ratio of the ensemble moduli, as the paper's Fig.
ModulusDecay fits K and G; the mean of the per-pack nu is recorded beside it). Strip width = the
packs' periodic width, height = their floor-to-ceiling distance, source at mid-height.

Stress-ratio locations: :func:`~isostatic.observables.null_stress.sample_locations` (at least w +
1 from the source, w from the walls, uniform), in the frame of the forcing point; for the free
top the window is floor line to source height (the pack carries no stress above the source).
The same locations serve every pack of a system; the mean stress there is the average over all
realisations whose walls enclose the location. For the packs, a location is also dropped when
its mean |sigma_yy| is below ``min_sigma_yy_z`` standard errors (bootstrap over packs): far from
the source the mean sigma_yy is zero within the noise of a finite ensemble and the ratios there
are noise (the paper leaves such points out of its figure). eta is the mean of sigma_xx /
sigma_yy over the kept locations; its error is the standard deviation over bootstrap resamples of
the packs (same locations). The zero-shear branches are reported twice: clusters of the scatter
at |sigma_xy / sigma_yy| <= ``zero_shear_tol``
(:func:`~isostatic.observables.null_stress.zero_shear_branches`), and the ratio along the two
symmetry lines x = 0 and x = W/2 (every 1 d), where the mean sigma_xy vanishes by the left-right
symmetry of the ensemble.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Callable, Mapping, Sequence
from typing import Any

import numpy as np

from isostatic.errors import IsostaticError
from isostatic.floors.cuts import hard_ceiling
from isostatic.floors.preparations import ISOTROPIC_PREPARE
from isostatic.forcing import ResponseSettings, choose_forcings, forcing_candidates
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.elastic_strip import ElasticStrip, elastic_strip
from isostatic.observables.null_stress import sample_locations, stress_ratio_sample
from isostatic.observables.stress_maps import (
    StressSum,
    mid_height_beads,
    pack_walls,
    realisation_forces,
    relative_grid,
    relative_stress_sum,
    side_peaks,
    uniform_bulk_stress,
    uniform_top_load,
)
from isostatic.seeding import derive_rng

from . import serial_map
from .stress_ratios import (
    ERROR_UNIT,
    bootstrap_means,
    ratio_block,
    sqrt_eta_vs_tan_phi,
    strip_uniform_load,
    sum_stress,
    symmetry_line_block,
    symmetry_lines,
    uniform_load_rows,
)

__all__ = [
    "MAP_SYSTEMS",
    "PAPER",
    "NullStressResult",
    "NullStressSettings",
    "StressMap",
    "choose_beads",
    "light_cone_phi",
    "map_summary",
    "null_stress",
    "poisson_ratio",
]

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

#: The systems of the stress-map store and figure, in order.
MAP_SYSTEMS = ("isotropic_ceiling", "sequential_ceiling", "elastic_strip")


@dataclasses.dataclass(frozen=True)
class NullStressSettings:
    """The ``null_stress`` config section; every default and description is in the config
    schema (:mod:`isostatic.workflow.config`), so every field is required here."""

    packs: int | None
    forcings_per_pack: int
    angles: tuple[float, ...]
    w_map: float
    w_ratio: float
    n_locations: int
    grid_spacing: float
    forcing_band: float
    load_width: float
    min_sigma_yy_fraction: float
    branch_min_sigma_yy_fraction: float
    zero_shear_tol: float
    uniform_margin: float
    bootstrap: int
    min_sigma_yy_z: float
    peak_smoothing: float
    peak_window: float

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> NullStressSettings:
        """From a validated config (schema defaults filled)."""
        c = dict(config["null_stress"])
        for key in ("enabled", "sequential_point", "isotropic_point"):
            c.pop(key, None)
        c["angles"] = tuple(float(a) for a in c["angles"])
        return cls(**c)

    def to_dict(self) -> dict[str, Any]:
        d = dataclasses.asdict(self)
        d["angles"] = list(self.angles)
        return d


@dataclasses.dataclass(frozen=True)
class StressMap:
    """Mean coarse-grained stress on a grid relative to the forcing point.

    Attributes
    ----------
    x, y : ndarray, shapes (nx,), (ny,)
        Grid (mean diameters).
    sigma : ndarray, shape (ny, nx, 2, 2)
        Compression positive, per unit force; NaN where nothing was averaged.
    count : ndarray of int64, shape (ny, nx)
        Realisations averaged at each point (elastic strip: 1 where evaluated, 0 within w of a
        wall).
    """

    x: np.ndarray
    y: np.ndarray
    sigma: np.ndarray
    count: np.ndarray


@dataclasses.dataclass(frozen=True)
class NullStressResult:
    """What :func:`null_stress` measured. ``record`` is the JSON record (without the workflow's
    provenance, store path and timings); ``maps`` the three stress maps (:data:`MAP_SYSTEMS`);
    ``failures`` the failed realisations per system ((pack-local index, reason) pairs);
    ``skipped_isotropic`` (pack position, reason) of the isotropic packs without floor and
    ceiling."""

    record: dict[str, Any]
    maps: dict[str, StressMap]
    failures: dict[str, list]
    skipped_isotropic: list[tuple[int, str]]
    seconds_cpu_tasks: float


# ------------------------------------------------------------------------------ inputs
def poisson_ratio(packs: Sequence[Mapping[str, Any]], source: str = "") -> dict[str, Any]:
    """nu of the isotropic packs from per-pack moduli rows (``status``, ``K``, ``G``, ``nu``
    of :func:`isostatic.observables.moduli.effective_moduli`): the ratio of the ensemble moduli
    over the packs with status ok (module docstring)."""
    ok = [r for r in packs if r.get("status") == "ok"]
    if not ok:
        raise IsostaticError(f"{source}: no pack with status ok; no Poisson ratio")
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
        "source": str(source),
        "rule": "(<K> - <G>) / (<K> + <G>) over packs with status ok",
    }


def light_cone_phi(fit: Mapping[str, Any] | None, source: str = "") -> dict[str, Any]:
    """phi (degrees) of a light-cone fit (``phi``, ``phi_error``, ``status``) and tan(phi) with
    its propagated error."""
    if not fit or fit.get("phi") is None:
        raise IsostaticError(f"{source}: no light-cone fit")
    phi, err = float(fit["phi"]), float(fit["phi_error"])
    t = math.tan(math.radians(phi))
    return {
        "phi": phi,
        "phi_error": err,
        "status": fit.get("status"),
        "tan_phi": t,
        "tan_phi_error": math.radians(err) * (1.0 + t * t),
        "source": str(source),
    }


def choose_beads(beads_all, n, seed, experiment, point_id, pack_index) -> np.ndarray:
    """``n`` forcing beads of one pack from ``beads_all``, drawn from
    ``derive_rng(seed, "null_stress", experiment, point_id, pack_index)``."""
    rng = derive_rng(seed, "null_stress", experiment, point_id, int(pack_index))
    return choose_forcings(beads_all, n, rng)


# ------------------------------------------------------------------------------ per-pack task
def stress_task(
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


# ------------------------------------------------------------------------------ the steps
@dataclasses.dataclass(frozen=True)
class _Packs:
    """The three systems' packs and their forcing beads."""

    seq: list
    seq_ceiling: list
    iso: list
    b_free: list
    b_seqc: list
    b_iso: list
    skipped: list


def _packs(sequential, isotropic, s, response, seed, seq_id, iso_id) -> _Packs:
    """Prepare the packs (ceilings) and choose the forcing beads (cheap; chosen first so that
    the sampling windows follow them)."""
    seq = list(sequential if s.packs is None else sequential[: s.packs])
    iso_raw = list(isotropic if s.packs is None else isotropic[: s.packs])
    iso, iso_index, skipped = [], [], []
    for i, net in enumerate(iso_raw):
        try:
            iso.append(ISOTROPIC_PREPARE["ceiling"](net))
            iso_index.append(i)
        except IsostaticError as exc:
            skipped.append((i, str(exc)))
    seq_ceiling = [hard_ceiling(n) for n in seq]
    if not (seq and iso):
        raise IsostaticError("null_stress needs sequential and isotropic packs")
    n = s.forcings_per_pack
    free_rule = dataclasses.replace(response, forcings=n, rule="surface")
    return _Packs(
        seq=seq,
        seq_ceiling=seq_ceiling,
        iso=iso,
        b_free=[
            choose_beads(forcing_candidates(net, free_rule), n, seed, "free", seq_id, i)
            for i, net in enumerate(seq)
        ],
        b_seqc=[
            choose_beads(
                mid_height_beads(net, s.forcing_band), n, seed, "sequential_ceiling", seq_id, i
            )
            for i, net in enumerate(seq_ceiling)
        ],
        b_iso=[
            choose_beads(
                mid_height_beads(net, s.forcing_band), n, seed, "isotropic_ceiling", iso_id, i
            )
            for i, net in zip(iso_index, iso, strict=True)
        ],
        skipped=skipped,
    )


def _geometry(p: _Packs, s, seed) -> dict[str, Any]:
    """Widths, heights, grids, sampling locations and symmetry lines relative to the source."""
    walls = {
        k: np.array([pack_walls(n) for n in getattr(p, k)]) for k in ("seq", "seq_ceiling", "iso")
    }
    w_seq = float(min(n.box[0] for n in p.seq))
    w_iso = float(min(n.box[0] for n in p.iso))
    pairs = enumerate(zip(p.seq, p.b_free, strict=True))
    src_free = np.concatenate([n.positions[b, 1] - walls["seq"][i, 0] for i, (n, b) in pairs])
    depth_free = float(np.median(src_free))  # source height above the floor line
    h_seqc = float(np.median(walls["seq_ceiling"][:, 1] - walls["seq_ceiling"][:, 0]))
    h_iso = float(np.median(walls["iso"][:, 1] - walls["iso"][:, 0]))
    g = {"w_seq": w_seq, "w_iso": w_iso, "depth_free": depth_free, "h_seqc": h_seqc, "h_iso": h_iso}
    g["xs_s"], g["ys_s"], g["grid_s"] = relative_grid(
        (-w_seq / 2, w_seq / 2), (-h_seqc / 2, h_seqc / 2), s.grid_spacing
    )
    g["xs_i"], g["ys_i"], g["grid_i"] = relative_grid(
        (-w_iso / 2, w_iso / 2), (-h_iso / 2, h_iso / 2), s.grid_spacing
    )
    for name, key, width, y_range in (
        ("loc_free", "sequential", w_seq, (-depth_free, 0.0)),
        ("loc_iso", "isotropic_ceiling", w_iso, (-h_iso / 2, h_iso / 2)),
    ):
        g[name] = sample_locations(
            derive_rng(seed, "null_stress", "locations", key),
            s.n_locations,
            x_range=(-width / 2, width / 2),
            y_range=y_range,
            coarse_graining_radius=s.w_ratio,
            period=width,
        )
    # Symmetry lines x = 0 and x = W/2 (the mean sigma_xy vanishes there): the zero-shear
    # branches measured directly, every 1 d within the sampling rule's window.
    g["lines_free"] = symmetry_lines(w_seq, (-depth_free, 0.0), s.w_ratio)
    g["lines_iso"] = symmetry_lines(w_iso, (-h_iso / 2, h_iso / 2), s.w_ratio)
    return g


def _run_tasks(p: _Packs, g, s, map_fn) -> tuple[list, list, list]:
    """One stress task per pack of each system: (free top, sequential ceiling, isotropic)."""
    r = s.w_ratio
    args = (
        [
            (n, b, [(g["loc_free"], r), (g["lines_free"], r)], s.angles, s.uniform_margin)
            for n, b in zip(p.seq, p.b_free, strict=True)
        ]
        + [
            (n, b, [(g["grid_s"], s.w_map)], (), 0.0)
            for n, b in zip(p.seq_ceiling, p.b_seqc, strict=True)
        ]
        + [
            (n, b, [(g["grid_i"], s.w_map), (g["loc_iso"], r), (g["lines_iso"], r)], (), 0.0)
            for n, b in zip(p.iso, p.b_iso, strict=True)
        ]
    )
    results = map_fn(stress_task, args)
    k = len(p.seq)
    return results[:k], results[k : 2 * k], results[2 * k :]


def _sums(results: Sequence[Mapping[str, Any]], index: int) -> list[StressSum]:
    return [r["sums"][index] for r in results if r["sums"] is not None]


def _strip(nu: float, g, s, seed) -> tuple[ElasticStrip, np.ndarray, np.ndarray, Any]:
    """Elastic strip at the measured nu in the isotropic packs' geometry: the strip, its map
    (NaN within w_map of a wall), the evaluated mask, and its random ratio sample."""
    w_iso, h_iso, grid_i = g["w_iso"], g["h_iso"], g["grid_i"]
    strip = elastic_strip(nu, w_iso, h_iso, s.load_width)
    inner = np.abs(grid_i[:, 1]) <= h_iso / 2 - s.w_map
    strip_map = np.full((grid_i.shape[0], 2, 2), np.nan)
    strip_map[inner] = strip.averaged_stress(grid_i[inner], s.w_map)
    sample = stress_ratio_sample(
        lambda pts: strip.averaged_stress(pts, s.w_ratio),
        derive_rng(seed, "null_stress", "locations", "elastic_strip"),
        s.n_locations,
        x_range=(-w_iso / 2, w_iso / 2),
        y_range=(-h_iso / 2, h_iso / 2),
        coarse_graining_radius=s.w_ratio,
        period=w_iso,
        min_sigma_yy_fraction=s.min_sigma_yy_fraction,
    )
    return strip, strip_map, inner, sample


def _ratio_blocks(r_free, r_iso, g, strip, sample, s, seed) -> tuple[dict, dict, dict]:
    """The stress-ratio blocks of the three systems, with their symmetry-line ratios; every
    bootstrap over packs draws from one generator, in a fixed order. A system with fewer than
    2 packs has no bootstrap (no noise cut, no bootstrap error; a resample of one pack would
    give an error of zero)."""
    rng_b = derive_rng(seed, "null_stress", "bootstrap")
    free_packs, iso_packs = _sums(r_free, 0), _sums(r_iso, 1)
    boot_free = bootstrap_means(free_packs, s.bootstrap, rng_b) if len(free_packs) > 1 else None
    boot_iso = bootstrap_means(iso_packs, s.bootstrap, rng_b) if len(iso_packs) > 1 else None
    seq_block = ratio_block(g["loc_free"], sum_stress(free_packs).mean, s, boot=boot_free)
    iso_block = ratio_block(g["loc_iso"], sum_stress(iso_packs).mean, s, boot=boot_iso)
    strip_block = ratio_block(sample.points, sample.sigma, s)
    seq_block["symmetry_lines"] = symmetry_line_block(g["lines_free"], _sums(r_free, 1), s, rng_b)
    iso_block["symmetry_lines"] = symmetry_line_block(g["lines_iso"], _sums(r_iso, 2), s, rng_b)
    strip_block["symmetry_lines"] = symmetry_line_block(
        g["lines_iso"], None, s, rng_b, stress=lambda pts: strip.averaged_stress(pts, s.w_ratio)
    )
    return seq_block, iso_block, strip_block


def _maps(r_seqc, r_iso, g, strip_map, inner) -> dict[str, StressMap]:
    def grid(sum_: StressSum, xs, ys) -> StressMap:
        ny, nx = len(ys), len(xs)
        return StressMap(xs, ys, sum_.mean.reshape(ny, nx, 2, 2), sum_.count.reshape(ny, nx))

    xs_i, ys_i = g["xs_i"], g["ys_i"]
    return {
        "isotropic_ceiling": grid(sum_stress(_sums(r_iso, 0)), xs_i, ys_i),
        "sequential_ceiling": grid(sum_stress(_sums(r_seqc, 0)), g["xs_s"], g["ys_s"]),
        "elastic_strip": StressMap(
            xs_i,
            ys_i,
            strip_map.reshape(len(ys_i), len(xs_i), 2, 2),
            inner.astype(np.int64).reshape(len(ys_i), len(xs_i)),
        ),
    }


def map_summary(maps: Mapping[str, StressMap]) -> dict[str, Any]:
    """Where sigma_yy peaks on the row 5 d below the source, and its value on the axis: a
    single central maximum (elastic-like) or two side peaks (light cones)."""
    out = {}
    for name, m in maps.items():
        xs, ys, sig = m.x, m.y, m.sigma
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


def _realisations(rs: Sequence[Mapping[str, Any]]) -> int:
    return int(sum(r.get("n", 0) for r in rs))


def _uniform_block(r_free, nu: float, g, s, seed) -> dict[str, Any]:
    """The uniform top load on the packs (bootstrap over packs) and on the elastic strip."""
    uni = np.stack([r["uniform"] for r in r_free if r["uniform"] is not None])  # (P, A, 2, 2)
    rows = uniform_load_rows(
        uni, s.angles, s.bootstrap, derive_rng(seed, "null_stress", "bootstrap_uniform")
    )
    eta = np.array([r["ratio_xx"] for r in rows])
    return {
        "sequential": rows,
        "sequential_ratio_xx_range": [float(eta.min()), float(eta.max())],
        "elastic_strip": strip_uniform_load(nu, g["w_iso"], g["h_iso"], s.angles),
        "bulk_margin": s.uniform_margin,
        "packs": int(uni.shape[0]),
        "error_unit": ERROR_UNIT,
    }


def _geometry_record(g, strip: ElasticStrip) -> dict[str, Any]:
    return {
        "sequential_width": g["w_seq"],
        "sequential_source_above_floor": g["depth_free"],
        "sequential_ceiling_height": g["h_seqc"],
        "isotropic_width": g["w_iso"],
        "isotropic_height": g["h_iso"],
        "elastic_strip_modes": strip.modes,
        "sampling_rule": "uniform; >= w + 1 from the source (minimum image in x), >= w "
        "from floor and ceiling (free top: from the source height); |sigma_yy| >= "
        "min_sigma_yy_fraction * max |sigma_yy|",
    }


def null_stress(
    sequential: Sequence[ContactNetwork],
    isotropic: Sequence[ContactNetwork],
    moduli_packs: Sequence[Mapping[str, Any]],
    light_cone_fit: Mapping[str, Any] | None,
    *,
    settings: NullStressSettings,
    response: ResponseSettings,
    seed: int,
    sequential_id: str,
    isotropic_id: str,
    moduli_source: str = "",
    light_cone_source: str = "",
    map_fn: Callable[[Callable, Sequence[tuple]], list] = serial_map,
) -> NullStressResult:
    """The null-stress experiment (module docstring) on packs in memory.

    Parameters
    ----------
    sequential, isotropic : sequence of ContactNetwork
        The packs of the sequential and the isotropic point (the first ``settings.packs``).
    moduli_packs : sequence of mapping
        Per-pack moduli rows of the isotropic point (:func:`poisson_ratio`).
    light_cone_fit : mapping
        The sequential point's light-cone fit (``phi``, ``phi_error`` in degrees).
    settings, response : NullStressSettings, ResponseSettings
    seed : int
        The config seed; with the point ids the identity of every random draw.
    sequential_id, isotropic_id : str
        Point ids.
    moduli_source, light_cone_source : str
        Where the inputs came from (recorded).
    map_fn : callable
        ``map_fn(func, arguments) -> list`` runs one task per pack
        (:func:`isostatic.experiments.serial_map`).

    Returns
    -------
    NullStressResult
    """
    s = settings
    nu = poisson_ratio(moduli_packs, moduli_source)
    cone = light_cone_phi(light_cone_fit, light_cone_source)
    p = _packs(sequential, isotropic, s, response, seed, sequential_id, isotropic_id)
    g = _geometry(p, s, seed)
    r_free, r_seqc, r_iso = _run_tasks(p, g, s, map_fn)
    failures = {
        name: [f for r in rs for f in r["failures"]]
        for name, rs in (
            ("sequential", r_free),
            ("sequential_ceiling", r_seqc),
            ("isotropic_ceiling", r_iso),
        )
    }
    strip, strip_map, inner, sample = _strip(nu["value"], g, s, seed)
    seq_block, iso_block, strip_block = _ratio_blocks(r_free, r_iso, g, strip, sample, s, seed)
    maps = _maps(r_seqc, r_iso, g, strip_map, inner)
    record = {
        "sequential_point": sequential_id,
        "isotropic_point": isotropic_id,
        "settings": s.to_dict(),
        "response": {
            "surface_band": response.surface_band,
            "floor_margin": response.floor_margin,
            "depth": response.depth,
        },
        "config_seed": int(seed),
        "nu": nu,
        "light_cone": cone,
        "geometry": _geometry_record(g, strip),
        "realisations": {
            "sequential": _realisations(r_free),
            "sequential_ceiling": _realisations(r_seqc),
            "isotropic_ceiling": _realisations(r_iso),
            "sequential_packs": len(p.seq),
            "isotropic_packs": len(p.iso),
            "failed": {k: len(v) for k, v in failures.items()},
            "failure_examples": {k: v[:3] for k, v in failures.items()},
            "isotropic_cluster_beads_max": max(
                (max(r.get("cluster_beads") or [1]) for r in r_iso), default=1
            ),
        },
        "sequential": seq_block,
        "isotropic_ceiling": iso_block,
        "elastic_strip": strip_block,
        "sqrt_eta_vs_tan_phi": sqrt_eta_vs_tan_phi(seq_block, cone),
        "uniform_load": _uniform_block(r_free, nu["value"], g, s, seed),
        "error_unit": ERROR_UNIT,
        "paper": PAPER,
    }
    return NullStressResult(
        record=record,
        maps=maps,
        failures=failures,
        skipped_isotropic=p.skipped,
        seconds_cpu_tasks=float(sum(r.get("seconds", 0.0) for r in r_free + r_seqc + r_iso)),
    )
