"""Numba kernels for the jammed-pack builder: neighbour lists, harmonic forces and FIRE.

Units: lengths in mean bead diameters, energy scale eps = 1, bead mass 1. The pair potential is
``V_ij = (1 - r_ij / R_ij)**2`` for ``r_ij < R_ij = r_i + r_j``, so the repulsive contact force is
``f_ij = 2 (1 - r_ij / R_ij) / R_ij`` (eps per diameter). The box is a periodic square of side L.

All kernels are compiled with ``cache=True`` through :func:`isostatic.packs._jit.njit`: the cache
lives in a user cache directory (not next to this file), so an install pays the compile time
once; :func:`fire_minimise` says so on stderr when it compiles.
"""

from __future__ import annotations

import numpy as np

from isostatic.errors import ConvergenceError
from isostatic.packs._jit import first_use, njit

__all__ = ["fire_minimise", "overlapping_pairs", "pair_forces"]

# FIRE 2.0 parameters (Guénolé et al., Comput. Mater. Sci. 175, 109584 (2020)).
_N_DELAY = 5
_F_INC = 1.1
_F_DEC = 0.5
_ALPHA0 = 0.1
_F_ALPHA = 0.99
_N_NEG_MAX = 2000

# Return codes of fire_minimise.
CONVERGED = 0
STEP_BUDGET = 1
STALLED = 2
UNJAMMED = 3


@njit
def _wrap(d, box):
    # Pairs within the cut-off are never more than one box apart: a branch beats floor().
    half = 0.5 * box
    if d >= half:
        return d - box
    if d < -half:
        return d + box
    return d


@njit
def _candidate_pairs(x, radii, box, skin):
    """Pairs (i < j) with r_ij < r_i + r_j + skin, by a cell list (all pairs if the box is small).

    Returns an int64 array of shape (m, 2).
    """
    n = x.shape[0]
    rmax = 0.0
    for i in range(n):
        if radii[i] > rmax:
            rmax = radii[i]
    rcut = 2.0 * rmax + skin
    ncell = int(box // rcut)
    # Two passes (count, then fill) so that the pair array is allocated once.
    if ncell < 3:
        count = 0
        for i in range(n):
            for j in range(i + 1, n):
                dx = _wrap(x[j, 0] - x[i, 0], box)
                dy = _wrap(x[j, 1] - x[i, 1], box)
                lim = radii[i] + radii[j] + skin
                if dx * dx + dy * dy < lim * lim:
                    count += 1
        pairs = np.empty((count, 2), dtype=np.int64)
        k = 0
        for i in range(n):
            for j in range(i + 1, n):
                dx = _wrap(x[j, 0] - x[i, 0], box)
                dy = _wrap(x[j, 1] - x[i, 1], box)
                lim = radii[i] + radii[j] + skin
                if dx * dx + dy * dy < lim * lim:
                    pairs[k, 0] = i
                    pairs[k, 1] = j
                    k += 1
        return pairs
    csize = box / ncell
    head = np.full(ncell * ncell, -1, dtype=np.int64)
    nxt = np.full(n, -1, dtype=np.int64)
    for i in range(n):
        cx = int(np.floor(x[i, 0] / csize)) % ncell
        cy = int(np.floor(x[i, 1] / csize)) % ncell
        c = cx * ncell + cy
        nxt[i] = head[c]
        head[c] = i
    pairs = np.empty((0, 2), dtype=np.int64)
    for fill in range(2):
        k = 0
        for cx in range(ncell):
            for cy in range(ncell):
                c = cx * ncell + cy
                for ox in range(-1, 2):
                    for oy in range(-1, 2):
                        c2 = ((cx + ox) % ncell) * ncell + (cy + oy) % ncell
                        # Each unordered cell pair once: own cell (i < j), and c2 > c.
                        if c2 < c:
                            continue
                        i = head[c]
                        while i >= 0:
                            j = head[c2]
                            while j >= 0:
                                if c2 != c or j > i:
                                    dx = _wrap(x[j, 0] - x[i, 0], box)
                                    dy = _wrap(x[j, 1] - x[i, 1], box)
                                    lim = radii[i] + radii[j] + skin
                                    if dx * dx + dy * dy < lim * lim:
                                        if fill == 1:
                                            pairs[k, 0] = min(i, j)
                                            pairs[k, 1] = max(i, j)
                                        k += 1
                                j = nxt[j]
                            i = nxt[i]
        if fill == 0:
            pairs = np.empty((k, 2), dtype=np.int64)
    return pairs


@njit
def _pair_vectors(x, box, pairs):
    """Minimum-image vectors ``x_j - x_i`` of the listed pairs, shape (m, 2)."""
    d = np.empty((pairs.shape[0], 2))
    for k in range(pairs.shape[0]):
        i = pairs[k, 0]
        j = pairs[k, 1]
        d[k, 0] = _wrap(x[j, 0] - x[i, 0], box)
        d[k, 1] = _wrap(x[j, 1] - x[i, 1], box)
    return d


@njit
def _touching_lengths(radii, pairs):
    """``R_ij = r_i + r_j`` of the listed pairs, shape (m,): fixed while the pair list is."""
    rij = np.empty(pairs.shape[0])
    for k in range(pairs.shape[0]):
        rij[k] = radii[pairs[k, 0]] + radii[pairs[k, 1]]
    return rij


@njit
def _work_arrays(m):
    """Per-pair scratch of :func:`_forces_relative`: separations x, y; force x, y; energy."""
    return np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)


