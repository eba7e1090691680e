"""Peer benchmark: our numba FIRE against jax-md's ``minimize.fire_descent`` (CPU, float64).

Run as ``taskset -c 1 python benchmarks/peer_jaxmd.py [--sizes 256 ... 8192] [--protocol 256 1024]``
after ``pip install -e ".[benchmarks]"``. Writes ``benchmarks/results/peer_jaxmd.json``.

Same problem for both minimisers:

* the same harmonic potential, ``V_ij = (1 - r_ij / R_ij)**2`` (jax-md ``soft_sphere`` with
  ``epsilon = 2``, ``alpha = 2`` and ``sigma_ij = r_i + r_j``), bidisperse 1.4, periodic box;
* the same initial configurations: the inputs that ``jammed(N, 1.4, SeedSequence([2012, N, 0]))``
  hands to its minimiser, captured in flight: the random start at phi = 0.80 ("random") and the
  first swelling step that jams ("first jam", the costly kind);
* the same convergence test, max_i |F_i| < force_tol (jammed's default for N), the same time
  steps (dt0, dt_max) and FIRE constants (jax-md implements the original FIRE of Bitzek et al.
  2006; ours is FIRE 2.0 with its half-step back-off);
* a neighbour list on both sides: ours a cell list with a 0.1 skin, jax-md's
  ``partition.neighbor_list`` (cell list, ``dr_threshold`` = the same skin, ``OrderedSparse``).

jax-md runs in fractional coordinates (``space.periodic_general``) so that the box may change
between minimisations without recompiling; its forces and shifts are in real coordinates (checked
against ours to 1e-14), so unit masses give the same dynamics. Compilation is timed apart. Times
are CPU times of the process (``time.process_time``), pinned to one core, because the machine is
shared; XLA's threads all run on that core.

"Whole protocol": ``jammed`` itself with its minimiser swapped for the jax-md one (same
signature, same return codes), so both runs take the same decisions until their trajectories
diverge at round-off; the number of minimisations and FIRE steps are recorded beside the time.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import time
from pathlib import Path

import numpy as np

from isostatic.packs import _fire

jm = importlib.import_module("isostatic.packs.jammed")

SEED = 2012


class _Captured(Exception):
    pass


def capture_inputs(n: int) -> dict:
    """Inputs of jammed's first minimisation and of its first jamming one, for pack 0 of N."""
    calls = []
    original = _fire.fire_minimise

    def spy(x, radii, box, *args):
        calls.append((x.copy(), radii.copy(), float(box), args))
        out = original(x, radii, box, *args)
        calls[-1] = calls[-1] + (out,)
        if len(calls) > 1 and out[0] == _fire.CONVERGED and out[3] > 1e-20:
            raise _Captured
        return out

    _fire.fire_minimise = spy
    try:
        jm.jammed(n, 1.4, np.random.SeedSequence([SEED, n, 0]))
    except _Captured:
        pass
    finally:
        _fire.fire_minimise = original
    first, last = calls[0], calls[-1]
    return {
        "random": dict(x=first[0], radii=first[1], box=first[2], args=first[3]),
        "first jam": dict(x=last[0], radii=last[1], box=last[2], args=last[3]),
    }


