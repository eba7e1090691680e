"""Stress and displacement of a periodic 2-D elastic strip under a buried line load (paper App. C).

The strip is ``-height/2 <= y <= height/2``, periodic in x with period ``width``; floor and ceiling
are rigid and rough (u = 0 there). A unit total downward force is spread along the line y = 0 as
a Gaussian of standard deviation ``load_width`` centred on x = 0 (periodically repeated).
The medium is 2-D linear elastic (paper Eqn. StressStrain) with shear modulus G = 1 and 2-D bulk
modulus K fixed by the 2-D Poisson ratio ``nu = (K - G) / (K + G)``.

The solution is a cosine series in x; each Fourier mode is solved exactly in y (the general
solution of the Navier equations is a combination of e^{+-qy} and y e^{+-qy}) from the eight
boundary, continuity and jump conditions, and the uniform (n = 0) mode on its own. The derivation,
which replaces the printed formulas of App. C (they contain typos), is in ``docs/elastic_strip.md``.

Conventions
-----------
Stress is compression-positive like :func:`isostatic.observables.stress.coarse_grained_stress`:
across a horizontal line ``integral dx sigma_{yb} = -T_b`` with T the force of the material above
on the material below, so the material below the load carries ``sigma_yy > 0`` and
``sigma_yy(x, 0-) - sigma_yy(x, 0+) = p(x)`` with ``integral_period p dx = 1``. Displacements are
for G = 1 (they scale as 1/G), with y up, so the load line moves down (u_y < 0 near the source).
Lengths in mean bead diameters, stress per unit applied force per length.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from isostatic.errors import IsostaticError

__all__ = ["ElasticStrip", "default_modes", "disk_average", "elastic_strip"]

# Modes are kept until the Gaussian's Fourier factor exp(-(q s)^2 / 2) falls below this.
_MODE_CUTOFF = 1e-16
# Evaluation works on (points x modes) blocks of at most this many entries, to bound memory.
_BLOCK_ENTRIES = 2_000_000
# Refuse automatic mode counts above this (a very narrow load in a wide box); pass ``modes``.
_MAX_AUTO_MODES = 200_000


def default_modes(width: float, load_width: float) -> int:
    """Number of Fourier modes n >= 1 for which the Gaussian's factor is still >= 1e-16.

    Parameters
    ----------
    width : float
        Period in x (> 0), bead diameters.
    load_width : float
        Standard deviation s of the Gaussian line load (> 0), bead diameters.

    Returns
    -------
    int
        The largest n with ``exp(-(q_n s)^2 / 2) >= 1e-16``, ``q_n = 2 pi n / width`` (0 when the
        load is so wide that only the uniform mode survives).
    """
    width = _positive(width, "width")
    load_width = _positive(load_width, "load_width")
    q_max = math.sqrt(-2.0 * math.log(_MODE_CUTOFF)) / load_width
    return math.floor(q_max * width / (2.0 * math.pi))


def _positive(value: float, name: str) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as err:
        raise ValueError(f"{name} must be a positive finite number; got {value!r}") from err
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"{name} must be a positive finite number; got {value!r}")
    return v


def _points(points: np.ndarray, name: str = "points") -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ValueError(f"{name} must have shape (k, 2); got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise ValueError(f"{name} must be finite")
    return pts


def _basis(q: np.ndarray, eta: np.ndarray, kappa: float, growing: bool) -> tuple[np.ndarray, ...]:
    """Two homogeneous Navier solutions with exponent e^{+q eta} (growing) or e^{-q eta}.

    Displacement of the mode: ``u_x = U(y) sin(q x)``, ``u_y = V(y) cos(q x)``; ``eta = y - y0``
    with y0 chosen so that the exponential is <= 1 on the region where it is used.

    Returns
    -------
    U, V, dU/dy / q, dV/dy / q : ndarray, shape (..., 2)
        For the two solutions (plain exponential, and the one with the factor q eta), broadcast
        over ``q`` and ``eta``. Derivatives are divided by q so that all four are O(1).
    """
    qe = q * eta
    if growing:
        e = np.exp(qe)
        # e^{q eta} (1, -1) and e^{q eta} (q eta, kappa - q eta)
        u = np.stack([e, qe * e], axis=-1)
        v = np.stack([-e, (kappa - qe) * e], axis=-1)
        du = np.stack([e, (1.0 + qe) * e], axis=-1)
        dv = np.stack([-e, (kappa - 1.0 - qe) * e], axis=-1)
    else:
        e = np.exp(-qe)
        # e^{-q eta} (1, 1) and e^{-q eta} (q eta, kappa + q eta)
        u = np.stack([e, qe * e], axis=-1)
        v = np.stack([e, (kappa + qe) * e], axis=-1)
        du = np.stack([-e, (1.0 - qe) * e], axis=-1)
        dv = np.stack([-e, (1.0 - kappa - qe) * e], axis=-1)
    return u, v, du, dv


def _side_basis(
    q: np.ndarray, y: np.ndarray, half: float, kappa: float, upper: bool
) -> tuple[np.ndarray, ...]:
    """The four basis solutions of one side, each exponential referenced to its own edge.

    Upper side (0 <= y <= h/2): e^{q (y - h/2)} and e^{-q y}; lower side: e^{q y} and
    e^{-q (y + h/2)}. Every exponential is then <= 1 inside its side, so nothing overflows for
    large q h. Returns U, V, U'/q, V'/q with shape (..., 4).
    """
    if upper:
        g = _basis(q, y - half, kappa, growing=True)
        d = _basis(q, y, kappa, growing=False)
    else:
        g = _basis(q, y, kappa, growing=True)
        d = _basis(q, y + half, kappa, growing=False)
    return tuple(np.concatenate([a, b], axis=-1) for a, b in zip(g, d, strict=True))


@dataclass(frozen=True, eq=False)
class ElasticStrip:
    """A solved elastic strip; build it with :func:`elastic_strip`.

    Attributes
    ----------
    nu : float
        2-D Poisson ratio (K - G) / (K + G), in (-1, 1).
    width, height, load_width : float
        Period in x, wall-to-wall height, standard deviation of the Gaussian line load (bead
        diameters). Floor at y = -height/2, ceiling at y = +height/2, load centred at the origin.
    modes : int
        Number of Fourier modes n = 1..modes kept besides the uniform n = 0 term.
    q : ndarray, shape (modes,)
        Wave numbers 2 pi n / width.
    load_coefficients : ndarray, shape (modes + 1,)
        Cosine coefficients p_n of the line load, ``p(x) = sum_n p_n cos(q_n x)``.
    upper, lower : ndarray, shape (modes, 4)
        Coefficients of the four basis solutions on each side (see ``docs/elastic_strip.md``).
    """

    nu: float
    width: float
    height: float
    load_width: float
    modes: int
    q: np.ndarray
    load_coefficients: np.ndarray
    upper: np.ndarray
    lower: np.ndarray

    @property
    def shear_modulus(self) -> float:
        """G = 1 (displacements are in units of force per G)."""
        return 1.0

    @property
    def bulk_modulus(self) -> float:
        """2-D bulk modulus K = G (1 + nu) / (1 - nu)."""
        return (1.0 + self.nu) / (1.0 - self.nu)

    @property
    def kappa(self) -> float:
        """Kolosov constant of 2-D elasticity, (K + 2G) / K = (3 - nu) / (1 + nu)."""
        return (3.0 - self.nu) / (1.0 + self.nu)

    def load(self, x: np.ndarray) -> np.ndarray:
        """The line load p(x) (downward force per length) from the kept modes, shape like x."""
        x = np.asarray(x, dtype=np.float64)
        n = np.arange(self.modes + 1)
        qn = 2.0 * np.pi * n / self.width
        return np.cos(x[..., None] * qn) @ self.load_coefficients

    def _check_inside(self, pts: np.ndarray) -> None:
        half = 0.5 * self.height
        # A tolerance of a few ulps of the height lets callers evaluate exactly on the walls.
        slack = 8.0 * np.finfo(np.float64).eps * self.height
        bad = np.abs(pts[:, 1]) > half + slack
        if np.any(bad):
            y = pts[np.argmax(bad), 1]
            raise ValueError(
                f"points must lie in the strip |y| <= height/2 = {half}; got y = {y!r}"
            )

    def _fields(self, pts: np.ndarray, want_stress: bool) -> np.ndarray:
        """Evaluate the series: stress (k, 2, 2) or displacement (k, 2)."""
        k = pts.shape[0]
        out = np.zeros((k, 2, 2)) if want_stress else np.zeros((k, 2))
        if k == 0:
            return out
        nu = self.nu
        half = 0.5 * self.height
        lam = 2.0 * nu / (1.0 - nu)  # Lame lambda = K - G for G = 1
        lam2g = lam + 2.0
        x = pts[:, 0]
        y = pts[:, 1]
        up = y > 0.0  # the load line itself belongs to the (compressed) lower side

        # Uniform mode: u_x = 0, u_y = A (h/2 - |y|) with A = -p0 (1 - nu) / 4 (see docs).
        p0 = self.load_coefficients[0]
        if want_stress:
            syy = np.where(up, -0.5 * p0, 0.5 * p0)
            out[:, 1, 1] = syy
            out[:, 0, 0] = nu * syy
        else:
            out[:, 1] = -0.25 * p0 * (1.0 - nu) * (half - np.abs(y))

        if self.modes == 0:
            return out
        q = self.q
        block = max(1, _BLOCK_ENTRIES // (4 * self.modes))
        for start in range(0, k, block):
            sl = slice(start, min(k, start + block))
            yb = y[sl, None]
            cos = np.cos(x[sl, None] * q)
            sin = np.sin(x[sl, None] * q)
            upb = up[sl]
            # The coefficients scale as p_n / q (displacement); stress rows carry one more q.
            coef = np.where(upb[:, None, None], self.upper[None], self.lower[None])
            bu = _side_basis(q, yb, half, self.kappa, upper=True)
            bl = _side_basis(q, yb, half, self.kappa, upper=False)
            u, v, du, dv = (np.where(upb[:, None, None], a, b) for a, b in zip(bu, bl, strict=True))
            if want_stress:
                uq = np.einsum("kmj,kmj->km", u, coef) * q
                dvq = np.einsum("kmj,kmj->km", dv, coef) * q
                duq = np.einsum("kmj,kmj->km", du, coef) * q
                vq = np.einsum("kmj,kmj->km", v, coef) * q
                # Tension-positive tau from Hooke's law, then sigma = -tau (compression positive).
                txx = lam2g * uq + lam * dvq
                tyy = lam * uq + lam2g * dvq
                txy = duq - vq
                out[sl, 0, 0] -= np.sum(txx * cos, axis=1)
                out[sl, 1, 1] -= np.sum(tyy * cos, axis=1)
                sxy = -np.sum(txy * sin, axis=1)
                out[sl, 0, 1] += sxy
                out[sl, 1, 0] += sxy
            else:
                out[sl, 0] += np.sum(np.einsum("kmj,kmj->km", u, coef) * sin, axis=1)
                out[sl, 1] += np.sum(np.einsum("kmj,kmj->km", v, coef) * cos, axis=1)
        return out

    def stress(self, points: np.ndarray) -> np.ndarray:
        """Stress at points, compression positive.

        Parameters
        ----------
        points : ndarray, shape (k, 2)
            (x, y) in bead diameters, ``|y| <= height/2``; x is taken modulo ``width``. Points
            exactly on y = 0 get the lower (compressed) side's value of the jumping components.

        Returns
        -------
        ndarray, shape (k, 2, 2)
            sigma_ab per unit total load, force per length; symmetric.
        """
        pts = _points(points)
        self._check_inside(pts)
        return self._fields(pts, want_stress=True)

    def displacement(self, points: np.ndarray) -> np.ndarray:
        """Displacement at points for shear modulus G = 1.

        Parameters
        ----------
        points : ndarray, shape (k, 2)
            As for :meth:`stress`.

        Returns
        -------
        ndarray, shape (k, 2)
            (u_x, u_y) per unit total load and unit G; u_y < 0 (downward) under the load.
        """
        pts = _points(points)
        self._check_inside(pts)
        return self._fields(pts, want_stress=False)

    def averaged_stress(
        self,
        points: np.ndarray,
        radius: float,
        *,
        radial_nodes: int = 16,
        angular_nodes: int = 32,
    ) -> np.ndarray:
        """Stress averaged over the disk of ``radius`` about each point (the paper's w kernel).

        The disks must lie inside the strip. Quadrature (see :func:`disk_average`) is spectrally
        accurate for disks that stay clear of the source; a disk over the load line near the
        source sees the jump of sigma_yy and converges only algebraically in ``radial_nodes``.

        Parameters
        ----------
        points : ndarray, shape (k, 2)
            Disk centres, bead diameters, with ``|y| <= height/2 - radius``.
        radius : float
            Disk radius w (> 0), bead diameters.
        radial_nodes, angular_nodes : int
            Gauss-Legendre nodes in r and equispaced nodes in the angle.

        Returns
        -------
        ndarray, shape (k, 2, 2)
        """
        pts = _points(points)
        r = _positive(radius, "radius")
        half = 0.5 * self.height
        bad = np.abs(pts[:, 1]) > half - r
        if np.any(bad):
            y = pts[np.argmax(bad), 1]
            raise ValueError(
                f"points must be at least radius = {r} from the walls (|y| <= {half - r}); "
                f"got y = {y!r}"
            )
        return disk_average(
            self.stress, pts, r, radial_nodes=radial_nodes, angular_nodes=angular_nodes
        )


def disk_average(
    field: Callable[[np.ndarray], np.ndarray],
    points: np.ndarray,
    radius: float,
    *,
    radial_nodes: int = 16,
    angular_nodes: int = 32,
) -> np.ndarray:
    """Average of a field over the disk of ``radius`` about each point, by product quadrature.

    Gauss-Legendre in r (weight r dr) times the trapezoid rule in the angle, which is spectrally
    accurate for a periodic integrand; exact for polynomials of degree < min(2 radial_nodes - 1,
    angular_nodes) in x and y.

    Parameters
    ----------
    field : callable
        ``field(points (m, 2)) -> ndarray (m, ...)``.
    points : ndarray, shape (k, 2)
        Disk centres.
    radius : float
        Disk radius (> 0).
    radial_nodes, angular_nodes : int
        Number of nodes (>= 1).

    Returns
    -------
    ndarray, shape (k, ...)
        The disk averages, ``(1 / (pi r^2)) integral_disk field``.
    """
    pts = _points(points)
    r = _positive(radius, "radius")
    for name, value in (("radial_nodes", radial_nodes), ("angular_nodes", angular_nodes)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 1:
            raise ValueError(f"{name} must be a positive integer; got {value!r}")
    t, wt = np.polynomial.legendre.leggauss(int(radial_nodes))
    rad = 0.5 * r * (1.0 + t)
    # Normalised weights: sum_i (r/2) w_i rad_i * (2 pi / N) / (pi r^2) = w_i rad_i / (r N).
    theta = 2.0 * np.pi * np.arange(int(angular_nodes)) / int(angular_nodes)
    weights = (wt * rad / (r * int(angular_nodes)))[:, None] * np.ones(int(angular_nodes))
    offsets = np.stack(
        [rad[:, None] * np.cos(theta)[None, :], rad[:, None] * np.sin(theta)[None, :]], axis=-1
    ).reshape(-1, 2)
    weights = weights.ravel()
    k = pts.shape[0]
    nodes = (pts[:, None, :] + offsets[None, :, :]).reshape(-1, 2)
    values = np.asarray(field(nodes), dtype=np.float64)
    values = values.reshape(k, offsets.shape[0], *values.shape[1:])
    return np.tensordot(weights, values, axes=([0], [1])) if k else values[:, 0]


def elastic_strip(
    nu: float,
    width: float,
    height: float,
    load_width: float = 1.0,
    modes: int | None = None,
) -> ElasticStrip:
    """Solve the periodic elastic strip with rigid rough walls under a Gaussian line load.

    Parameters
    ----------
    nu : float
        2-D Poisson ratio (K - G) / (K + G), in (-1, 1) (paper Eqn. ComputePoissonRatio).
    width : float
        Period in x (> 0), bead diameters.
    height : float
        Distance floor-to-ceiling (> 0); the walls are at y = -+height/2.
    load_width : float
        Standard deviation of the Gaussian line load along y = 0 (> 0), bead diameters.
    modes : int, optional
        Number of Fourier modes n >= 1 kept (>= 0). Default :func:`default_modes`: every mode
        whose Gaussian factor exp(-(q_n load_width)^2 / 2) is >= 1e-16.

    Returns
    -------
    ElasticStrip

    Raises
    ------
    ValueError
        On a bad argument (the message names it), or if the automatic mode count exceeds
        200,000 (pass ``modes`` explicitly).
    """
    try:
        nu_f = float(nu)
    except (TypeError, ValueError) as err:
        raise ValueError(f"nu must be a number in (-1, 1); got {nu!r}") from err
    if not (math.isfinite(nu_f) and -1.0 < nu_f < 1.0):
        raise ValueError(f"nu must be a number in (-1, 1); got {nu!r}")
    width = _positive(width, "width")
    height = _positive(height, "height")
    load_width = _positive(load_width, "load_width")
    if modes is None:
        n_modes = default_modes(width, load_width)
        if n_modes > _MAX_AUTO_MODES:
            raise ValueError(
                f"load_width = {load_width} in width = {width} needs {n_modes} modes; "
                "pass modes explicitly"
            )
    else:
        if not isinstance(modes, (int, np.integer)) or isinstance(modes, bool) or modes < 0:
            raise ValueError(f"modes must be a non-negative integer or None; got {modes!r}")
        n_modes = int(modes)

    n = np.arange(n_modes + 1)
    qn = 2.0 * np.pi * n / width
    # Cosine coefficients of the periodised unit Gaussian: 1/W and (2/W) exp(-(q s)^2 / 2).
    p = np.where(n == 0, 1.0, 2.0) / width * np.exp(-0.5 * (qn * load_width) ** 2)
    q = qn[1:]
    upper, lower = _solve_modes(nu_f, height, q, p[1:])
    return ElasticStrip(
        nu=nu_f,
        width=width,
        height=height,
        load_width=load_width,
        modes=n_modes,
        q=q,
        load_coefficients=p,
        upper=upper,
        lower=lower,
    )


def _solve_modes(
    nu: float, height: float, q: np.ndarray, p: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """The 8 coefficients of every mode n >= 1 from the 8 conditions (see docs/elastic_strip.md).

    Unknowns: c+ (4, upper side), c- (4, lower side); the basis displacement is O(1) and its
    coefficients are ``p_n / q`` times the solution of the system with unit load.
    Rows: u_x, u_y = 0 at the ceiling; u_x, u_y = 0 at the floor; u_x, u_y, sigma_xy continuous
    at y = 0; tau_yy(0+) - tau_yy(0-) = p_n (tension-positive tau = -sigma).
    """
    m = q.shape[0]
    if m == 0:
        return np.zeros((0, 4)), np.zeros((0, 4))
    half = 0.5 * height
    kappa = (3.0 - nu) / (1.0 + nu)
    lam = 2.0 * nu / (1.0 - nu)
    lam2g = lam + 2.0

    def at(y: float, upper: bool) -> tuple[np.ndarray, ...]:
        return _side_basis(q, np.full_like(q, y), half, kappa, upper)  # each (m, 4)

    ut, vt, _, _ = at(half, True)
    ub, vb, _, _ = at(-half, False)
    u0p, v0p, du0p, dv0p = at(0.0, True)
    u0m, v0m, du0m, dv0m = at(0.0, False)
    zero = np.zeros((m, 4))
    a = np.zeros((m, 8, 8))
    a[:, 0] = np.concatenate([ut, zero], axis=1)
    a[:, 1] = np.concatenate([vt, zero], axis=1)
    a[:, 2] = np.concatenate([zero, ub], axis=1)
    a[:, 3] = np.concatenate([zero, vb], axis=1)
    a[:, 4] = np.concatenate([u0p, -u0m], axis=1)
    a[:, 5] = np.concatenate([v0p, -v0m], axis=1)
    # tau_xy / q = U'/q - V; tau_yy / q = lam U + (lam + 2) V'/q (per unit q of the mode).
    a[:, 6] = np.concatenate([du0p - v0p, -(du0m - v0m)], axis=1)
    a[:, 7] = np.concatenate([lam * u0p + lam2g * dv0p, -(lam * u0m + lam2g * dv0m)], axis=1)
    rhs = np.zeros((m, 8))
    rhs[:, 7] = 1.0
    c = np.linalg.solve(a, rhs[..., None])[..., 0]
    resid = np.max(np.abs(np.einsum("mij,mj->mi", a, c) - rhs))
    if not resid < 1e-9:
        raise IsostaticError(f"elastic strip: mode system residual {resid:.3e} exceeds 1e-9")
    c *= (p / q)[:, None]
    return c[:, :4], c[:, 4:]