@njit(error_model="numpy")
def _pair_force_terms(sx, sy, rij, fx, fy, e2):
    """Force of each pair on its bead j, ``(fx, fy)``, and its energy ``e2``; 0 if not touching.

    Compiled with numba's ``error_model="numpy"``: without its zero-division branch LLVM
    vectorises this loop (about 8x faster than the scalar loop on AVX-512). The price is that
    coincident centres (r = 0) give NaN instead of raising; :func:`_max_norm` refuses it.
    """
    for k in range(sx.shape[0]):
        dx = sx[k]
        dy = sy[k]
        r2 = dx * dx + dy * dy
        r = np.sqrt(r2)
        delta = 1.0 - r / rij[k]
        fr = 2.0 * delta / (rij[k] * r)
        touching = r2 < rij[k] * rij[k]
        fx[k] = fr * dx if touching else 0.0
        fy[k] = fr * dy if touching else 0.0
        e2[k] = delta * delta if touching else 0.0


@njit
def _forces_relative(u, pairs, d_ref, rij, work, f):
    """Harmonic forces into f (N, 2) from displacements ``u`` since the pair list was built.

    The pair vector is ``d_ref + (u_j - u_i)``: the displacements are small, so their difference
    keeps the round-off of a unit length (~1e-16) instead of that of the box (L ~ sqrt(N)).
    Three passes (gather the separations, the vectorised force terms, scatter them in pair
    order) give the forces and energy of one fused loop bit for bit, faster: the gather and the
    scatter cannot be vectorised, the square root and the two divisions can.
    Returns the energy.
    """
    sx, sy, fx, fy, e2 = work
    _pair_separations(u, pairs, d_ref, sx, sy)
    _pair_force_terms(sx, sy, rij, fx, fy, e2)
    return _scatter_forces(pairs, fx, fy, e2, f)


@njit
def _pair_separations(u, pairs, d_ref, sx, sy):
    """``(sx, sy)[k] = d_ref[k] + (u_j - u_i)`` of each listed pair (i, j)."""
    for k in range(pairs.shape[0]):
        i = pairs[k, 0]
        j = pairs[k, 1]
        sx[k] = d_ref[k, 0] + (u[j, 0] - u[i, 0])
        sy[k] = d_ref[k, 1] + (u[j, 1] - u[i, 1])


@njit
def _scatter_forces(pairs, fx, fy, e2, f):
    """Net forces into f (N, 2) from the pairs' terms, added in pair order; the energy."""
    f[:] = 0.0
    energy = 0.0
    for k in range(pairs.shape[0]):
        i = pairs[k, 0]
        j = pairs[k, 1]
        f[i, 0] -= fx[k]
        f[i, 1] -= fy[k]
        f[j, 0] += fx[k]
        f[j, 1] += fy[k]
        energy += e2[k]
    return energy