class JaxFire:
    """jax-md FIRE with a neighbour list, shaped like ``_fire.fire_minimise``."""

    def __init__(self, radii: np.ndarray, dt0: float, dt_max: float, skin: float):
        import jax

        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp
        from jax_md import energy, minimize, partition, space

        self.jax, self.jnp = jax, jnp
        small, large = np.unique(radii)
        species = (radii == large).astype(np.int32)
        sigma = np.array([[2 * small, small + large], [small + large, 2 * large]])
        self.n = radii.size
        displacement, shift = space.periodic_general(1.0, fractional_coordinates=True)
        self.neighbor_fn, energy_fn = energy.soft_sphere_neighbor_list(
            displacement,
            1.0,
            species=jnp.asarray(species),
            sigma=jnp.asarray(sigma),
            epsilon=2.0,
            alpha=2.0,
            dr_threshold=skin,
            fractional_coordinates=True,
            format=partition.OrderedSparse,
            capacity_multiplier=2.0,
        )
        self.energy_fn = energy_fn
        init_fn, apply_fn = minimize.fire_descent(energy_fn, shift, dt_start=dt0, dt_max=dt_max)
        self.init_fn = init_fn

        def run(state, nbrs, box, ftol, e_stop, budget):
            # One while-loop for the whole minimisation: jax-md's FIRE state does not survive
            # being fed back into a second jitted loop (pytree metadata holds arrays).
            def fmax_of(st):
                f = st.force  # jax-md returns real-space forces in fractional coordinates
                return jnp.sqrt(jnp.max(jnp.sum(f * f, axis=1)))

            def energy_every_100(st, nb, k):
                return jax.lax.cond(
                    k % 100 == 0,
                    lambda: energy_fn(st.position, neighbor=nb, box=box),
                    lambda: jnp.inf,
                )

            def cond(carry):
                st, nb, k = carry
                fresh = jnp.logical_not(nb.did_buffer_overflow)
                going = (fmax_of(st) >= ftol) & (k < budget) & fresh
                return going & (energy_every_100(st, nb, k) >= e_stop)

            def body(carry):
                st, nb, k = carry
                st = apply_fn(st, neighbor=nb, box=box)
                nb = nb.update(st.position, box=box)
                return st, nb, k + 1

            st, nb, k = jax.lax.while_loop(cond, body, (state, nbrs, jnp.int32(0)))
            en = energy_fn(st.position, neighbor=nb, box=box)
            return st.position, nb.did_buffer_overflow, k, fmax_of(st), en

        self.run = jax.jit(run)
        self.update = jax.jit(lambda nb, r, box: nb.update(r, box=box))
        self.nbrs = None
        self.init = lambda r, nb, box: init_fn(r, mass=1.0, neighbor=nb, box=box)

    def __call__(self, x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop=0.0):
        jnp = self.jnp
        pos = jnp.asarray(np.mod(x, box) / box)
        box_j = jnp.asarray(float(box))
        # One allocation per minimiser object, updated (not re-allocated) afterwards: every
        # allocation carries new closures in its pytree metadata, which forces a retrace that
        # jax-md 0.2.29 cannot survive (an Array among the metadata).
        if self.nbrs is None:
            self.nbrs = self.neighbor_fn.allocate(pos, box=float(box))
        nbrs = self.update(self.nbrs, pos, box_j)
        if bool(nbrs.did_buffer_overflow):
            raise RuntimeError(f"jax-md neighbour list overflow at N={self.n}; raise capacity")
        state = self.init(pos, nbrs, box_j)
        pos, overflow, steps, fmax, en = self.run(
            state,
            nbrs,
            box_j,
            jnp.asarray(float(ftol)),
            jnp.asarray(float(e_stop)),
            jnp.asarray(max_steps, dtype=jnp.int32),
        )
        if bool(overflow):
            raise RuntimeError(f"jax-md neighbour list overflow at N={self.n}; raise capacity")
        steps, rebuilds = int(steps), 1
        fmax, en = float(fmax), float(en)
        x[:] = np.asarray(pos) * box
        if fmax < ftol:
            code = _fire.CONVERGED
        else:
            code = _fire.UNJAMMED if en < e_stop else _fire.STEP_BUDGET
        return code, steps, fmax, en, rebuilds


