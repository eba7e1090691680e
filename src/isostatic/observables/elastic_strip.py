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

from isostatic.errors import InvalidArgumentError, IsostaticError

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
        raise InvalidArgumentError(
            f"{name} must be a positive finite number; got {value!r}"
        ) from err
    if not (math.isfinite(v) and v > 0):
        raise InvalidArgumentError(f"{name} must be a positive finite number; got {value!r}")
    return v


def _points(points: np.ndarray, name: str = "points") -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidArgumentError(f"{name} must have shape (k, 2); got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidArgumentError(f"{name} must be finite")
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


def _side_fields(
    q: np.ndarray, y: np.ndarray, coef: np.ndarray, half: float, kappa: float, upper: bool
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """U, V, U'/q, V'/q of one side's solution, shape (k, m), for y of shape (k,).

    The same combination as ``_side_basis(...) @ coef`` without the (k, m, 4) intermediates:
    with A = (c1 + c2 q eta_g) e_g, B = c2 e_g, C = (c3 + c4 q eta_d) e_d, D = c4 e_d,
    U = A + C, V = -A + kappa B + C + kappa D, U'/q = A + B - C + D,
    V'/q = -A + (kappa - 1) B - C + (1 - kappa) D.
    """
    yg, yd = (half, 0.0) if upper else (0.0, -half)
    qg = q * (y[:, None] - yg)
    qd = q * (y[:, None] - yd)
    eg = np.exp(qg)
    ed = np.exp(-qd)
    c1, c2, c3, c4 = coef.T
    b = c2 * eg
    a = c1 * eg + qg * b
    d = c4 * ed
    c = c3 * ed + qd * d
    u = a + c
    v = c - a + kappa * (b + d)
    du = a + b - c + d
    dv = (kappa - 1.0) * (b - d) - a - c
    return u, v, du, dv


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
            raise InvalidArgumentError(
                f"points must lie in the strip |y| <= height/2 = {half}; got y = {y!r}"
            )

    def _profiles(self, y: np.ndarray, want_stress: bool) -> tuple[np.ndarray, list[np.ndarray]]:
        """Per-mode y-profiles: the field is ``uniform + sum_n profile_n(y) trig(q_n x)``.

        Returns
        -------
        uniform : ndarray, shape (k, 3) for stress (xx, yy, xy) or (k, 2) for displacement
            The n = 0 term.
        profile : list of 3 (stress: xx, yy, xy) or 2 (u_x, u_y) ndarrays, shape (k, modes)
            Coefficients of cos(q x) (xx, yy; u_y) and sin(q x) (xy; u_x), compression-positive
            stress or displacement for G = 1.
        """
        nu = self.nu
        half = 0.5 * self.height
        lam = 2.0 * nu / (1.0 - nu)  # Lame lambda = K - G for G = 1
        lam2g = lam + 2.0
        k = y.shape[0]
        up = y > 0.0  # the load line itself belongs to the (compressed) lower side
        p0 = self.load_coefficients[0]
        # Uniform mode: u_x = 0, u_y = A (h/2 - |y|) with A = -p0 (1 - nu) / 4 (see docs).
        if want_stress:
            syy = np.where(up, -0.5 * p0, 0.5 * p0)
            uniform = np.column_stack([nu * syy, syy, np.zeros(k)])
        else:
            uniform = np.column_stack([np.zeros(k), -0.25 * p0 * (1.0 - nu) * (half - np.abs(y))])
        profile = [np.zeros((k, self.modes)) for _ in range(3 if want_stress else 2)]
        if self.modes == 0 or k == 0:
            return uniform, profile
        q = self.q
        for side, mask in ((True, up), (False, ~up)):
            if not np.any(mask):
                continue
            coef = self.upper if side else self.lower  # (modes, 4), scaled by p_n / q
            u, v, du, dv = _side_fields(q, y[mask], coef, half, self.kappa, upper=side)
            if want_stress:
                # Tension-positive tau from Hooke's law (the derivatives carry 1/q), then
                # sigma = -tau (compression positive).
                profile[0][mask] = -q * (lam2g * u + lam * dv)
                profile[1][mask] = -q * (lam * u + lam2g * dv)
                profile[2][mask] = -q * (du - v)
            else:
                profile[0][mask] = u
                profile[1][mask] = v
        return uniform, profile

    def _point_fields(self, pts: np.ndarray, want_stress: bool) -> np.ndarray:
        k = pts.shape[0]
        ncomp = 3 if want_stress else 2
        comp = np.zeros((k, ncomp))
        block = max(1, _BLOCK_ENTRIES // (4 * max(1, self.modes)))
        for start in range(0, k, block):
            sl = slice(start, min(k, start + block))
            uniform, profile = self._profiles(pts[sl, 1], want_stress)
            phase = pts[sl, 0, None] * self.q
            cos, sin = np.cos(phase), np.sin(phase)
            comp[sl] = uniform
            if want_stress:
                comp[sl, 0] += np.sum(profile[0] * cos, axis=1)
                comp[sl, 1] += np.sum(profile[1] * cos, axis=1)
                comp[sl, 2] += np.sum(profile[2] * sin, axis=1)
            else:
                comp[sl, 0] += np.sum(profile[0] * sin, axis=1)
                comp[sl, 1] += np.sum(profile[1] * cos, axis=1)
        return _tensor(comp) if want_stress else comp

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
        return self._point_fields(pts, want_stress=True)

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
        return self._point_fields(pts, want_stress=False)

    def averaged_stress(self, points: np.ndarray, radius: float, *, nodes: int = 24) -> np.ndarray:
        """Stress averaged over the disk of ``radius`` about each point (the paper's w kernel).

        The x integral over each horizontal chord of the disk is done exactly per Fourier mode
        (``integral cos(q x) dx = 2 cos(q x0) sin(q a) / q`` over ``|x - x0| <= a``); the y
        integral uses ``y = y0 + radius sin(t)`` and Gauss-Legendre in t on the parts of the
        disk above and below the load line separately, so the jump of sigma_yy is integrated
        exactly and the quadrature converges spectrally in ``nodes``.

        Parameters
        ----------
        points : ndarray, shape (k, 2)
            Disk centres, bead diameters, with ``|y| <= height/2 - radius``.
        radius : float
            Disk radius w (> 0), bead diameters.
        nodes : int
            Gauss-Legendre nodes on each of the two parts (>= 1).

        Returns
        -------
        ndarray, shape (k, 2, 2)
            ``(1 / (pi w^2)) integral_disk sigma``, compression positive.
        """
        pts = _points(points)
        r = _positive(radius, "radius")
        if not isinstance(nodes, (int, np.integer)) or isinstance(nodes, bool) or nodes < 1:
            raise InvalidArgumentError(f"nodes must be a positive integer; got {nodes!r}")
        half = 0.5 * self.height
        bad = np.abs(pts[:, 1]) > half - r
        if np.any(bad):
            y = pts[np.argmax(bad), 1]
            raise InvalidArgumentError(
                f"points must be at least radius = {r} from the walls (|y| <= {half - r}); "
                f"got y = {y!r}"
            )
        tau, omega = np.polynomial.legendre.leggauss(int(nodes))
        k = pts.shape[0]
        comp = np.zeros((k, 3))
        n_nodes = 2 * int(nodes)
        block = max(1, _BLOCK_ENTRIES // (4 * n_nodes * max(1, self.modes)))
        q = self.q
        for start in range(0, k, block):
            sl = slice(start, min(k, start + block))
            x0, y0 = pts[sl, 0], pts[sl, 1]
            # Split at the load line if the disk crosses it, else at the centre line.
            t_split = np.where(np.abs(y0) < r, np.arcsin(np.clip(-y0 / r, -1.0, 1.0)), 0.0)
            lo = np.stack([np.full_like(y0, -0.5 * np.pi), t_split], axis=1)  # (b, 2)
            hi = np.stack([t_split, np.full_like(y0, 0.5 * np.pi)], axis=1)
            t = lo[:, :, None] + (hi - lo)[:, :, None] * 0.5 * (1.0 + tau)  # (b, 2, nodes)
            wt = (hi - lo)[:, :, None] * 0.5 * omega
            t = t.reshape(t.shape[0], -1)
            wt = wt.reshape(t.shape)
            y = y0[:, None] + r * np.sin(t)
            # Gauss nodes are interior and at least ~1e-4 rad from the split, so no node lands on
            # (or, by rounding, across) the load line.
            half_chord = r * np.cos(t)  # a(y)
            uniform, profile = self._profiles(y.ravel(), want_stress=True)
            uniform = uniform.reshape(*y.shape, 3)
            profile = [c.reshape(*y.shape, self.modes) for c in profile]
            # dy = r cos(t) dt = a dt, and 1 / (pi r^2) for the mean; the chord integral of the
            # uniform mode is 2 a, of mode q it is 2 sin(q a) / q times cos or sin(q x0).
            jac = wt * half_chord / (np.pi * r * r)
            comp[sl] = np.einsum("bj,bjc->bc", jac * 2.0 * half_chord, uniform)
            if self.modes:
                chord = 2.0 * np.sin(q * half_chord[..., None]) / q  # (b, j, m)
                weight = jac[..., None] * chord
                phase = x0[:, None] * q
                cos, sin = np.cos(phase), np.sin(phase)
                comp[sl, 0] += np.sum(np.sum(weight * profile[0], axis=1) * cos, axis=1)
                comp[sl, 1] += np.sum(np.sum(weight * profile[1], axis=1) * cos, axis=1)
                comp[sl, 2] += np.sum(np.sum(weight * profile[2], axis=1) * sin, axis=1)
        return _tensor(comp)


def _tensor(comp: np.ndarray) -> np.ndarray:
    """(k, 3) components xx, yy, xy -> (k, 2, 2)."""
    out = np.empty((comp.shape[0], 2, 2))
    out[:, 0, 0] = comp[:, 0]
    out[:, 1, 1] = comp[:, 1]
    out[:, 0, 1] = out[:, 1, 0] = comp[:, 2]
    return out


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
            raise InvalidArgumentError(f"{name} must be a positive integer; got {value!r}")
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
        raise InvalidArgumentError(f"nu must be a number in (-1, 1); got {nu!r}") from err
    if not (math.isfinite(nu_f) and -1.0 < nu_f < 1.0):
        raise InvalidArgumentError(f"nu must be a number in (-1, 1); got {nu!r}")
    width = _positive(width, "width")
    height = _positive(height, "height")
    load_width = _positive(load_width, "load_width")
    if modes is None:
        n_modes = default_modes(width, load_width)
        if n_modes > _MAX_AUTO_MODES:
            raise InvalidArgumentError(
                f"load_width = {load_width} in width = {width} needs {n_modes} modes; "
                "pass modes explicitly"
            )
    else:
        if not isinstance(modes, (int, np.integer)) or isinstance(modes, bool) or modes < 0:
            raise InvalidArgumentError(
                f"modes must be a non-negative integer or None; got {modes!r}"
            )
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
