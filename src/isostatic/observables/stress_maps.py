"""Stress maps around the forcing point and the loads of the null-stress test (paper Sec. III,
Fig. PullAtAngle; Sec. V, Figs. HardTopContours and NullStress and the uniform-load discussion
of Head et al.).

Frames
------
Every realisation of a pack is a load on one network. Its stress is evaluated at points given
*relative to its forcing point* (``origin``), so that the average over realisations and packs is
the ensemble-averaged stress field around the source, the quantity of Figs. HardTopContours and
NullStress. Along x the network is periodic and the relative points wrap with it; along y the
walls differ from pack to pack (and from one forcing bead to the next), so a relative point that
lies outside a realisation's walls (below its floor line, above its ceiling line or free top) is
left out of that realisation's sum: every grid point carries its own count.

Walls (:func:`pack_walls`): the floor line is the mean centre height of the floor beads (the
fixed beads below the middle of the pack; the boundary beads of a floor cut, at
``info["floor_height"]``); the ceiling line is the mean centre height of the ceiling beads (the
fixed top layer of a sequential pack with a hard ceiling; for a floor cut with a ceiling the same
boundary beads one period L_y higher), or for a free top the mean centre height of the
:func:`~isostatic.floors.cuts.top_surface_beads`.

Stress is the disk-kernel coarse-grained stress of
:func:`~isostatic.observables.stress.coarse_grained_stress` (exact chords, compression
positive, force per length per unit applied force); G profiles are those of
:func:`~isostatic.observables.response.depth_profile`.

Loads
-----
* :func:`point_loads`: a unit force at angle theta from -y on each forcing bead,
  ``F = (sin theta, -cos theta)`` (theta > 0 pulls toward +x).
* :func:`uniform_top_load`: the same force on every top-surface bead, total ``F`` of unit size
  (Head et al.'s test: under any law, the bulk stress is uniform with ``sigma_xy / sigma_yy =
  -tan theta`` in this sign convention, and ``sigma_xx / sigma_yy`` constant).

Everything here is a pure function of networks and arrays (no files, no logging).

Why one long module: stress maps, uniform and angled loads, side-peak positions and the constancy
test are the measurement kit of one experiment family (issue 14).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence

import numpy as np

from isostatic.errors import InvalidArgumentError, IsostaticError
from isostatic.floors.cuts import top_surface_beads
from isostatic.mechanics.cluster_forces import cluster_force
from isostatic.mechanics.solvers import ForceSolver
from isostatic.network import ContactNetwork
from isostatic.observables.response import depth_profile, response_vectors
from isostatic.observables.stress import coarse_grained_stress, region_average_stress

__all__ = [
    "PeakTest",
    "RealisationForces",
    "StressSum",
    "angle_profiles",
    "cone_height_ratio",
    "constant_chi2",
    "force_direction",
    "mid_height_beads",
    "pack_walls",
    "point_loads",
    "realisation_forces",
    "relative_grid",
    "relative_stress_sum",
    "side_peaks",
    "smooth_profile",
    "uniform_bulk_stress",
    "uniform_top_load",
]


# ------------------------------------------------------------------------------ geometry
def pack_walls(network: ContactNetwork) -> tuple[float, float]:
    """Floor and ceiling (or free-top) lines of a pack (module docstring), mean diameters.

    Parameters
    ----------
    network : ContactNetwork
        A floor-cut network (with or without ceiling), or a pack with fixed floor beads below
        its middle (sequential packs, lattices) with or without a hard ceiling.

    Returns
    -------
    (y_floor, y_ceiling) : (float, float)
        ``y_floor < y_ceiling``.

    Raises
    ------
    InvalidArgumentError
        If the network has no floor beads.
    """
    y = network.positions[:, 1]
    info = network.info
    if "floor_height" in info and "boundary_beads" in info:
        boundary = np.asarray(info["boundary_beads"], dtype=np.int64)
        floor = float(y[boundary].mean())
        # A floor cut is periodic in y: its boundary beads are also the ceiling, one period up.
        if info.get("boundary") == "floor+ceiling":
            return floor, floor + float(network.box[1])
        free = ~network.fixed
        top = top_surface_beads(network)
        return floor, float(y[top].mean()) if top.size else float(y[free].max())
    ceiling = np.asarray(info.get("ceiling_beads", []), dtype=np.int64)
    low = network.fixed.copy()
    low[ceiling] = False
    low &= y < np.median(y)
    if not np.any(low):
        raise InvalidArgumentError(
            "pack_walls needs a floor: no fixed bead below the middle of the pack "
            f"(builder={info.get('builder')!r}, boundary={info.get('boundary')!r})"
        )
    floor = float(y[low].mean())
    if ceiling.size:
        return floor, float(y[ceiling].mean())
    top = top_surface_beads(network)
    return floor, float(y[top].mean())


def mid_height_beads(network: ContactNetwork, band: float = 1.0) -> np.ndarray:
    """Free beads whose centre lies within ``band`` of the middle between the walls.

    The forcing beads of the stress maps: the source sits in the centre of the strip, as in
    Fig. HardTopContours and in the elastic strip of App. C.

    Parameters
    ----------
    network : ContactNetwork
    band : float
        Half-width of the band (> 0), mean diameters.

    Returns
    -------
    ndarray, shape (m,), int64
        Ascending bead indices.
    """
    band = _positive(band, "band")
    floor, ceiling = pack_walls(network)
    mid = 0.5 * (floor + ceiling)
    y = network.positions[:, 1]
    return np.flatnonzero(~network.fixed & (np.abs(y - mid) <= band)).astype(np.int64)


def relative_grid(
    x_range: tuple[float, float], y_range: tuple[float, float], spacing: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Grid of points (relative to the source) with cells of ``spacing``, centred in the ranges.

    Returns
    -------
    xs : ndarray, shape (nx,)
    ys : ndarray, shape (ny,)
    points : ndarray, shape (ny * nx, 2)
        Row-major over (y, x): ``points.reshape(ny, nx, 2)``.
    """
    h = _positive(spacing, "spacing")
    axes = []
    for name, (lo, hi) in (("x_range", x_range), ("y_range", y_range)):
        lo, hi = float(lo), float(hi)
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise InvalidArgumentError(f"{name} must be finite with low < high; got {(lo, hi)}")
        n = max(1, math.floor((hi - lo) / h))
        centre = 0.5 * (lo + hi)
        axes.append(centre + h * (np.arange(n) - 0.5 * (n - 1)))
    xs, ys = axes
    gx, gy = np.meshgrid(xs, ys)
    return xs, ys, np.column_stack([gx.ravel(), gy.ravel()])