def one_minimisation(n: int, repeats: int) -> list[dict]:
    cases = capture_inputs(n)
    rows = []
    for name, case in cases.items():
        ftol, dt0, dt_max, max_steps, skin, e_stop = case["args"]
        row = dict(n_beads=n, case=name, force_tol=ftol)
        best = np.inf
        for _ in range(repeats):
            x = case["x"].copy()
            t0 = time.process_time()
            code, steps, fmax, en, _ = _fire.fire_minimise(
                x, case["radii"], case["box"], ftol, dt0, dt_max, max_steps, skin, e_stop
            )
            best = min(best, time.process_time() - t0)
        row.update(ours_s=best, ours_steps=int(steps), ours_code=int(code), ours_fmax=fmax)
        row["ours_energy"] = en
        peer = JaxFire(case["radii"], dt0, dt_max, skin)
        x = case["x"].copy()
        t0 = time.process_time()
        peer(x, case["radii"], case["box"], ftol, dt0, dt_max, 200, skin, 0.0)
        row["jax_compile_s"] = time.process_time() - t0
        best = np.inf
        for _ in range(repeats):
            x = case["x"].copy()
            t0 = time.process_time()
            code, steps, fmax, en, _ = peer(
                x, case["radii"], case["box"], ftol, dt0, dt_max, max_steps, skin, e_stop
            )
            best = min(best, time.process_time() - t0)
        row.update(jax_s=best, jax_steps=int(steps), jax_code=int(code), jax_fmax=fmax)
        row["jax_energy"] = en
        row["time_ratio_jax_over_ours"] = row["jax_s"] / row["ours_s"]
        row["us_per_step_ratio"] = (row["jax_s"] / max(row["jax_steps"], 1)) / (
            row["ours_s"] / max(row["ours_steps"], 1)
        )
        rows.append(row)
        print(
            f"N={n:5d} {name:9s} ours {row['ours_s']:7.2f} s {row['ours_steps']:7d} steps | "
            f"jax-md {row['jax_s']:7.2f} s {row['jax_steps']:7d} steps (compile "
            f"{row['jax_compile_s']:.1f} s, code {row['jax_code']}) | time ratio "
            f"{row['time_ratio_jax_over_ours']:.1f}, per-step ratio {row['us_per_step_ratio']:.1f}",
            flush=True,
        )
    return rows


def whole_protocol(n: int) -> dict:
    seed = np.random.SeedSequence([SEED, n, 0])
    t0 = time.process_time()
    ours = jm.jammed(n, 1.4, seed)
    t_ours = time.process_time() - t0
    radii = jm._radii(n, 1.4, "bidisperse", np.random.default_rng(0))
    d_min = 2.0 / 2.4
    peer = JaxFire(radii, 0.2 * 0.35 * d_min, 0.35 * d_min, 0.1)
    original = _fire.fire_minimise
    _fire.fire_minimise = peer
    try:
        t0 = time.process_time()
        theirs = jm.jammed(n, 1.4, seed)
        t_jax = time.process_time() - t0
    finally:
        _fire.fire_minimise = original
    row = dict(n_beads=n, ours_s=t_ours, jax_s=t_jax, time_ratio_jax_over_ours=t_jax / t_ours)
    for name, net in (("ours", ours), ("jax", theirs)):
        info = net.info
        row[f"{name}_status"] = info["status"]
        row[f"{name}_minimisations"] = info["minimisations"]
        row[f"{name}_steps"] = info["minimiser_steps"]
        row[f"{name}_phi"] = info["phi"]
    print(
        f"protocol N={n}: ours {t_ours:.1f} s ({row['ours_status']}, "
        f"{row['ours_minimisations']} min, {row['ours_steps']} steps) | jax-md {t_jax:.1f} s "
        f"({row['jax_status']}, {row['jax_minimisations']} min, {row['jax_steps']} steps) | "
        f"ratio {row['time_ratio_jax_over_ours']:.1f}",
        flush=True,
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="*", default=[256, 1024, 4096, 8192])
    parser.add_argument("--protocol", type=int, nargs="*", default=[256, 1024])
    parser.add_argument("--repeats", type=int, default=1)
    args = parser.parse_args()
    import jax
    import jax_md

    jm.jammed(32, 1.4, 0)  # compile our kernels
    minimisation_rows = [r for n in args.sizes for r in one_minimisation(n, args.repeats)]
    protocol_rows = [whole_protocol(n) for n in args.protocol]
    out = Path(__file__).parent / "results" / "peer_jaxmd.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(
        json.dumps(
            dict(
                benchmark="peer_jaxmd",
                jax=jax.__version__,
                jax_md=getattr(jax_md, "__version__", "0.2.29"),
                machine=platform.platform(),
                one_minimisation=minimisation_rows,
                whole_protocol=protocol_rows,
            ),
            indent=1,
            default=float,
        )
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
