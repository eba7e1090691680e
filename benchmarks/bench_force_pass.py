"""The FIRE force pass, part by part, and two variants that were measured and not landed.

Run as ``taskset -c 1 python benchmarks/bench_force_pass.py N [N ...]`` (benchmarks/README.md,
"Split force pass"). For each N: a random bidisperse (1.4) start at phi = 0.86 relaxed to
max |F| < 1e-6, its pair list (skin 0.1) and small random displacements, then the median over
9 repeats of 1,000 calls, in ns per pair, of

* the kernel's force pass (``_fire._forces_relative``), its force terms and its scatter;
* the scatter done as a gather per bead instead (each bead sums its pairs' terms in pair order,
  so bit-identical): CSR, and a padded (ELL) layout that numba vectorises;
* three more bit-identical scatters: without the energy sum (what that serial sum costs), with
  the bead shared by consecutive pairs held in registers (no store-to-load wait between them),
  and with forces as complex numbers (one 16-byte load and store per bead instead of two);

and the FIRE step time (µs) of the kernel on the same start with the beads in their random
order and in Morton (Z-curve) order of their positions. Prints one line per measurement.
"""

from __future__ import annotations

import sys
import time

import numba as nb
import numpy as np

from isostatic.packs import _fire


@nb.njit
def _incidence(pairs, n):
    """Per bead, its pairs in increasing order: pointers (n + 1), pair indices and signs."""
    ptr = np.zeros(n + 1, np.int64)
    for k in range(pairs.shape[0]):
        ptr[pairs[k, 0] + 1] += 1
        ptr[pairs[k, 1] + 1] += 1
    ptr = np.cumsum(ptr)
    fill = ptr[:-1].copy()
    idx = np.empty(ptr[-1], np.int64)
    sign = np.empty(ptr[-1])
    for k in range(pairs.shape[0]):
        for end, s in ((0, -1.0), (1, 1.0)):
            b = pairs[k, end]
            idx[fill[b]] = k
            sign[fill[b]] = s
            fill[b] += 1
    return ptr, idx, sign


@nb.njit
def _gather_csr(ptr, idx, sign, fx, fy, f):
    for b in range(f.shape[0]):
        ax = 0.0
        ay = 0.0
        for q in range(ptr[b], ptr[b + 1]):
            if sign[q] < 0.0:
                ax -= fx[idx[q]]
                ay -= fy[idx[q]]
            else:
                ax += fx[idx[q]]
                ay += fy[idx[q]]
        f[b, 0] = ax
        f[b, 1] = ay


@nb.njit(error_model="numpy")
def _gather_ell(slots, signs, fx, fy, ax, ay):
    ax[:] = 0.0
    ay[:] = 0.0
    for s in range(slots.shape[0]):
        for b in range(slots.shape[1]):
            ax[b] += signs[s, b] * fx[slots[s, b]]
            ay[b] += signs[s, b] * fy[slots[s, b]]


@nb.njit
def _scatter_no_energy(pairs, fx, fy, e2, f):
    f[:] = 0.0
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        f[i, 0] -= fx[k]
        f[i, 1] -= fy[k]
        f[j, 0] += fx[k]
        f[j, 1] += fy[k]
    return 0.0


@nb.njit
def _scatter_held_bead(pairs, fx, fy, e2, f):
    # Bead c's force lives in (cx, cy) while consecutive pairs share it: the same additions in
    # the same order as the plain scatter, without a round trip through memory between them.
    f[:] = 0.0
    m = pairs.shape[0]
    energy, c, cx, cy = 0.0, -1, 0.0, 0.0
    for k in range(m):
        i, j = pairs[k, 0], pairs[k, 1]
        if i != c and j != c:
            if c >= 0:
                f[c, 0], f[c, 1] = cx, cy
            c = j if k + 1 < m and (pairs[k + 1, 0] == j or pairs[k + 1, 1] == j) else i
            cx, cy = f[c, 0], f[c, 1]
        if i == c:
            cx -= fx[k]
            cy -= fy[k]
            f[j, 0] += fx[k]
            f[j, 1] += fy[k]
        else:
            f[i, 0] -= fx[k]
            f[i, 1] -= fy[k]
            cx += fx[k]
            cy += fy[k]
        energy += e2[k]
    if c >= 0:
        f[c, 0], f[c, 1] = cx, cy
    return energy


@nb.njit
def _scatter_complex(pairs, fxy, e2, fc):
    fc[:] = 0.0
    energy = 0.0
    for k in range(pairs.shape[0]):
        fc[pairs[k, 0]] -= fxy[k]
        fc[pairs[k, 1]] += fxy[k]
        energy += e2[k]
    return energy