# ------------------------------------------------------------------------------ loads
def force_direction(angle_deg: float) -> np.ndarray:
    """Unit force at ``angle_deg`` from -y toward +x: ``(sin theta, -cos theta)``, shape (2,)."""
    a = float(angle_deg)
    if not math.isfinite(a):
        raise InvalidArgumentError(f"angle must be finite; got {angle_deg!r}")
    t = math.radians(a)
    return np.array([math.sin(t), -math.cos(t)])


def point_loads(network: ContactNetwork, beads: Sequence[int], angle_deg: float = 0.0):
    """One unit point force at ``angle_deg`` from -y on each bead.

    Returns
    -------
    ndarray, shape (k, N, 2)
    """
    beads = np.asarray(beads, dtype=np.int64).reshape(-1)
    if beads.size and (beads.min() < 0 or beads.max() >= network.n_beads):
        raise InvalidArgumentError(f"beads must be bead indices of the network; got {beads}")
    if np.any(network.fixed[beads]):
        raise InvalidArgumentError(f"beads {beads[network.fixed[beads]]} are fixed")
    loads = np.zeros((beads.size, network.n_beads, 2))
    loads[np.arange(beads.size), beads] = force_direction(angle_deg)
    return loads


def uniform_top_load(
    network: ContactNetwork, angle_deg: float, *, depth: float = 1.0
) -> tuple[np.ndarray, np.ndarray]:
    """The same force on every top-surface bead (Head et al.), unit total force.

    Parameters
    ----------
    network : ContactNetwork
        A pack with a free top.
    angle_deg : float
        Direction of the force, degrees from -y toward +x.
    depth : float
        Thickness of the top layer (:func:`~isostatic.floors.cuts.top_surface_beads`).

    Returns
    -------
    load : ndarray, shape (N, 2)
        ``F / m`` on each of the m top beads, ``F = (sin theta, -cos theta)``.
    beads : ndarray, shape (m,), int64
        The loaded beads.
    """
    beads = top_surface_beads(network, depth=depth)
    if beads.size == 0:
        raise InvalidArgumentError("the network has no free top-surface bead to load")
    load = np.zeros((network.n_beads, 2))
    load[beads] = force_direction(angle_deg) / beads.size
    return load, beads