@njit
def _max_norm(f):
    """Largest |f_i|; a NaN force (coincident bead centres) raises ConvergenceError."""
    m = 0.0
    for i in range(f.shape[0]):
        v = f[i, 0] * f[i, 0] + f[i, 1] * f[i, 1]
        if v > m:
            m = v
        elif v != v:
            raise ConvergenceError("FIRE: a net force is NaN (two bead centres coincide?)")
    return np.sqrt(m)


@njit
def _fire_minimise(x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop=0.0):
    """Minimise the harmonic energy by FIRE 2.0 until max_i |F_i| < ftol (or E < e_stop).

    Parameters
    ----------
    x : ndarray, shape (N, 2), float64
        Positions (diameters); updated in place and wrapped into [0, box) on every rebuild.
    radii : ndarray, shape (N,), float64
    box : float
        Side of the periodic square box.
    ftol : float
        Convergence threshold on the largest net force on any bead (eps per diameter).
    dt0, dt_max : float
        Initial and largest time step (units with mass 1, eps 1, diameter 1).
    max_steps : int
        Step budget for this minimisation.
    skin : float
        Verlet skin (diameters); the pair list is rebuilt when a bead has moved skin / 2.
    e_stop : float
        Stop with UNJAMMED once the energy falls below this (0 disables). Near jamming an
        unjammed state can take millions of steps to shed its last 1e-13 of overlap; by
        Cauchy-Schwarz its virial pressure is below ``sqrt(3 N E) / A`` already.

    Returns
    -------
    status : int
        CONVERGED, STEP_BUDGET, STALLED (too many consecutive uphill steps) or UNJAMMED.
    steps : int
    max_force : float
        Largest net force on a bead at exit.
    energy : float
    rebuilds : int
        Number of pair-list builds.
    """
    n = x.shape[0]
    _wrap_into_box(x, box)
    # Beads move by u from x_ref, where the pair list and its minimum-image vectors d_ref were
    # taken: forces from d_ref + (u_j - u_i) resolve displacements far below the round-off of
    # absolute positions (ulp(L) ~ 1e-14 at N = 8,192), so ftol can go to ~1e-15.
    pairs = _candidate_pairs(x, radii, box, skin)
    d_ref = _pair_vectors(x, box, pairs)
    rij = _touching_lengths(radii, pairs)
    work = _work_arrays(pairs.shape[0])
    rebuilds = 1
    x_ref = x.copy()
    u = np.zeros_like(x)
    half2 = (0.5 * skin) ** 2
    f = np.zeros_like(x)
    v = np.zeros_like(x)
    energy = _forces_relative(u, pairs, d_ref, rij, work, f)
    fmax = _max_norm(f)
    if fmax < ftol:
        return CONVERGED, 0, fmax, energy, rebuilds
    dt = dt0
    dt_min = 0.02 * dt0
    alpha = _ALPHA0
    n_pos = 0
    n_neg = 0
    for step in range(1, max_steps + 1):
        power = 0.0
        for i in range(n):
            power += f[i, 0] * v[i, 0] + f[i, 1] * v[i, 1]
        if power > 0.0:
            n_pos += 1
            n_neg = 0
            if n_pos > _N_DELAY:
                dt = min(dt * _F_INC, dt_max)
                alpha *= _F_ALPHA
        else:
            n_pos = 0
            n_neg += 1
            if n_neg > _N_NEG_MAX:
                _absolute(x, x_ref, u, box)
                return STALLED, step, fmax, energy, rebuilds
            if step > _N_DELAY:
                dt = max(dt * _F_DEC, dt_min)
                alpha = _ALPHA0
            # Step back half a step (FIRE 2.0) and stop.
            for i in range(n):
                u[i, 0] -= 0.5 * dt * v[i, 0]
                u[i, 1] -= 0.5 * dt * v[i, 1]
                v[i, 0] = 0.0
                v[i, 1] = 0.0
        # Semi-implicit Euler with FIRE velocity mixing.
        vnorm = 0.0
        fnorm = 0.0
        for i in range(n):
            v[i, 0] += dt * f[i, 0]
            v[i, 1] += dt * f[i, 1]
            vnorm += v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
            fnorm += f[i, 0] * f[i, 0] + f[i, 1] * f[i, 1]
        if fnorm > 0.0:
            scale = alpha * np.sqrt(vnorm / fnorm)
            for i in range(n):
                v[i, 0] = (1.0 - alpha) * v[i, 0] + scale * f[i, 0]
                v[i, 1] = (1.0 - alpha) * v[i, 1] + scale * f[i, 1]
        moved2 = 0.0
        for i in range(n):
            u[i, 0] += dt * v[i, 0]
            u[i, 1] += dt * v[i, 1]
            d2 = u[i, 0] * u[i, 0] + u[i, 1] * u[i, 1]
            if d2 > moved2:
                moved2 = d2
        if moved2 > half2:
            _absolute(x, x_ref, u, box)
            pairs = _candidate_pairs(x, radii, box, skin)
            d_ref = _pair_vectors(x, box, pairs)
            rij = _touching_lengths(radii, pairs)
            work = _work_arrays(pairs.shape[0])
            rebuilds += 1
            _restart_from(x, x_ref, u)
        energy = _forces_relative(u, pairs, d_ref, rij, work, f)
        fmax = _max_norm(f)
        if fmax < ftol or energy < e_stop:
            _absolute(x, x_ref, u, box)
            code = CONVERGED if fmax < ftol else UNJAMMED
            return code, step, fmax, energy, rebuilds
    _absolute(x, x_ref, u, box)
    return STEP_BUDGET, max_steps, fmax, energy, rebuilds