def _scatter_variants(pairs, fx, fy, e2, f, m):
    """The three scatter variants: ns per pair and whether they give the scatter's forces."""
    for label, fn in (("without the energy sum", _scatter_no_energy),
                      ("held bead", _scatter_held_bead)):  # fmt: skip
        g = np.zeros_like(f)
        fn(pairs, fx, fy, e2, g)
        ns = _median_ns(fn, (pairs, fx, fy, e2, g), m)
        print(f"  scatter {label} {ns:.2f} ns/pair, same forces: {np.array_equal(g, f)}")
    g = np.zeros_like(f)
    gc, fxy = g.view(np.complex128)[:, 0], fx + 1j * fy
    _scatter_complex(pairs, fxy, e2, gc)
    ns = _median_ns(_scatter_complex, (pairs, fxy, e2, gc), m)
    print(f"  scatter complex {ns:.2f} ns/pair, same forces: {np.array_equal(g, f)}")


def _ell(ptr, idx, sign, n):
    width = int(np.max(np.diff(ptr)))
    slots, signs = np.zeros((width, n), np.int64), np.zeros((width, n))
    for b in range(n):
        q = np.arange(ptr[b], ptr[b + 1])
        slots[: q.size, b], signs[: q.size, b] = idx[q], sign[q]
    return slots, signs


def _morton(x, box, bits=10):
    q = (np.floor(x / box * (1 << bits)).astype(np.int64)) % (1 << bits)
    key = np.zeros(len(x), np.int64)
    for b in range(bits):
        key |= ((q[:, 0] >> b) & 1) << (2 * b) | ((q[:, 1] >> b) & 1) << (2 * b + 1)
    return np.argsort(key, kind="stable")


def _median_ns(fn, args, per):
    fn(*args)
    runs = []
    for _ in range(9):
        start = time.perf_counter()
        for _ in range(1000):
            fn(*args)
        runs.append((time.perf_counter() - start) / 1000 / per * 1e9)
    return float(np.median(runs))


def main(n: int) -> None:
    rng = np.random.default_rng(5)
    radii = np.where(np.arange(n) < n // 2, 0.5, 0.7) / 1.2
    radii = rng.permutation(radii)
    box = float(np.sqrt(np.pi * np.sum(radii**2) / 0.86))
    x = rng.uniform(0, box, (n, 2))
    dt_max = 0.35 * 2 / 2.4
    _fire.fire_minimise(x, radii, box, 1e-6, 0.2 * dt_max, dt_max, 200_000, 0.1)
    pairs = _fire._candidate_pairs(x, radii, box, 0.1)
    m = len(pairs)
    d_ref, rij = _fire._pair_vectors(x, box, pairs), _fire._touching_lengths(radii, pairs)
    u, f = rng.normal(0, 1e-4, x.shape), np.zeros_like(x)
    work = _fire._work_arrays(m)
    sx, sy, fx, fy, e2 = work
    print(f"N={n}: {m} pairs ({m / n:.2f} per bead)")
    force = _median_ns(_fire._forces_relative, (u, pairs, d_ref, rij, work, f), m)
    terms = _median_ns(_fire._pair_force_terms, (sx, sy, rij, fx, fy, e2), m)
    scatter = _median_ns(_fire._scatter_forces, (pairs, fx, fy, e2, np.zeros_like(x)), m)
    print(f"  force pass {force:.2f} ns/pair: force terms {terms:.2f}, scatter {scatter:.2f}")
    _scatter_variants(pairs, fx, fy, e2, f, m)
    ptr, idx, sign = _incidence(pairs, n)
    f_csr = np.zeros_like(x)
    _gather_csr(ptr, idx, sign, fx, fy, f_csr)
    slots, signs = _ell(ptr, idx, sign, n)
    ax, ay = np.zeros(n), np.zeros(n)
    _gather_ell(slots, signs, fx, fy, ax, ay)
    same = np.array_equal(f, f_csr) and np.array_equal(f, np.column_stack([ax, ay]))
    print(f"  gather per bead, same forces as the scatter: {same}")
    print(f"  gather CSR {_median_ns(_gather_csr, (ptr, idx, sign, fx, fy, f_csr), m):.2f} ns/pair")
    print(f"  gather ELL {_median_ns(_gather_ell, (slots, signs, fx, fy, ax, ay), m):.2f} ns/pair")
    order = _morton(x, box)
    for label, xs, rs in (("random", x, radii), ("Morton", x[order], radii[order])):
        times = []
        for _ in range(5):
            xx = xs.copy()
            start = time.process_time()
            out = _fire.fire_minimise(xx, rs, box, 1e-30, 0.2 * dt_max, dt_max, 20_000, 0.1)
            times.append((time.process_time() - start) / out[1] * 1e6)
        print(f"  FIRE step, beads in {label} order: {np.median(times):.1f} us (median of 5)")


if __name__ == "__main__":
    for arg in sys.argv[1:]:
        main(int(arg))
