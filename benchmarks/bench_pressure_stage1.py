"""A pressure-controlled first stage for ``jammed`` (benchmark only; benchmarks/README.md).

Run as ``python benchmarks/bench_pressure_stage1.py OUT.json N K0 K1``. For each seed
``SeedSequence([2012, N, k])``, K0 <= k < K1, the pack is built twice from the same random start
(the radii and positions ``jammed`` draws):

* by ``jammed`` itself (traced), whose stage 1 swells the box in steps of ``dphi0`` and then
  bisects in phi until the relaxed pressure lies in ``pressure_window``;
* by a pressure-controlled stage 1: FIRE on the positions and the log box size together,
  minimising the enthalpy ``U + P* A`` (``A`` the box area, ``P*`` the target pressure) for a
  ladder ``P* = 1e-3, 1e-5, 1e-7`` (each minimisation stops at ``max |F| < force_tol`` and
  ``|P - P*| < 0.05 P*``), then ``jammed``'s own stage 2 (``_Protocol.count_search``) from that
  state, with the slope ``dP/dphi`` of the last two ladder states.

Printed and written per seed: minimisations and FIRE steps of stage 1 and of the whole build,
CPU seconds, status. Nothing in the package uses this.
"""

import argparse
import importlib
import json
import math
import time

import numpy as np
from numba import njit

from isostatic.packs import _fire
from isostatic.seeding import as_generator

jm = importlib.import_module("isostatic.packs.jammed")

LADDER = (1e-3, 1e-5, 1e-7)
P_TOL = 0.05


@njit(cache=False)
def _forces_virial(x, radii, box, pairs, f):
    """Harmonic forces into f, and (energy, virial sum_pairs f_ij . r_ij)."""
    f[:] = 0.0
    energy = 0.0
    virial = 0.0
    for k in range(pairs.shape[0]):
        i, j = pairs[k, 0], pairs[k, 1]
        dx = _fire._wrap(x[j, 0] - x[i, 0], box)
        dy = _fire._wrap(x[j, 1] - x[i, 1], box)
        rij = radii[i] + radii[j]
        r2 = dx * dx + dy * dy
        if r2 >= rij * rij:
            continue
        r = np.sqrt(r2)
        delta = 1.0 - r / rij
        fr = 2.0 * delta / (rij * r)
        f[i, 0] -= fr * dx
        f[i, 1] -= fr * dy
        f[j, 0] += fr * dx
        f[j, 1] += fr * dy
        energy += delta * delta
        virial += fr * r2
    return energy, virial


@njit(cache=False)
def _enthalpy_fire(x, radii, box, p_target, ftol, ptol, dt0, dt_max, max_steps, skin, mass):
    """FIRE 2.0 on (x, q), q = sqrt(mass) ln(L): minimise U + p_target L^2.

    Returns (status, steps, box, pressure, max_force); status 0 converged, 1 step budget.
    """
    n = x.shape[0]
    sm = np.sqrt(mass)
    pairs = _fire._candidate_pairs(x, radii, box, skin)
    x_ref = x.copy()
    box_ref = box
    f = np.zeros_like(x)
    v = np.zeros_like(x)
    vq = 0.0
    _, virial = _forces_virial(x, radii, box, pairs, f)
    area = box * box
    fq = (virial - 2.0 * p_target * area) / sm
    dt, alpha, n_pos = dt0, 0.1, 0
    for step in range(1, max_steps + 1):
        power = vq * fq
        for i in range(n):
            power += f[i, 0] * v[i, 0] + f[i, 1] * v[i, 1]
        if power > 0.0:
            n_pos += 1
            if n_pos > 5:
                dt = min(dt * 1.1, dt_max)
                alpha *= 0.99
        else:
            n_pos = 0
            dt = max(dt * 0.5, 0.02 * dt0)
            alpha = 0.1
            back = np.exp(-0.5 * dt * vq / sm)
            box *= back
            for i in range(n):
                x[i, 0] = (x[i, 0] - 0.5 * dt * v[i, 0]) * back
                x[i, 1] = (x[i, 1] - 0.5 * dt * v[i, 1]) * back
                v[i, 0] = 0.0
                v[i, 1] = 0.0
            vq = 0.0
        vq += dt * fq
        vn = vq * vq
        fn = fq * fq
        for i in range(n):
            v[i, 0] += dt * f[i, 0]
            v[i, 1] += dt * f[i, 1]
            vn += v[i, 0] * v[i, 0] + v[i, 1] * v[i, 1]
            fn += f[i, 0] * f[i, 0] + f[i, 1] * f[i, 1]
        if fn > 0.0:
            scale = alpha * np.sqrt(vn / fn)
            vq = (1.0 - alpha) * vq + scale * fq
            for i in range(n):
                v[i, 0] = (1.0 - alpha) * v[i, 0] + scale * f[i, 0]
                v[i, 1] = (1.0 - alpha) * v[i, 1] + scale * f[i, 1]
        lam = np.exp(dt * vq / sm)
        box *= lam
        moved2 = 0.0
        for i in range(n):
            x[i, 0] = (x[i, 0] + dt * v[i, 0]) * lam
            x[i, 1] = (x[i, 1] + dt * v[i, 1]) * lam
            dx = x[i, 0] - x_ref[i, 0] * box / box_ref
            dy = x[i, 1] - x_ref[i, 1] * box / box_ref
            d2 = dx * dx + dy * dy
            if d2 > moved2:
                moved2 = d2
        if moved2 > (0.25 * skin) ** 2 or abs(box / box_ref - 1.0) * box > 0.25 * skin:
            _fire._wrap_into_box(x, box)
            pairs = _fire._candidate_pairs(x, radii, box, skin)
            x_ref[:, :] = x
            box_ref = box
        _, virial = _forces_virial(x, radii, box, pairs, f)
        area = box * box
        pressure = virial / (2.0 * area)
        fq = (virial - 2.0 * p_target * area) / sm
        if _fire._max_norm(f) < ftol and abs(pressure - p_target) < ptol * p_target:
            _fire._wrap_into_box(x, box)
            return 0, step, box, pressure, _fire._max_norm(f)
    _fire._wrap_into_box(x, box)
    return 1, max_steps, box, virial / (2.0 * box * box), _fire._max_norm(f)