@dataclasses.dataclass(frozen=True, eq=False)
class RealisationForces:
    """Solved point-force realisations of one pack (see :func:`realisation_forces`).

    Attributes
    ----------
    beads : ndarray, shape (k,), int64
        Forcing beads of the realisations that succeeded.
    origins : ndarray, shape (k, 2)
        Their centres.
    forces : ndarray, shape (k, n)
        Contact forces (f > 0 compressive) per unit applied force.
    cluster_beads : ndarray, shape (k,), int64
        Beads each load was spread over (1: a bare point force).
    failures : tuple of (int, str)
        ``(bead, reason)`` of the realisations that failed.
    """

    beads: np.ndarray
    origins: np.ndarray
    forces: np.ndarray
    cluster_beads: np.ndarray
    failures: tuple[tuple[int, str], ...]


def realisation_forces(
    network: ContactNetwork,
    beads: Sequence[int],
    angle_deg: float = 0.0,
    *,
    solver: ForceSolver | None = None,
    cluster: bool | str = "auto",
    max_beads: int | None = None,
) -> RealisationForces:
    """Contact forces of a unit force at ``angle_deg`` from -y on each of ``beads``.

    With ``cluster="auto"`` a bare point force is used unless the solver finds floppy modes
    (then almost no point force is balanceable): the force is then spread over the fewest
    nearby beads that balance it (:func:`~isostatic.mechanics.cluster_forces.cluster_force`),
    as the isotropic response experiments do. Loads are solved as one stack; if the stack fails,
    load by load, so that only failing realisations are lost (recorded with their reason).

    Returns
    -------
    RealisationForces
    """
    if cluster not in (True, False, "auto"):
        raise InvalidArgumentError(f"cluster must be True, False or 'auto'; got {cluster!r}")
    beads = np.asarray(beads, dtype=np.int64).reshape(-1)
    solver = ForceSolver(network) if solver is None else solver
    floppy = solver.floppy_modes
    spread = cluster is True or (cluster == "auto" and floppy is not None and floppy.shape[1] > 0)
    direction = force_direction(angle_deg)
    loads, kept, sizes, failures = [], [], [], []
    for b in beads:
        if network.fixed[b]:
            failures.append((int(b), f"bead {int(b)} is fixed"))
            continue
        if spread:
            try:
                cf = cluster_force(network, int(b), direction, solver=solver, max_beads=max_beads)
            except IsostaticError as exc:
                failures.append((int(b), f"{type(exc).__name__}: {exc}"))
                continue
            loads.append(cf.applied)
            sizes.append(cf.n_beads)
        else:
            load = np.zeros((network.n_beads, 2))
            load[b] = direction
            loads.append(load)
            sizes.append(1)
        kept.append(int(b))
    forces: list[np.ndarray | None] = [None] * len(kept)
    if kept:
        try:
            sol = solver.solve(np.stack(loads))
            forces = list(sol.forces)
        except IsostaticError:  # isolate the failing loads
            for i, load in enumerate(loads):
                try:
                    forces[i] = solver.solve(load).forces
                except IsostaticError as exc:
                    failures.append((kept[i], f"{type(exc).__name__}: {exc}"))
    ok = [i for i, f in enumerate(forces) if f is not None]
    k_beads = np.array([kept[i] for i in ok], dtype=np.int64)
    return RealisationForces(
        beads=k_beads,
        origins=network.positions[k_beads].copy(),
        forces=np.stack([forces[i] for i in ok]) if ok else np.zeros((0, network.n_contacts)),
        cluster_beads=np.array([sizes[i] for i in ok], dtype=np.int64),
        failures=tuple(failures),
    )


