"""Sequential-deposition packs (paper Sec. III): beads added one by one at the lowest stable spot.

Each new bead goes to the lowest position in the pack at which it touches exactly two beads (its
*supports*) without overlapping any bead, onto a bumpy floor of fixed beads, periodic in x, with no
gravity. Every deposited bead therefore brings exactly two contacts, and the contact matrix M (rows
for deposited beads only) is square, ``2 N x 2 N``, and block triangular in deposition order with
the invertible 2 x 2 blocks ``[n_1 n_2]`` of each bead's two support normals: M is invertible.

Stability rule
--------------
A position is accepted only if a downward force on the new bead can be balanced by compressive
forces from its two supports: the new centre's x lies strictly between the supports' x (minimum
image) and the centre lies above the line through the supports' centres. This is the upper
intersection of the two "inflated" circles (radii ``r_i + r`` and ``r_j + r``) with the x test.

Where a bead may go
-------------------
By default (``placement="from_above"``) a position counts only if the bead can be lowered
straight down onto it without meeting any bead on the way; both supports then lie below the new
centre. The paper's literal wording ("the lowest point in the system where they will have
exactly two contacts") is ``placement="anywhere"``: the lowest position anywhere, even inside a
closed void. The two agree for small size ratios, but for wide size distributions the literal
rule drops small beads into voids far below the surface (for polydisperse alpha = 6, about 13 %
of the beads, some 50 diameters deep), which no deposition process does. Sometimes no position is
reachable by a vertical drop, because every valley of the surface is a slot under an overhang;
the bead then takes the lowest stable position among the beads not yet buried or shadowed
(below), without the drop test. Such beads are listed in ``info["fallback_beads"]``. This needs
a few valleys at once, so it depends on the width: measured over 5 x 1000 beads, bidisperse
alpha = 6 has 18 % fallbacks at width 12, 1.6 % at width 20 and none at width 40; alpha = 3 and
3.5 have 0.04 % at width 12 and none from width 20; polydisperse alpha = 6 and bidisperse
alpha <= 2 have none. A placement by true reachability (the lowest stable vertex on the outer
boundary of the union of inflated disks) would remove the fallback; it is not implemented.

Speed
-----
Only beads that a bead of the smallest radius can still touch ("exposed" beads) can be supports. A
bead whose circle of candidate centres (radius ``r_i + r_min``) is covered by the exclusion arcs
of its neighbours and of the region below the floor is *buried*: if the smallest bead cannot
touch it, no bead can (shrink any touching disk towards the touching point and it stays clear of
every other bead), and beads are only ever added, so buried beads stay buried. The exposed set is
about a surface layer, so a deposition costs O(width) rather than O(N^2). With
``placement="from_above"`` a bead is also dropped once beads above it (higher than its top plus
the largest radius) cover, in x, every vertical path down onto it. Both tests are conservative
(arcs and intervals are shrunk by a round-off margin), so pruning never changes a placement
(the fallback search is, by its definition above, over the pruned set); the tests compare with
an independent brute-force replay.

Why one long module: the deposition builder and its numba kernels (candidate search, contact
tests, floor construction) are one algorithm; the kernels are private to it.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from isostatic.errors import InvalidArgumentError
from isostatic.network import ContactNetwork
from isostatic.packs._jit import first_use, njit
from isostatic.seeding import as_generator

__all__ = ["DISPERSITIES", "FLOORS", "PLACEMENTS", "minimum_width", "sequential"]

DISPERSITIES = ("bidisperse", "polydisperse")
FLOORS = ("bumpy", "flat", "drawn")
PLACEMENTS = ("from_above", "anywhere")

#: Width requirement in largest nominal diameters (keeps minimum-image neighbour searches exact).
_WIDTH_IN_LARGE_DIAMETERS = 6.0
#: Floor centre spacing lies in ``1 + [lo, hi] * d_min``; neighbouring centres are at most
#: ``1 + _FLOOR_MAX_GAP * d_min`` apart, so every floor gap is narrower than the smallest bead.
_FLOOR_SPACING = (0.1, 0.6)
_FLOOR_MAX_GAP = 0.8
#: Vertical jitter of the bumpy floor is capped at half a floor diameter.
_FLOOR_MAX_JITTER = 0.5

STABILITY_RULE = (
    "new centre's x strictly between its two supports' x (minimum image) and the centre above the "
    "line through the supports' centres: a downward force on the bead is balanced by compressive "
    "support forces"
)
PACKING_FRACTION_DEFINITION = (
    "area of all disks inside the horizontal band [y_lo, y_hi] divided by width * (y_hi - y_lo), "
    "with y_lo = highest floor-bead top + 1 diameter and y_hi = 2 diameters below the lowest of "
    "the column maxima of bead tops (columns at least one largest diameter wide); exact "
    "disk-band intersection areas; NaN if the band is thinner than 1 diameter"
)


# ---------------------------------------------------------------------------------- kernels
#: Typical first-call compile time of the deposition kernel and its callees on one core (s).
_DEPOSIT_COMPILE_S = 8.0


@njit
def _wrap(dx, width):
    return dx - width * math.floor(dx / width + 0.5)


@njit
def _order_of_starts(buf, m):
    """Indices that sort ``buf[:m, 0]`` (the starts of m intervals), shape (m,).

    An insertion sort: m is a bead's neighbour count (tens at most), and numba's np.argsort
    cost about 3 s of the kernel's first compile. Callers sweep the intervals in this order,
    and their result does not depend on how equal starts are ordered.
    """
    order = np.empty(m, dtype=np.int64)
    for t in range(m):
        key = buf[t, 0]
        q = t
        while q > 0 and buf[order[q - 1], 0] > key:
            order[q] = order[q - 1]
            q -= 1
        order[q] = t
    return order


@njit
def _is_buried(i, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, r_probe, y_base, buf):
    """True if no disk of radius r_probe can touch bead i without overlapping another bead.

    The candidate centres lie on the circle of radius ``r_i + r_probe``; each neighbour and the
    region below ``y_base`` (where no centre can be) exclude an arc. Arcs are shrunk by a margin
    so that round-off can only keep a bead exposed, never bury an exposed one.
    """
    eps = 1e-9
    two_pi = 2.0 * math.pi
    a = r[i] + r_probe
    n_arcs = 0
    # Region below the floor: centre y < y_base excluded.
    s = (y_base - y[i]) / a
    if s >= 1.0:
        return True
    if s > -1.0:
        w = math.acos(-s) - eps
        if w > 0.0:
            buf[n_arcs, 0] = -0.5 * math.pi - w
            buf[n_arcs, 1] = -0.5 * math.pi + w
            n_arcs += 1
    cix = int(x[i] / cell_w) % nx
    ciy = int(y[i] / cell_h)
    for dcx in range(-2, 3):
        cx = (cix + dcx) % nx
        for dcy in range(-2, 3):
            cy = ciy + dcy
            if cy < 0 or cy >= ny:
                continue
            k = head[cy * nx + cx]
            while k != -1:
                if k != i:
                    dx = _wrap(x[k] - x[i], width)
                    dy = y[k] - y[i]
                    b = r[k] + r_probe
                    d2 = dx * dx + dy * dy
                    if d2 < (a + b) * (a + b):
                        d = math.sqrt(d2)
                        c = (a * a + d2 - b * b) / (2.0 * a * d)
                        if c < 1.0:
                            if c <= -1.0:
                                return True
                            w = math.acos(c) - eps
                            if w > 0.0:
                                if n_arcs + 1 >= buf.shape[0]:
                                    return False  # too crowded to judge: stay exposed
                                phi = math.atan2(dy, dx)
                                buf[n_arcs, 0] = phi - w
                                buf[n_arcs, 1] = phi + w
                                n_arcs += 1
                k = nxt[k]
    if n_arcs == 0:
        return False
    # Normalise to [0, 2 pi), splitting arcs that wrap.
    m = n_arcs
    for t in range(n_arcs):
        lo = buf[t, 0] % two_pi
        hi = lo + (buf[t, 1] - buf[t, 0])
        if hi > two_pi:
            if m >= buf.shape[0]:
                return False
            buf[m, 0] = 0.0
            buf[m, 1] = hi - two_pi
            m += 1
            hi = two_pi
        buf[t, 0] = lo
        buf[t, 1] = hi
    order = _order_of_starts(buf, m)
    reach = 0.0
    for t in range(m):
        lo = buf[order[t], 0]
        if lo > reach:
            return False
        hi = buf[order[t], 1]
        if hi > reach:
            reach = hi
    return reach >= two_pi


@njit
def _lowest_support(rr, act_list, n_act, active, x, y, r, head, nxt, nx, ny, cell_w, cell_h,
                    width, overlap_tol, drop, top_row):  # fmt: skip
    """Lowest stable position of a bead of radius ``rr`` on two exposed beads (i < j).

    With ``drop``, only positions reachable by a vertical drop (:func:`_clear_above`) count.
    Returns ``(best_y, best_x, best_i, best_j, n_tested)``; ``best_i = -1`` when there is none.
    """
    best_y = np.inf
    best_x = 0.0
    best_i = -1
    best_j = -1
    n_tested = 0
    for ai in range(n_act):
        i = act_list[ai]
        cix = int(x[i] / cell_w) % nx
        ciy = int(y[i] / cell_h)
        a = r[i] + rr
        for dcx in range(-2, 3):
            cx = (cix + dcx) % nx
            for dcy in range(-2, 3):
                cy = ciy + dcy
                if cy < 0 or cy >= ny:
                    continue
                j = head[cy * nx + cx]
                while j != -1:
                    if j > i and active[j]:
                        dx = _wrap(x[j] - x[i], width)
                        dy = y[j] - y[i]
                        b = r[j] + rr
                        d2 = dx * dx + dy * dy
                        if dx != 0.0 and d2 < (a + b) * (a + b):
                            d = math.sqrt(d2)
                            if d > abs(a - b):
                                ex = dx / d
                                ey = dy / d
                                ell = (a * a - b * b + d2) / (2.0 * d)
                                h2 = a * a - ell * ell
                                if h2 > 0.0:
                                    h = math.sqrt(h2)
                                    # Normal on the upper side of the left-to-right line.
                                    if ex > 0.0:
                                        qx, qy = -ey, ex
                                    else:
                                        qx, qy = ey, -ex
                                    px = ell * ex + h * qx  # relative to bead i
                                    py = y[i] + ell * ey + h * qy
                                    if px * (px - dx) < 0.0 and py < best_y:
                                        pxw = (x[i] + px) % width
                                        n_tested += 1
                                        if not _overlaps(
                                            pxw, py, rr, i, j, x, y, r, head, nxt, nx, ny,
                                            cell_w, cell_h, width, overlap_tol,
                                        ) and (
                                            not drop
                                            or _clear_above(
                                                pxw, py, rr, x, y, r, head, nxt, nx, top_row,
                                                cell_w, cell_h, width,
                                            )
                                        ):  # fmt: skip
                                            best_y = py
                                            best_x = pxw
                                            best_i = i
                                            best_j = j
                    j = nxt[j]
    return best_y, best_x, best_i, best_j, n_tested


@njit
def _bury_near(row, cix, active, act_list, act_pos, n_act, x, y, r, head, nxt, nx, ny,
               cell_w, cell_h, width, r_probe, y_base, r_max, from_above, buf):  # fmt: skip
    """Drop from the exposed set the beads that the new bead (cell ``row``, ``cix``) buried.

    Only beads near the new one can have become buried (within two cells) or shadowed (up to
    three rows below it). Returns the new size of the exposed set.
    """
    for dcx in range(-2, 3):
        cx = (cix + dcx) % nx
        for dcy in range(-3, 3):
            cy = row + dcy
            if cy < 0 or cy >= ny:
                continue
            k = head[cy * nx + cx]
            while k != -1:
                if active[k]:
                    buried = dcy >= -2 and _is_buried(
                        k, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, r_probe,
                        y_base, buf,
                    )  # fmt: skip
                    if not buried and from_above:
                        buried = _is_shadowed(
                            k, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, r_probe,
                            r_max, buf,
                        )  # fmt: skip
                    if buried:
                        active[k] = False
                        p = act_pos[k]
                        last = act_list[n_act - 1]
                        act_list[p] = last
                        act_pos[last] = p
                        act_pos[k] = -1
                        n_act -= 1
                k = nxt[k]
    return n_act


@njit
def _all_beads(fx, fy, fr, r_new):
    """Positions (floor first; the deposited beads' still unset) and radii of all beads."""
    nf = fx.size
    x = np.empty(nf + r_new.size)
    y = np.empty(nf + r_new.size)
    r = np.empty(nf + r_new.size)
    # Element loops instead of slice assignments here and in _deposit: the same values, and
    # numba compiles an array-to-array slice assignment with a shape check and its error
    # message, a large part of the first compile (a fresh install pays it in its first build).
    for k in range(nf):
        x[k] = fx[k]
        y[k] = fy[k]
        r[k] = fr[k]
    for k in range(r_new.size):
        r[nf + k] = r_new[k]
    return x, y, r


@njit
def _deposit(r_new, fx, fy, fr, width, r_probe, y_base, overlap_tol, from_above):
    """Deposit beads of radii ``r_new`` in order onto the floor ``(fx, fy, fr)``.

    Returns positions of all beads (floor first), the two supports of each deposited bead, the
    number of candidate positions tested for overlap, and the largest exposed-set size.
    """
    nf = fx.size
    n = r_new.size
    ntot = nf + n
    x, y, r = _all_beads(fx, fy, fr, r_new)
    r_max = max(fr.max(), r_new.max()) if n > 0 else fr.max()
    # Cells at least one largest diameter on a side: overlap partners lie within one cell,
    # support partners and arc neighbours within two.
    nx = int(width // (2.0 * r_max))
    cell_w = width / nx
    cell_h = 2.0 * r_max
    ny = int((fy.max() + fr.max()) / cell_h) + 8
    head = np.full(nx * ny, -1, dtype=np.int64)
    nxt = np.full(ntot, -1, dtype=np.int64)
    active = np.zeros(ntot, dtype=np.bool_)
    act_list = np.empty(ntot, dtype=np.int64)
    act_pos = np.full(ntot, -1, dtype=np.int64)
    # int64 from the start: from the literal 0, numba compiled _lowest_support (which takes
    # n_act and top_row) once for the literals and once for int64.
    n_act = np.int64(0)
    buf = np.empty((512, 2))
    supports = np.empty((n, 2), dtype=np.int64)
    n_tested = 0
    fell_back = np.zeros(n, dtype=np.bool_)
    max_active = 0

    top_row = np.int64(0)
    for k in range(nf):
        top_row = max(top_row, int(y[k] / cell_h))
        c = (int(y[k] / cell_h)) * nx + int(x[k] / cell_w) % nx
        nxt[k] = head[c]
        head[c] = k
    for k in range(nf):
        if not _is_buried(
            k, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, r_probe, y_base, buf
        ):
            active[k] = True
            act_pos[k] = n_act
            act_list[n_act] = k
            n_act += 1

    for t in range(n):
        m = nf + t
        rr = r[m]
        if n_act > max_active:
            max_active = n_act
        # First try positions reachable by a vertical drop; if there is none (every valley
        # is a slot under an overhang), take the lowest stable position among the beads
        # still exposed and unshadowed (counted as a fallback).
        for attempt in range(2):
            drop = from_above and attempt == 0
            if n_act > max_active:
                max_active = n_act
            best_y, best_x, best_i, best_j, tested = _lowest_support(
                rr, act_list, n_act, active, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width,
                overlap_tol, drop, top_row,
            )  # fmt: skip
            n_tested += tested
            if best_i >= 0 or not from_above:
                break
            fell_back[t] = True
        if best_i < 0:
            # Not seen in practice; signal it instead of returning a wrong pack.
            for q in range(t, n):
                supports[q, 0] = -1
                supports[q, 1] = -1
            return x, y, supports, n_tested, max_active, fell_back, t
        x[m] = best_x
        y[m] = best_y
        supports[t, 0] = best_i
        supports[t, 1] = best_j
        row = int(best_y / cell_h)
        if row >= ny:
            new_ny = max(2 * ny, row + 8)
            new_head = np.full(nx * new_ny, -1, dtype=np.int64)
            for q in range(nx * ny):
                new_head[q] = head[q]
            head = new_head
            ny = new_ny
        top_row = max(top_row, row)
        c = row * nx + int(best_x / cell_w) % nx
        nxt[m] = head[c]
        head[c] = m
        active[m] = True
        act_pos[m] = n_act
        act_list[n_act] = m
        n_act += 1
        n_act = _bury_near(
            row, int(best_x / cell_w) % nx, active, act_list, act_pos, n_act, x, y, r, head,
            nxt, nx, ny, cell_w, cell_h, width, r_probe, y_base, r_max, from_above, buf,
        )  # fmt: skip
    return x, y, supports, n_tested, max_active, fell_back, n


@njit
def _is_shadowed(i, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, r_probe, r_big, buf):
    """True if beads high above bead i block every vertical path down onto any bead touching it.

    A centre p touching i has ``|p_x - x_i| <= r_i + r`` and ``p_y <= y_i + r_i + r``; a bead k
    with ``y_k > y_i + r_i + r_big`` blocks p's vertical path iff ``|x_k - p_x| < r_k + r``. If
    the intervals ``x_k +- (r_k + r_probe)`` of such beads cover ``x_i +- (r_i + r_big)``, no
    bead with radius in [r_probe, r_big] can ever be lowered onto i. Intervals are shrunk by a
    round-off margin (conservative), and only beads in a band above the threshold are used.
    """
    eps = 1e-9
    thr = y[i] + r[i] + r_big
    half = r[i] + r_big
    row0 = int(thr / cell_h)
    if row0 >= ny:
        return False
    cix = int(x[i] / cell_w) % nx
    n_int = 0
    for cy in range(row0, min(row0 + 3, ny)):
        for dcx in range(-2, 3):
            cx = (cix + dcx) % nx
            k = head[cy * nx + cx]
            while k != -1:
                if y[k] > thr:
                    dx = _wrap(x[k] - x[i], width)
                    b = r[k] + r_probe - eps
                    if dx + b > -half and dx - b < half:
                        if n_int >= buf.shape[0]:
                            return False
                        buf[n_int, 0] = dx - b
                        buf[n_int, 1] = dx + b
                        n_int += 1
                k = nxt[k]
    if n_int == 0:
        return False
    order = _order_of_starts(buf, n_int)
    reach = -half
    for t in range(n_int):
        lo = buf[order[t], 0]
        if lo > reach:
            return False
        hi = buf[order[t], 1]
        if hi > reach:
            reach = hi
            if reach > half:
                return True
    return False


@njit
def _clear_above(px, py, rr, x, y, r, head, nxt, nx, top_row, cell_w, cell_h, width):
    """True if a disk of radius rr lowered straight down onto (px, py) meets no bead on the way.

    The centre's path is the upward vertical ray from (px, py); it enters bead k's inflated disk
    (radius r_k + rr) iff |dx| < r_k + rr and y_k > py, given that (px, py) is outside it.
    """
    cix = int(px / cell_w) % nx
    ciy = int(py / cell_h)
    for cy in range(max(ciy, 0), top_row + 1):
        for dcx in range(-1, 2):
            cx = (cix + dcx) % nx
            k = head[cy * nx + cx]
            while k != -1:
                if y[k] > py:
                    dx = _wrap(x[k] - px, width)
                    if abs(dx) < rr + r[k]:
                        return False
                k = nxt[k]
    return True


@njit
def _overlaps(px, py, rr, i, j, x, y, r, head, nxt, nx, ny, cell_w, cell_h, width, tol):
    cix = int(px / cell_w) % nx
    ciy = int(py / cell_h)
    for dcx in range(-1, 2):
        cx = (cix + dcx) % nx
        for dcy in range(-1, 2):
            cy = ciy + dcy
            if cy < 0 or cy >= ny:
                continue
            k = head[cy * nx + cx]
            while k != -1:
                if k != i and k != j:
                    dx = _wrap(x[k] - px, width)
                    dy = y[k] - py
                    s = rr + r[k] - tol
                    if dx * dx + dy * dy < s * s:
                        return True
                k = nxt[k]
    return False


# ---------------------------------------------------------------------------------- helpers
def _nominal_diameters(alpha: float) -> tuple[float, float]:
    """Smallest and largest diameters of the size distribution before rescaling."""
    big_r = 1.0 / (1.0 + alpha)
    return 2.0 * big_r, 2.0 * alpha * big_r


def minimum_width(alpha: float) -> float:
    """Smallest accepted ``width`` (mean diameters) for size ratio ``alpha``.

    The larger of ``6 * d_max`` (so that every neighbour search of two largest diameters is
    resolved by the minimum image) and the width for which a floor with centre spacing in
    ``1 + [0.1, 0.6] d`` always exists, ``(1 + 0.1 d)(1 + 0.6 d) / (0.5 d)`` with
    ``d = 0.9 d_min`` (margin for the rescaling of a sample's radii); ``d_min = 2 / (1 + alpha)``
    and ``d_max = 2 alpha / (1 + alpha)``.
    """
    d_min, d_max = _nominal_diameters(alpha)
    d_min *= 0.9
    lo, hi = _FLOOR_SPACING
    floor_need = (1.0 + lo * d_min) * (1.0 + hi * d_min) / ((hi - lo) * d_min)
    return max(_WIDTH_IN_LARGE_DIAMETERS * d_max, floor_need)


def _validate(n_beads, width, alpha, dispersity, floor, overlap_tol, placement, seed) -> None:
    if isinstance(n_beads, bool) or not isinstance(n_beads, (int, np.integer)) or n_beads < 1:
        raise InvalidArgumentError(f"n_beads must be an integer >= 1; got n_beads={n_beads!r}")
    if isinstance(alpha, bool) or not isinstance(alpha, (int, float, np.integer, np.floating)):
        raise InvalidArgumentError(f"alpha must be a finite real number >= 1; got alpha={alpha!r}")
    if not math.isfinite(float(alpha)) or float(alpha) < 1.0:
        raise InvalidArgumentError(f"alpha must be a finite real number >= 1; got alpha={alpha!r}")
    if dispersity not in DISPERSITIES:
        raise InvalidArgumentError(
            f"dispersity must be one of {DISPERSITIES}; got dispersity={dispersity!r}"
        )
    if floor not in FLOORS:
        raise InvalidArgumentError(f"floor must be one of {FLOORS}; got floor={floor!r}")
    if isinstance(width, bool) or not isinstance(width, (int, float, np.integer, np.floating)):
        raise InvalidArgumentError(f"width must be a finite real number; got width={width!r}")
    w_min = minimum_width(float(alpha))
    if not math.isfinite(float(width)) or float(width) < w_min:
        raise InvalidArgumentError(
            f"width must be finite and at least {w_min:.4g} mean diameters for alpha={alpha!r} "
            f"(6 largest diameters, or what a floor narrower than the smallest bead needs); "
            f"got width={width!r}"
        )
    if not (isinstance(overlap_tol, (int, float)) and 0.0 <= overlap_tol <= 1e-6):
        raise InvalidArgumentError(
            f"overlap_tol must be a number in [0, 1e-6]; got overlap_tol={overlap_tol!r}"
        )
    if placement not in PLACEMENTS:
        raise InvalidArgumentError(
            f"placement must be one of {PLACEMENTS}; got placement={placement!r}"
        )
    if seed is None:
        raise InvalidArgumentError(
            "seed is required (int, SeedSequence or Generator); got seed=None"
        )


def _draw_radii(rng: np.random.Generator, n_beads: int, alpha: float, dispersity: str):
    big_r = 1.0 / (1.0 + alpha)
    if dispersity == "bidisperse":
        n_small = n_beads // 2
        if n_beads % 2:
            n_small += int(rng.integers(2))  # the odd bead is small or large at random
        radii = np.full(n_beads, alpha * big_r)
        radii[:n_small] = big_r
        radii = rng.permutation(radii)
    else:
        radii = rng.uniform(big_r, alpha * big_r, size=n_beads)
    # The package's unit is the mean diameter of the beads present: rescale the sample
    # (a no-op up to round-off for an even bidisperse pack).
    scale = 1.0 / (2.0 * float(np.mean(radii)))
    return radii * scale, scale


def _make_floor(rng: np.random.Generator, width: float, d_min: float, floor: str):
    lo, hi = _FLOOR_SPACING
    n_floor = math.ceil(width / (1.0 + hi * d_min))
    spacing = width / n_floor
    if not (1.0 + lo * d_min <= spacing <= 1.0 + hi * d_min):
        raise InvalidArgumentError(
            f"width={width!r} is too small for a floor whose gaps are narrower than the smallest "
            f"bead (diameter {d_min:.4g}); use a larger width"
        )
    if floor == "bumpy":
        jitter = min(_FLOOR_MAX_JITTER, math.sqrt((1.0 + _FLOOR_MAX_GAP * d_min) ** 2 - spacing**2))
        dy = rng.uniform(0.0, jitter, size=n_floor)
    else:
        jitter = 0.0
        dy = np.zeros(n_floor)
    fx = (np.arange(n_floor) + 0.5) * spacing
    fy = 0.5 + dy
    fr = np.full(n_floor, 0.5)
    return fx, fy, fr, spacing, jitter


def _make_drawn_floor(
    rng: np.random.Generator,
    width: float,
    d_min: float,
    alpha: float,
    dispersity: str,
    rescale: float,
):
    """Floor beads with radii drawn from the pack's own size distribution.

    Radii: small or large with probability 1/2 each (bidisperse) or uniform on [R, alpha R]
    (polydisperse), times the sample's ``rescale``. Surface gaps between x-neighbours are drawn in
    ``[0.1, 0.6] d_min`` and scaled to close the periodic width; centres at ``0.5 + U(0, 0.5)``,
    redrawn until every neighbouring pair's surface gap is at most ``0.8 d_min`` (so no deposited
    bead passes; after 200 tries all centres at 0.5, which satisfies it).
    """
    lo, hi = _FLOOR_SPACING
    g_lo, g_hi = lo * d_min, hi * d_min
    big_r = 1.0 / (1.0 + alpha)

    def one() -> float:
        if dispersity == "bidisperse":
            return rescale * big_r * (alpha if rng.integers(2) else 1.0)
        return rescale * float(rng.uniform(big_r, alpha * big_r))

    radii = [one(), one()]
    while True:
        r_new = one()
        if 2.0 * (sum(radii) + r_new) + (len(radii) + 1) * g_lo > width:
            break
        radii.append(r_new)
    fr = np.asarray(radii)
    n = fr.size
    slack = width - 2.0 * fr.sum() - n * g_lo
    if slack < 0 or slack > n * (g_hi - g_lo):
        raise InvalidArgumentError(
            f"width={width!r} is too small for a floor drawn from the size distribution "
            f"(alpha={alpha!r}): {n} floor beads leave a slack of {slack:.3g}; use a larger width"
        )
    for _ in range(200):
        u = rng.uniform(size=n)
        extra = slack * u / u.sum()
        if np.all(extra <= g_hi - g_lo):
            break
    else:
        extra = np.full(n, slack / n)
    gaps = g_lo + extra  # gap between bead k and bead k + 1 (cyclic)
    centre_steps = fr + np.roll(fr, -1) + gaps
    fx = np.concatenate([[0.0], np.cumsum(centre_steps[:-1])]) + fr[0]
    limit = (fr + np.roll(fr, -1) + _FLOOR_MAX_GAP * d_min) ** 2 - centre_steps**2
    jitter = _FLOOR_MAX_JITTER
    for _ in range(200):
        dy = rng.uniform(0.0, jitter, size=n)
        if np.all((dy - np.roll(dy, -1)) ** 2 <= limit):
            break
    else:
        dy = np.zeros(n)
    return np.mod(fx, width), 0.5 + dy, fr, float(np.mean(centre_steps)), jitter


def _band_area(yc: np.ndarray, rad: np.ndarray, y_lo: float, y_hi: float) -> float:
    def below(a):
        t = np.clip((a - yc) / rad, -1.0, 1.0)
        return rad**2 * (np.arccos(-t) + t * np.sqrt(1.0 - t**2))

    return float(np.sum(below(y_hi) - below(y_lo)))


def _bulk_packing_fraction(x, y, r, n_floor, width, d_max):
    floor_top = float(np.max(y[:n_floor] + r[:n_floor]))
    y_lo = floor_top + 1.0
    n_cols = max(1, int(width // d_max))
    tops = np.full(n_cols, floor_top)
    dep = slice(n_floor, None)
    cols = np.minimum((x[dep] / (width / n_cols)).astype(np.int64), n_cols - 1)
    np.maximum.at(tops, cols, y[dep] + r[dep])
    y_hi = float(np.min(tops)) - 2.0
    if y_hi - y_lo < 1.0:
        return float("nan"), y_lo, y_hi
    return _band_area(y, r, y_lo, y_hi) / (width * (y_hi - y_lo)), y_lo, y_hi


def _describe_seed(seed: Any) -> str:
    if isinstance(seed, np.random.Generator):
        bg = seed.bit_generator
        return f"numpy Generator ({type(bg).__name__}) with state {bg.state!r} at call"
    if isinstance(seed, np.random.SeedSequence):
        return f"SeedSequence(entropy={seed.entropy!r}, spawn_key={seed.spawn_key!r})"
    return f"int seed {int(seed)}"


# ---------------------------------------------------------------------------------- builder
def sequential(
    n_beads: int,
    width: float,
    alpha: float,
    dispersity: str = "bidisperse",
    seed: int | np.random.SeedSequence | np.random.Generator | None = None,
    *,
    floor: str = "bumpy",
    placement: str = "from_above",
    overlap_tol: float = 1e-10,
) -> ContactNetwork:
    """Build a sequential-deposition pack.

    Parameters
    ----------
    n_beads : int
        Number of deposited beads N >= 1 (floor beads come on top of these).
    width : float
        Periodic box width in mean diameters; at least :func:`minimum_width` ``(alpha)``
        (6 largest diameters, more for alpha above about 8).
    alpha : float
        Size ratio >= 1: radii ``R`` and ``alpha R`` (bidisperse, half each, order shuffled) or
        uniform on ``[R, alpha R]`` (polydisperse), ``R = 1 / (1 + alpha)`` so that the
        distribution's mean diameter is 1. The sample is then rescaled so that its mean diameter
        is exactly 1 (the package's length unit); the factor is ``info["radius_rescale"]``.
    dispersity : {"bidisperse", "polydisperse"}
    seed : int, SeedSequence or Generator
        Required. All random draws (radii, their order, floor heights) come from it.
    floor : {"bumpy", "flat", "drawn"}
        Floor beads of diameter 1, centres equally spaced in x (spacing in
        ``1 + [0.1, 0.6] d_min``) at heights ``0.5 + U(0, h)`` ("bumpy") or ``0.5`` ("flat"),
        with ``h`` chosen so that neighbouring floor centres are at most ``1 + 0.8 d_min`` apart.
        ``"drawn"``: a more irregular floor whose bead radii are drawn from the pack's own size
        distribution, surface gaps in ``[0.1, 0.6] d_min`` and centres at ``0.5 + U(0, 0.5)``
        with every surface gap at most ``0.8 d_min`` (:func:`_make_drawn_floor`).
        Every gap between floor beads is thus narrower than the smallest deposited bead, which
        cannot pass it; and a stable bead's centre lies above the segment joining its supports,
        so by induction no centre goes below the lowest floor centre.
    placement : {"from_above", "anywhere"}
        Which positions a bead can take: only those it can be lowered onto vertically without
        meeting another bead (default; see the module notes for the rare fallback), or any
        position in the pack.
    overlap_tol : float
        A candidate position is rejected if it overlaps a bead by more than this (mean
        diameters); near-touches within it are not contacts (counted in ``info``).

    Returns
    -------
    ContactNetwork
        Floor beads first (``fixed``), then deposited beads in deposition order. Contact ``2t``
        and ``2t + 1`` are ``(support, bead)`` for the t-th deposited bead, so ``n = 2 N`` and M
        is square. ``box = (width, Ly)`` with ``Ly`` the highest bead top, ``periodic = (True,
        False)``. ``info`` holds the builder name, parameters, seed description, floor data, pack
        height, bulk packing fraction (with its definition), stability rule, diagnostics and the
        build time (s).

    Raises
    ------
    ValueError
        For a bad parameter (the message names it), before any work.
    """
    t0 = time.perf_counter()
    _validate(n_beads, width, alpha, dispersity, floor, overlap_tol, placement, seed)
    rng = as_generator(seed)
    seed_text = _describe_seed(seed)
    n_beads = int(n_beads)
    width = float(width)
    alpha = float(alpha)

    radii, rescale = _draw_radii(rng, n_beads, alpha, dispersity)
    d_min = 2.0 * float(radii.min())
    d_max = 2.0 * float(radii.max())
    fx, fy, fr, spacing, jitter = _floor_for(rng, width, radii, alpha, dispersity, floor, rescale)
    n_floor = fx.size
    # No centre can lie below the lowest floor centre (see `floor` above).
    y_base = float(fy.min())

    with first_use(_deposit, "the deposition kernel", _DEPOSIT_COMPILE_S):
        x, y, supports, n_tested, max_active, fell_back, n_done = _deposit(
            radii, fx, fy, fr, width, 0.5 * d_min, y_base, float(overlap_tol),
            placement == "from_above",
        )  # fmt: skip
    if n_done != n_beads:
        raise RuntimeError(
            f"sequential deposition found no stable position for bead {n_done}; this is a bug "
            "(the floor should always offer one)"
        )

    r_all = np.concatenate([fr, radii])
    positions = np.column_stack([x, y])
    contacts = _support_contacts(supports, n_floor)
    fixed = np.zeros(n_floor + n_beads, dtype=bool)
    fixed[:n_floor] = True

    top = float(np.max(y + r_all))
    phi, y_lo, y_hi = _bulk_packing_fraction(x, y, r_all, n_floor, width, max(d_max, 1.0))
    n_near = _count_near_contacts(positions, r_all, contacts, width, 1e-9)
    info = _info(
        dict(n_beads=n_beads, width=width, alpha=alpha, dispersity=dispersity, floor=floor,
             placement=placement, overlap_tol=float(overlap_tol)),
        seed=seed_text, n_floor=n_floor, spacing=spacing, jitter=jitter, rescale=rescale,
        top=top, packing=(phi, y_lo, y_hi), n_near=n_near, n_tested=n_tested,
        fell_back=fell_back, max_active=max_active, t0=t0,
    )  # fmt: skip
    return ContactNetwork(positions=positions, radii=r_all, contacts=contacts, box=(width, top),
                          periodic=(True, False), fixed=fixed, info=info)  # fmt: skip


def _floor_for(rng, width, radii, alpha, dispersity, floor, rescale):
    """The fixed floor beads under a pack of ``radii``: ``(fx, fy, fr, spacing, jitter)``."""
    d_min = 2.0 * float(radii.min())
    d_max = 2.0 * float(radii.max())
    if width < 5.0 * max(d_max, 1.0):
        raise InvalidArgumentError(
            f"width={width!r} is below 5 largest diameters ({5.0 * d_max:.4g}) after rescaling "
            "the radii to mean diameter 1; use a larger width"
        )
    # Floor gaps must be narrower than the smallest bead present; using the nominal diameter
    # when it is smaller keeps the floor independent of the sample's rescaling.
    d_floor = min(d_min, _nominal_diameters(alpha)[0])
    if floor == "drawn":
        return _make_drawn_floor(rng, width, d_floor, alpha, dispersity, rescale)
    return _make_floor(rng, width, d_floor, floor)


def _support_contacts(supports: np.ndarray, n_floor: int) -> np.ndarray:
    """Contacts ``2t`` and ``2t + 1``: ``(support, bead)`` of the t-th deposited bead, (2 n, 2)."""
    n_beads = supports.shape[0]
    dep_idx = n_floor + np.arange(n_beads, dtype=np.int64)
    contacts = np.empty((2 * n_beads, 2), dtype=np.int64)
    contacts[0::2, 0] = supports[:, 0]
    contacts[1::2, 0] = supports[:, 1]
    contacts[0::2, 1] = dep_idx
    contacts[1::2, 1] = dep_idx
    return contacts


def _info(parameters, *, seed, n_floor, spacing, jitter, rescale, top, packing, n_near, n_tested,
          fell_back, max_active, t0) -> dict:  # fmt: skip
    """``info`` of a sequential pack (see :func:`sequential`)."""
    phi, y_lo, y_hi = packing
    n_beads, alpha, floor = parameters["n_beads"], parameters["alpha"], parameters["floor"]
    return {
        "builder": "sequential",
        "parameters": parameters,
        "seed": seed,
        "status": "ok",
        "n_floor": int(n_floor),
        "n_deposited": n_beads,
        "floor_spacing": spacing,
        "floor_jitter": jitter,
        "floor_bead_diameter": 1.0 if floor != "drawn" else "drawn from the size distribution",
        "radius_R": rescale / (1.0 + alpha),
        "radius_rescale": rescale,
        "pack_height": top,
        "packing_fraction": phi,
        "packing_fraction_band": (y_lo, y_hi),
        "packing_fraction_definition": PACKING_FRACTION_DEFINITION,
        "stability_rule": STABILITY_RULE,
        "n_near_contacts": n_near,
        "n_candidates_tested": int(n_tested),
        "n_fallback_placements": int(np.count_nonzero(fell_back)),
        "fallback_beads": (n_floor + np.flatnonzero(fell_back)).tolist(),
        "max_exposed_beads": int(max_active),
        "build_time_s": time.perf_counter() - t0,
    }


def _count_near_contacts(positions, radii, contacts, width, tol) -> int:
    """Pairs not in ``contacts`` whose surfaces are within ``tol`` (touching but force-free)."""
    from scipy.spatial import cKDTree

    big = 4.0 * (float(np.max(positions[:, 1])) + 2.0)
    pts = positions.copy()
    pts[:, 0] %= width
    tree = cKDTree(pts, boxsize=(width, big))
    pairs = tree.query_pairs(2.0 * float(radii.max()) + tol, output_type="ndarray")
    if pairs.size == 0:
        return 0
    d = pts[pairs[:, 1]] - pts[pairs[:, 0]]
    d[:, 0] -= width * np.floor(d[:, 0] / width + 0.5)
    gap = np.hypot(d[:, 0], d[:, 1]) - radii[pairs[:, 0]] - radii[pairs[:, 1]]
    near = np.abs(gap) <= tol
    listed = set(map(tuple, np.sort(contacts, axis=1).tolist()))
    return int(sum(1 for p in np.sort(pairs[near], axis=1).tolist() if tuple(p) not in listed))