def _start(n: int, k: int):
    """The radii, positions, box and generator state ``jammed`` starts from."""
    rng = as_generator(np.random.SeedSequence([2012, n, k]))
    radii = jm._radii(n, 1.4, "bidisperse", rng)
    box = math.sqrt(float(np.pi * np.sum(radii**2)) / 0.80)
    return radii, rng.uniform(0.0, box, size=(n, 2)), box, rng


def _main_build(n: int, k: int) -> dict:
    c0 = time.process_time()
    info = jm.jammed(n, 1.4, np.random.SeedSequence([2012, n, k]), trace=True).info
    cpu = time.process_time() - c0
    trace = info["trace"]
    # Stage 1 ends at the last stage-1 relaxation before the first stage-2 one.
    first2 = next((i for i, t in enumerate(trace) if t[6] == 2), len(trace))
    return dict(status=info["status"], minimisations=info["minimisations"],
                steps=info["minimiser_steps"], restarts=info["restarts"], cpu_s=cpu,
                stage1_minimisations=first2, stage1_steps=int(sum(t[5] for t in trace[:first2])),
                phi=info["phi"])  # fmt: skip


def _pressure_build(n: int, k: int) -> dict:
    radii, x, box, rng = _start(n, k)
    kw = jm._settings(
        n, 1.4, phi_init=0.80, dphi0=2e-3, dphi_min=1e-12, pressure_window=(1e-8, 1e-6),
        accept_window=(1e-9, 1e-3), force_tol=None, contact_overlap=None, dt0=None,
        dt_max=None, skin=0.1, max_steps=2_000_000, max_minimisations=400,
    )  # fmt: skip
    c0 = time.process_time()
    area = float(np.pi * np.sum(radii**2))
    ladder, steps = [], 0
    for p_target in LADDER:
        status, s, box, pressure, fmax = _enthalpy_fire(
            x, radii, box, p_target, kw["force_tol"], P_TOL, kw["dt0"], kw["dt_max"],
            kw["max_steps"], kw["skin"], float(n),
        )  # fmt: skip
        steps += int(s)
        ladder.append(dict(p_target=p_target, status=int(status), steps=int(s), phi=area / box**2,
                           pressure=float(pressure), fmax=float(fmax)))  # fmt: skip
        if status != 0:
            return dict(status="stage1_failed", ladder=ladder, stage1_steps=steps,
                        cpu_s=time.process_time() - c0)  # fmt: skip
    build = jm._Protocol(x, radii, box, rng, target="paper", kw=kw, trace=False)
    ev = build.evaluate(area / box**2)
    a, b = ladder[-2], ladder[-1]
    slope = (a["pressure"] - b["pressure"]) / (a["phi"] - b["phi"])
    try:
        build.count_search(ev, slope if slope > 0 else jm._BULK_SLOPE)
        status = "isostatic"
    except (jm._Stuck, jm._Fail) as exc:
        status = f"stage2_failed: {exc}"
    c = build.counters
    return dict(status=status, ladder=ladder, stage1_minimisations=len(LADDER),
                stage1_steps=steps, minimisations=len(LADDER) + c["minimisations"],
                steps=steps + c["steps"], cpu_s=time.process_time() - c0)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("out")
    parser.add_argument("n", type=int)
    parser.add_argument("k0", type=int)
    parser.add_argument("k1", type=int)
    args = parser.parse_args()
    _pressure_build(64, 0)  # compile
    rows = []
    for k in range(args.k0, args.k1):
        row = dict(n=args.n, k=k, main=_main_build(args.n, k),
                   pressure=_pressure_build(args.n, k))  # fmt: skip
        rows.append(row)
        m, p = row["main"], row["pressure"]
        print(f"N={args.n} k={k}: main {m['status']} stage1 {m['stage1_minimisations']} min "
              f"{m['stage1_steps']} steps, total {m['minimisations']} min {m['steps']} steps "
              f"{m['cpu_s']:.1f} s | pressure {p['status'][:40]} stage1 "
              f"{p.get('stage1_minimisations', '-')} min {p['stage1_steps']} steps, total "
              f"{p.get('minimisations', '-')} min {p.get('steps', '-')} steps {p['cpu_s']:.1f} s",
              flush=True)  # fmt: skip
        with open(args.out, "w") as fh:
            json.dump(rows, fh, indent=1, default=str)


if __name__ == "__main__":
    main()