@njit
def _restart_from(x, x_ref, u):
    """x_ref = x and u = 0: the displacements count from here (after a pair-list build)."""
    for i in range(x.shape[0]):
        x_ref[i, 0] = x[i, 0]
        x_ref[i, 1] = x[i, 1]
        u[i, 0] = 0.0
        u[i, 1] = 0.0


@njit
def _absolute(x, x_ref, u, box):
    """x = x_ref + u, wrapped into [0, box)."""
    # Loops here and in _restart_from, not ``x[:, :] = x_ref + u`` and slice assignments:
    # the same values, and numba compiles each of those with a shape check and its error
    # message, which took more than half of the kernel's first compile.
    for i in range(x.shape[0]):
        x[i, 0] = x_ref[i, 0] + u[i, 0]
        x[i, 1] = x_ref[i, 1] + u[i, 1]
    _wrap_into_box(x, box)


@njit
def _wrap_into_box(x, box):
    for i in range(x.shape[0]):
        for a in range(2):
            x[i, a] -= box * np.floor(x[i, a] / box)


@njit
def overlapping_pairs(x, radii, box):
    """Pairs (i < j) with r_ij < R_ij and their relative overlaps ``1 - r_ij / R_ij``.

    Returns
    -------
    pairs : ndarray, shape (m, 2), int64
    overlap : ndarray, shape (m,), float64
    """
    cand = _candidate_pairs(x, radii, box, 0.0)
    overlap = np.empty(cand.shape[0])
    for k in range(cand.shape[0]):
        i = cand[k, 0]
        j = cand[k, 1]
        dx = _wrap(x[j, 0] - x[i, 0], box)
        dy = _wrap(x[j, 1] - x[i, 1], box)
        overlap[k] = 1.0 - np.sqrt(dx * dx + dy * dy) / (radii[i] + radii[j])
    return cand, overlap


@njit
def pair_forces(x, radii, box, pairs):
    """Net harmonic force on each bead from the listed pairs only, shape (N, 2): FIRE's force
    pass (:func:`_forces_relative`) on the minimum-image pair vectors of ``x``."""
    f = np.zeros_like(x)
    _forces_relative(np.zeros_like(x), pairs, _pair_vectors(x, box, pairs),
                     _touching_lengths(radii, pairs), _work_arrays(pairs.shape[0]), f)  # fmt: skip
    return f


#: Typical first-call compile time of the FIRE kernel and its callees on one core (seconds).
_FIRE_COMPILE_S = 6.0


def fire_minimise(x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop=0.0):
    """The FIRE kernel (:func:`_fire_minimise`, same arguments and returns), announcing on
    stderr its compilation when the numba cache does not hold it yet."""
    with first_use(_fire_minimise, "the FIRE kernel", _FIRE_COMPILE_S):
        return _fire_minimise(x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop)