# ------------------------------------------------------------------------------ stress sums
@dataclasses.dataclass(frozen=True, eq=False)
class StressSum:
    """Sum of realisation stresses at points relative to the source, and counts.

    Attributes
    ----------
    total : ndarray, shape (P, 2, 2)
        Sum over the counted realisations of sigma (force per length per unit force).
    count : ndarray, shape (P,), int64
        Realisations counted at each point (those whose walls enclose it).
    """

    total: np.ndarray
    count: np.ndarray

    def __add__(self, other: StressSum) -> StressSum:
        return StressSum(self.total + other.total, self.count + other.count)

    @property
    def mean(self) -> np.ndarray:
        """Mean stress, shape (P, 2, 2); NaN where no realisation counted."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.total / np.where(self.count > 0, self.count, np.nan)[:, None, None]


def relative_stress_sum(
    network: ContactNetwork,
    forces: np.ndarray,
    origins: np.ndarray,
    points: np.ndarray,
    radius: float,
    *,
    walls: tuple[float, float] | None = None,
    block: int = 8,
) -> StressSum:
    """Sum over realisations of the coarse-grained stress at ``origin_j + points``.

    Parameters
    ----------
    network : ContactNetwork
    forces : ndarray, shape (k, n)
        Contact forces of k realisations (f > 0 compressive).
    origins : ndarray, shape (k, 2)
        Their forcing points.
    points : ndarray, shape (P, 2)
        Evaluation points relative to the forcing point (x wraps with the periodic box).
    radius : float
        Disk radius w of the coarse-graining kernel (> 0).
    walls : (float, float), optional
        ``(y_floor, y_ceiling)``; absolute points outside are not counted. Default
        :func:`pack_walls`.
    block : int
        Realisations evaluated together (one kernel call on their union of points; the cost of
        the union grows as block^2, the call overhead as 1/block).

    Returns
    -------
    StressSum
    """
    f = np.asarray(forces, dtype=np.float64)
    o = np.asarray(origins, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
    if f.ndim != 2 or f.shape[1] != network.n_contacts:
        raise InvalidArgumentError(
            f"forces must have shape (k, {network.n_contacts}); got {f.shape}"
        )
    if o.shape != (f.shape[0], 2):
        raise InvalidArgumentError(f"origins must have shape ({f.shape[0]}, 2); got {o.shape}")
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidArgumentError(f"points must have shape (P, 2); got {pts.shape}")
    radius = _positive(radius, "radius")
    if isinstance(block, bool) or not isinstance(block, int) or block < 1:
        raise InvalidArgumentError(f"block must be an integer >= 1; got {block!r}")
    lo, hi = pack_walls(network) if walls is None else (float(walls[0]), float(walls[1]))
    n_pts = pts.shape[0]
    total = np.zeros((n_pts, 2, 2))
    count = np.zeros(n_pts, dtype=np.int64)
    for start in range(0, f.shape[0], block):
        sl = slice(start, min(f.shape[0], start + block))
        absolute = (o[sl, None, :] + pts[None, :, :]).reshape(-1, 2)
        sigma = coarse_grained_stress(network, f[sl], absolute, radius)  # (b, b P, 2, 2)
        for j in range(sigma.shape[0]):
            own = sigma[j, j * n_pts : (j + 1) * n_pts]
            y = absolute[j * n_pts : (j + 1) * n_pts, 1]
            inside = (y >= lo) & (y <= hi)
            total[inside] += own[inside]
            count += inside
    return StressSum(total, count)


def uniform_bulk_stress(
    network: ContactNetwork,
    forces: np.ndarray,
    *,
    margin: float,
    walls: tuple[float, float] | None = None,
) -> np.ndarray:
    """Stress averaged over the bulk: the full periodic width, ``margin`` inside the walls.

    Uses :func:`~isostatic.observables.stress.region_average_stress` with segment weighting
    (exact for the region's integral of the stress).

    Parameters
    ----------
    forces : ndarray, shape (n,) or (k, n)
    margin : float
        Distance kept from the floor and the top lines (>= 0).

    Returns
    -------
    ndarray, shape (2, 2) or (k, 2, 2)
    """
    margin = float(margin)
    if not (math.isfinite(margin) and margin >= 0):
        raise InvalidArgumentError(f"margin must be finite and >= 0; got {margin!r}")
    lo, hi = pack_walls(network) if walls is None else walls
    if not hi - margin > lo + margin:
        raise InvalidArgumentError(
            f"margin = {margin} leaves no bulk between the walls {lo:.3g} and {hi:.3g}"
        )
    if not network.periodic[0]:
        raise InvalidArgumentError("uniform_bulk_stress needs a network periodic in x")
    region = (0.0, float(network.box[0]), lo + margin, hi - margin)
    return region_average_stress(network, forces, region, weighting="segment")


# ------------------------------------------------------------------------------ pulling at angle
def angle_profiles(
    network: ContactNetwork,
    beads: Sequence[int],
    angles_deg: Sequence[float],
    *,
    depth: float,
    bin_width: float,
    strip_height: float,
    x_range: tuple[float, float],
    solver: ForceSolver | None = None,
) -> np.ndarray:
    """G profiles ``depth`` below unit point forces at several angles on the same beads.

    G = F_hat . sigma / |F| per contact (:func:`~isostatic.observables.response.response_vectors`,
    with the angled net force), binned along the line ``depth`` below each forcing bead
    (:func:`~isostatic.observables.response.depth_profile`, point weighting).

    Parameters
    ----------
    network : ContactNetwork
    beads : sequence of int, length k
        Free beads to force.
    angles_deg : sequence of float, length A
        Angles from -y toward +x.
    depth, bin_width, strip_height : float
        Line depth, bins and strip height, mean diameters.
    x_range : (float, float)
        Bin span relative to the forcing bead.
    solver : ForceSolver, optional
        A factorisation of ``network`` (built when not given).

    Returns
    -------
    ndarray, shape (A, k, nbins, 2)
        G_x, G_y line densities (negative G_y: compressive).

    Raises
    ------
    IsostaticError
        If a solve fails (the caller decides what a failed pack means).
    """
    beads = np.asarray(beads, dtype=np.int64).reshape(-1)
    solver = ForceSolver(network) if solver is None else solver
    angles = [float(a) for a in angles_deg]
    loads = np.concatenate([point_loads(network, beads, a) for a in angles])
    sol = solver.solve(loads)
    net = np.repeat(np.stack([force_direction(a) for a in angles]), beads.size, axis=0)
    G, loc = response_vectors(network, sol.forces, net)
    nbins = None
    out = None
    for i in range(G.shape[0]):
        prof = depth_profile(
            network,
            G[i],
            loc,
            network.positions[beads[i % beads.size]],
            depth,
            bin_width=bin_width,
            strip_height=strip_height,
            x_range=x_range,
        )
        if out is None:
            nbins = prof.profile.shape[0]
            out = np.empty((len(angles), beads.size, nbins, 2))
        out[i // beads.size, i % beads.size] = prof.profile
    if out is None:
        return np.zeros((len(angles), 0, 0, 2))
    return out


def _refine(x: np.ndarray, y: np.ndarray, k: int, lo: int, hi: int) -> float:
    """Parabolic refinement of the maximum at bin k using neighbours in [lo, hi)."""
    if k - 1 < lo or k + 1 >= hi:
        return float(x[k])
    y0, y1, y2 = y[k - 1], y[k], y[k + 1]
    curvature = y0 - 2.0 * y1 + y2
    if curvature >= 0.0:
        return float(x[k])
    offset = 0.5 * (y0 - y2) / curvature
    return float(x[k] + (x[k + 1] - x[k]) * np.clip(offset, -0.5, 0.5))


def smooth_profile(profile: np.ndarray, x: np.ndarray, width: float) -> np.ndarray:
    """Gaussian running mean of a binned profile (standard deviation ``width`` in x units).

    The kernel is renormalised by its weight inside the span, so the ends are not pulled to zero.
    ``width = 0`` returns the profile unchanged.
    """
    p = np.asarray(profile, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    width = float(width)
    if not (math.isfinite(width) and width >= 0):
        raise InvalidArgumentError(f"width must be finite and >= 0; got {width!r}")
    if width == 0:
        return p.copy()
    kernel = np.exp(-0.5 * ((x[:, None] - x[None, :]) / width) ** 2)
    return (kernel @ p) / kernel.sum(axis=1)


def side_peaks(
    profile: np.ndarray, x: np.ndarray, window: float = 0.0, *, smoothing: float = 0.0
) -> tuple[float, float]:
    """Positions of the largest value of a profile on each side of x = 0.

    The profile is oriented so that its sum is positive (G_y of a compressive response is
    negative); on ``x < -window`` and on ``x > window`` separately the maximum bin is refined by a
    parabola through it and its neighbours on the same side (shift clipped to half a bin). Unlike
    :func:`~isostatic.observables.light_cone.light_cone_angle` no dip is required between the
    peaks: a force pulled toward one cone leaves the other one weak, and its position is still
    where the response on that side is largest.

    Parameters
    ----------
    profile : ndarray, shape (nbins,)
    x : ndarray, shape (nbins,)
        Increasing bin centres.
    window : float
        Half-width of the excluded centre (>= 0).
    smoothing : float
        Standard deviation of a Gaussian running mean applied first (:func:`smooth_profile`);
        0: none. Bead-scale layering makes the raw profiles of bidisperse packs jagged at the
        bin scale, and the maximum of a jagged weak cone then jumps between neighbouring spikes.

    Returns
    -------
    (x_left, x_right) : (float, float)
        NaN for a side with no bin.
    """
    p = np.asarray(profile, dtype=np.float64)
    x = np.asarray(x, dtype=np.float64)
    if p.shape != x.shape or p.ndim != 1:
        raise InvalidArgumentError(
            f"profile and x must be 1-D of equal shape; got {p.shape}, {x.shape}"
        )
    if not np.all(np.isfinite(p)):
        raise InvalidArgumentError("profile must be finite")
    p = smooth_profile(p, x, smoothing)
    p = -p if p.sum() < 0 else p
    out = []
    for side in (np.flatnonzero(x < -window), np.flatnonzero(x > window)):
        if side.size == 0:
            out.append(math.nan)
            continue
        k = int(side[np.argmax(p[side])])
        out.append(_refine(x, p, k, int(side[0]), int(side[-1]) + 1))
    return out[0], out[1]


def cone_height_ratio(angle_deg: float, speed: float) -> float:
    """Left / right cone height of G_y below a point force at ``angle_deg``, null-stress law.

    Derivation (mu = 0, speed of light c = tan phi): the stress of a point force F travels
    along the two characteristics n_+ = (c, -1) (right, downward) and n_- = (-c, -1) (left) as
    rank-one stresses ``a_+- n n^T``; force balance at the source gives ``F = a_+ n_+ + a_- n_-``,
    so with ``F = (sin theta, -cos theta)``: ``a_+- = (cos theta +- sin theta / c) / 2``. The
    response ``G = F_hat . sigma`` has ``G_y = sum a (F_hat . n)(n . y)`` and ``n . y = -1`` on
    both rays, so the ratio of the two cones is

        G_y(left) / G_y(right) = a_- (cos theta - c sin theta) / (a_+ (cos theta + c sin theta)).

    It is 1 at theta = 0, vanishes at tan theta = c (the left ray then carries no force) and at
    tan theta = 1 / c (F perpendicular to the left ray), is slightly negative between the two and
    small and positive beyond: the cones stay where they are, only their heights change (paper
    Fig. PullAtAngle).

    Parameters
    ----------
    angle_deg : float
        Force direction from -y toward +x (degrees).
    speed : float
        c = tan(phi) > 0.
    """
    c = _positive(speed, "speed")
    t = math.radians(float(angle_deg))
    a_plus = 0.5 * (math.cos(t) + math.sin(t) / c)
    a_minus = 0.5 * (math.cos(t) - math.sin(t) / c)
    right = a_plus * (math.cos(t) + c * math.sin(t))
    if right == 0:
        return math.inf
    return a_minus * (math.cos(t) - c * math.sin(t)) / right


@dataclasses.dataclass(frozen=True)
class PeakTest:
    """chi^2 test that several correlated estimates share one value.

    Attributes
    ----------
    constant : float
        Generalised-least-squares constant ``(1^T C^-1 x) / (1^T C^-1 1)``.
    constant_stderr : float
        ``(1^T C^-1 1)^(-1/2)``.
    chi2 : float
        ``r^T C^-1 r``, r = x - constant.
    dof : int
        A - 1.
    p_value : float
        ``P(chi^2_dof >= chi2)``.
    chi2_diagonal, p_value_diagonal : float
        The same with the covariance's diagonal only (estimates treated as independent).
    """

    constant: float
    constant_stderr: float
    chi2: float
    dof: int
    p_value: float
    chi2_diagonal: float
    p_value_diagonal: float


def constant_chi2(values: np.ndarray, covariance: np.ndarray) -> PeakTest:
    """Test that ``values`` (A,) with covariance (A, A) agree with one constant.

    The estimates of the cone positions at different angles come from the same packs and beads,
    so they are correlated: the full covariance (from a bootstrap over packs) is used; the
    diagonal-only statistic is reported beside it.

    Raises
    ------
    InvalidArgumentError
        On shapes, non-finite input, fewer than 2 values, or a singular covariance.
    """
    from scipy.stats import chi2 as chi2_dist

    x = np.asarray(values, dtype=np.float64)
    c = np.asarray(covariance, dtype=np.float64)
    if x.ndim != 1 or x.size < 2 or c.shape != (x.size, x.size):
        raise InvalidArgumentError(
            f"values must be (A,) with A >= 2 and covariance (A, A); got {x.shape}, {c.shape}"
        )
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(c))):
        raise InvalidArgumentError("values and covariance must be finite")
    ones = np.ones(x.size)
    try:
        cinv = np.linalg.inv(c)
    except np.linalg.LinAlgError as err:
        raise InvalidArgumentError(f"covariance is singular: {err}") from err
    if np.linalg.cond(c) > 1e12:
        raise InvalidArgumentError(f"covariance is singular (condition {np.linalg.cond(c):.3g})")
    denom = float(ones @ cinv @ ones)
    const = float(ones @ cinv @ x) / denom
    r = x - const
    chi2 = float(r @ cinv @ r)
    var = np.diag(c)
    w = 1.0 / var
    const_d = float(w @ x / w.sum())
    chi2_d = float(((x - const_d) ** 2 * w).sum())
    dof = x.size - 1
    return PeakTest(
        constant=const,
        constant_stderr=1.0 / math.sqrt(denom),
        chi2=chi2,
        dof=dof,
        p_value=float(chi2_dist.sf(chi2, dof)),
        chi2_diagonal=chi2_d,
        p_value_diagonal=float(chi2_dist.sf(chi2_d, dof)),
    )


def _positive(value: float, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise InvalidArgumentError(
            f"{name} must be a positive finite number; got {value!r}"
        ) from err
    if not (math.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"{name} must be a positive finite number; got {value!r}")
    return v
