"""Peer benchmark: our numba FIRE against jax-md's ``minimize.fire_descent`` (CPU, float64).

Run as ``taskset -c 1 python benchmarks/peer_jaxmd.py [--sizes 256 ... 8192] [--protocol 256 1024
[--protocol-packs K]] [--check 256 1024]`` after ``pip install -e ".[benchmarks]"``. One
minimisation (``--sizes``) goes to ``benchmarks/results/peer_jaxmd.json``; the whole protocol
(``--protocol``, seeds ``SeedSequence([2012, N, k])``, k < K) and the check of the jitted path
(``--check``) to ``benchmarks/results/peer_jaxmd_protocol.json`` (``--out`` names another file).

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
  ``partition.neighbor_list`` (cell list, ``dr_threshold`` = the same skin, ``OrderedSparse``,
  jax-md's default ``capacity_multiplier`` 1.25; the one-minimisation rows of 2026-12-15 in
  ``peer_jaxmd.json`` used 2.0, whose padding costs jax-md ~45 % per step at N = 1,024).

jax-md runs in fractional coordinates (``space.periodic_general``) so that the box may change
between minimisations without recompiling; its forces and shifts are in real coordinates (checked
against ours to 1e-14), so unit masses give the same dynamics. Compilation is timed apart. Times
are CPU times of the process (``time.process_time``), pinned to one core, because the machine is
shared; XLA's threads all run on that core.

"Whole protocol": ``jammed`` itself with its minimiser swapped for the jax-md one (same
signature, same return codes), so both runs take the same decisions until their trajectories
diverge at round-off; the number of minimisations and FIRE steps are recorded beside the time,
with the CPU time spent inside each minimiser (per minimisation and per step). One ``JaxFire``
serves every minimisation of a pack: see its docstring for how it survives box changes.
"""

from __future__ import annotations

import argparse
import importlib
import json
import platform
import subprocess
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


# jax-md PartitionErrorCode bits that invalidate a run: neighbour-list overflow (1), cell-list
# overflow (2), cells smaller than the cutoff for this box (4).
_PARTITION_FAULTS = 7


class JaxFire:
    """jax-md FIRE with a neighbour list, shaped like ``_fire.fire_minimise``.

    Only plain arrays cross the jit boundary (fractional positions, the neighbour ``idx``, the
    reference positions, the box as a 0-d array, ftol, e_stop, budget). jax-md 0.2.29's
    ``NeighborList`` carries closures and an ``Array`` (its fractional ``cell_size``) in its
    static pytree metadata; passed as a jit argument, that metadata is compared with ``==`` on
    every cache lookup, which jax 0.10 refuses for Arrays (``ValueError: Exception raised while
    checking equality of metadata fields of pytree``). So one allocated list is a *template*
    closed over by the jitted function, and the list and the FIRE state are rebuilt inside the
    trace. The function is traced once per allocation: at the first call, and again only after a
    neighbour- or cell-list overflow or a box too small for the cells (``retraces`` counts them).
    """

    def __init__(
        self,
        radii: np.ndarray,
        dt0: float,
        dt_max: float,
        skin: float,
        box_margin: float = 0.95,
        capacity_multiplier: float = 1.25,
    ):
        import jax

        jax.config.update("jax_enable_x64", True)
        import jax.numpy as jnp
        from jax_md import energy, minimize, partition, space

        self.jax, self.jnp, self.partition = jax, jnp, partition
        small, large = np.unique(radii)
        species = (radii == large).astype(np.int32)
        sigma = np.array([[2 * small, small + large], [small + large, 2 * large]])
        self.n = radii.size
        # Cells are sized at allocation for a box box_margin times the current one, so that the
        # compressions of the protocol (phi 0.80 -> 0.85: box x 0.97) keep them large enough
        # (up to phi = 0.80 / 0.95**2 = 0.89; beyond, the list is reallocated).
        self.box_margin = box_margin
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
            capacity_multiplier=capacity_multiplier,
        )
        self.energy_fn = energy_fn
        self.init_fn, self.apply_fn = minimize.fire_descent(
            energy_fn, shift, dt_start=dt0, dt_max=dt_max
        )
        self.template = None
        self.run = None
        self.retraces = 0  # allocations after the first (overflow or cells too small)
        self.calls = 0
        self.last_compile_s = 0.0
        # CPU s of the calls that had to reallocate: failed run, eager allocation, compile, rerun.
        self.retrace_s = 0.0
        self.dt = (dt0, dt_max)
        self.last_force = None  # real-space forces at exit, shape (N, 2)

    def _allocate(self, pos, box: float, extra_capacity: int = 0) -> None:
        """Allocate the template list at ``pos`` and (re)build the jitted minimisation."""
        jax, jnp, partition = self.jax, self.jnp, self.partition
        template = self.neighbor_fn.allocate(
            pos, box=self.box_margin * box, extra_capacity=extra_capacity
        )
        # jax-md stores the fractional cell size as a 0-d Array among the static fields; jax
        # compares static fields whenever a cache is looked up (also inside the trace, e.g. the
        # eval_shape in jax-md's force function), and refuses to for Arrays. A float is equal.
        template = template.set(cell_size=float(template.cell_size))
        energy_fn, init_fn, apply_fn = self.energy_fn, self.init_fn, self.apply_fn

        def run(pos, idx, ref, box, ftol, e_stop, budget):
            # The list pytree is rebuilt from the closed-over template (its static metadata never
            # crosses the jit boundary); `ref` is chosen by the caller to force a rebuild here.
            nb = template.set(
                idx=idx,
                reference_position=ref,
                error=partition.PartitionError(jnp.zeros((), jnp.uint8)),
            )
            nb = nb.update(pos, box=box)
            state = init_fn(pos, mass=1.0, neighbor=nb, box=box)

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
                clean = (nb.error.code & _PARTITION_FAULTS) == 0
                going = (fmax_of(st) >= ftol) & (k < budget) & clean
                return going & (energy_every_100(st, nb, k) >= e_stop)

            def body(carry):
                st, nb, k = carry
                st = apply_fn(st, neighbor=nb, box=box)
                nb = nb.update(st.position, box=box)
                return st, nb, k + 1

            st, nb, k = jax.lax.while_loop(cond, body, (state, nb, jnp.int32(0)))
            en = energy_fn(st.position, neighbor=nb, box=box)
            return st.position, st.force, nb.idx, nb.error.code, k, fmax_of(st), en

        if self.template is not None:
            self.retraces += 1
        self.template = template
        self.run = jax.jit(run)

    def __call__(self, x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop=0.0):
        jnp, pec = self.jnp, self.partition.PartitionErrorCode
        if (dt0, dt_max) != self.dt:
            raise ValueError(
                f"dt0, dt_max = {dt0}, {dt_max}; this minimiser was built for {self.dt}"
            )
        pos0 = jnp.asarray(np.mod(x, box) / box)
        box = float(box)
        if self.template is None:
            self._allocate(pos0, box)
        args = (
            jnp.asarray(box),
            jnp.asarray(float(ftol)),
            jnp.asarray(float(e_stop)),
            jnp.asarray(max_steps, dtype=jnp.int32),
        )
        t_call = time.process_time()
        for attempt in range(4):
            # A reference half a box away makes the first update rebuild the list, as our
            # minimiser does on entry: after a box change the old list's skin no longer holds.
            ref = jnp.mod(pos0 + 0.5, 1.0)
            first = self.calls == 0 or attempt > 0
            t0 = time.process_time()
            out = self.run(pos0, self.template.idx, ref, *args)
            pos, force, _, code, steps, fmax, en = out
            # jax-md 0.2.29 sets MALFORMED_BOX for every *valid* box (``err.update(MALFORMED_BOX,
            # is_box_valid(box))`` in partition.py), so that bit is ignored; our box is a scalar.
            code = int(code) & _PARTITION_FAULTS
            if first:
                self.last_compile_s = time.process_time() - t0  # includes the run itself
            if code == 0:
                break
            # Overflow or cells too small for this box: reallocate at the start positions and
            # this box (a new template, hence one retrace) and redo the minimisation from x.
            grow = 2 * attempt + 1 if code & pec.NEIGHBOR_LIST_OVERFLOW else 0
            print(
                f"jax-md N={self.n}: partition error {code} (1 nbr overflow, 2 cell overflow, "
                f"4 cells too small) at box {box:.6f}; reallocating and retracing",
                flush=True,
            )
            self._allocate(pos0, box, extra_capacity=grow)
        else:
            raise RuntimeError(f"jax-md neighbour list still failing (code {code}) at N={self.n}")
        if attempt > 0:
            self.retrace_s += time.process_time() - t_call
        self.calls += 1
        steps, rebuilds = int(steps), 1
        fmax, en = float(fmax), float(en)
        x[:] = np.asarray(pos) * box
        self.last_force = np.asarray(force)
        if fmax < ftol:
            status = _fire.CONVERGED
        else:
            status = _fire.UNJAMMED if en < e_stop else _fire.STEP_BUDGET
        return status, steps, fmax, en, rebuilds


def check_rebuilt_path(n: int) -> dict:
    """The template-rebuilt path against ours on the captured inputs of pack 0 of N.

    One ``JaxFire`` object serves the random start, the first jam (another box) and the random
    start again: it must not retrace, its forces must equal ours (``_fire.pair_forces`` over the
    overlapping pairs) at the start and at the end of each minimisation, and repeating a
    minimisation after a box change must give the same steps and positions as a fresh object.
    """
    cases = capture_inputs(n)
    radii = cases["random"]["radii"]
    ftol, dt0, dt_max, max_steps, skin, e_stop = cases["random"]["args"]
    peer = JaxFire(radii, dt0, dt_max, skin)
    fresh = JaxFire(radii, dt0, dt_max, skin)
    rows = []
    for name in ("random", "first jam", "random"):
        case = cases[name]
        ftol, dt0, dt_max, max_steps, skin, e_stop = case["args"]
        box = case["box"]

        def ours_force(y, box=box):
            pairs, _ = _fire.overlapping_pairs(y, radii, box)
            return _fire.pair_forces(y, radii, box, pairs)

        x = case["x"].copy()
        peer(x, radii, box, ftol, dt0, dt_max, 0, skin, 0.0)  # budget 0: forces at entry
        f0 = ours_force(np.mod(case["x"], box))
        err0 = np.max(np.abs(peer.last_force - f0))
        x = case["x"].copy()
        t0 = time.process_time()
        code, steps, fmax, en, _ = peer(x, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop)
        seconds = time.process_time() - t0
        f1 = ours_force(x)
        err1 = np.max(np.abs(peer.last_force - f1))
        y = case["x"].copy()
        code2, steps2, *_ = fresh(y, radii, box, ftol, dt0, dt_max, max_steps, skin, e_stop)
        fresh.template = None  # a new allocation for every case: the old, retracing, route
        d = x - y
        row = dict(
            n_beads=n,
            case=name,
            box=box,
            code=int(code),
            steps=int(steps),
            fmax=fmax,
            energy=en,
            cpu_s=seconds,
            entry_force_abs_err=float(err0),
            entry_force_max=float(np.max(np.abs(f0))),
            exit_force_abs_err=float(err1),
            exit_fmax_ours=float(np.sqrt(np.max(np.sum(f1 * f1, axis=1)))),
            fresh_steps=int(steps2),
            fresh_code=int(code2),
            max_pos_diff_vs_fresh=float(np.max(np.abs(d - box * np.round(d / box)))),
            retraces=peer.retraces,
        )
        rows.append(row)
        print(row, flush=True)
    return rows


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


def _timed(minimiser, tally: dict):
    """``minimiser`` wrapped to add its CPU time, calls and FIRE steps to ``tally``."""

    def wrapped(*args):
        t0 = time.process_time()
        out = minimiser(*args)
        tally["minimiser_s"] += time.process_time() - t0
        tally["calls"] += 1
        tally["steps"] += int(out[1])
        return out

    return wrapped


def _jammed_with(minimiser, tally: dict, n: int, k: int):
    """``jammed(n, 1.4, SeedSequence([SEED, n, k]))`` with ``minimiser`` swapped in (timed into
    ``tally``); returns the network and the CPU seconds of the whole call."""
    original = _fire.fire_minimise
    _fire.fire_minimise = _timed(minimiser, tally)
    try:
        t0 = time.process_time()
        net = jm.jammed(n, 1.4, np.random.SeedSequence([SEED, n, k]))
        return net, time.process_time() - t0
    finally:
        _fire.fire_minimise = original


def whole_protocol(n: int, k: int = 0) -> dict:
    """``jammed(n, 1.4, SeedSequence([2012, n, k]))`` with our FIRE, then with jax-md's.

    jax-md's function is compiled on a throw-away minimisation first (timed apart); the protocol
    run then reuses it, retracing only after a neighbour-list overflow (counted).
    """
    tallies = {name: dict(minimiser_s=0.0, calls=0, steps=0) for name in ("ours", "jax")}
    ours, t_ours = _jammed_with(_fire.fire_minimise, tallies["ours"], n, k)
    radii = jm._radii(n, 1.4, "bidisperse", np.random.default_rng(0))
    # jammed's own defaults: JaxFire bakes the time steps in and refuses others.
    default = jm.default_tolerances(n, 1.4)
    dt0, dt_max, ftol, skin = default["dt0"], default["dt_max"], default["force_tol"], 0.1
    peer = JaxFire(radii, dt0, dt_max, skin)
    box0 = np.sqrt(np.pi * np.sum(radii**2) / 0.80)
    x = np.random.default_rng(1).uniform(0.0, box0, size=(n, 2))
    t0 = time.process_time()
    peer(x, radii, box0, ftol, dt0, dt_max, 200, skin, 0.0)
    compile_s = time.process_time() - t0
    theirs, t_jax = _jammed_with(peer, tallies["jax"], n, k)
    row = dict(
        n_beads=n,
        seed=[SEED, n, k],
        ours_s=t_ours,
        jax_s=t_jax,
        jax_compile_s=compile_s,
        jax_retraces=peer.retraces,
        jax_retrace_s=peer.retrace_s,
        time_ratio_jax_over_ours=t_jax / t_ours,
    )
    for name, net in (("ours", ours), ("jax", theirs)):
        info, tally = net.info, tallies[name]
        row[f"{name}_status"] = info["status"]
        row[f"{name}_reason"] = info["reason"]
        row[f"{name}_minimisations"] = info["minimisations"]
        row[f"{name}_steps"] = info["minimiser_steps"]
        row[f"{name}_restarts"] = info["restarts"]
        row[f"{name}_phi"] = info["phi"]
        row[f"{name}_contacts"] = info["contacts"]
        row[f"{name}_minimiser_s"] = tally["minimiser_s"]
        row[f"{name}_s_per_minimisation"] = tally["minimiser_s"] / max(tally["calls"], 1)
        row[f"{name}_us_per_step"] = 1e6 * tally["minimiser_s"] / max(tally["steps"], 1)
    row["per_minimisation_ratio"] = row["jax_s_per_minimisation"] / row["ours_s_per_minimisation"]
    row["per_step_ratio"] = row["jax_us_per_step"] / row["ours_us_per_step"]
    print(
        f"protocol N={n} k={k}: ours {t_ours:.1f} s ({row['ours_status']}, "
        f"{row['ours_minimisations']} min, {row['ours_steps']} steps) | jax-md {t_jax:.1f} s "
        f"({row['jax_status']}, {row['jax_minimisations']} min, {row['jax_steps']} steps, "
        f"compile {compile_s:.1f} s, {peer.retraces} retraces) | ratio "
        f"{row['time_ratio_jax_over_ours']:.1f}, per minimisation "
        f"{row['per_minimisation_ratio']:.1f}, per step {row['per_step_ratio']:.1f}",
        flush=True,
    )
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--sizes", type=int, nargs="*", default=[256, 1024, 4096, 8192])
    parser.add_argument("--protocol", type=int, nargs="*", default=[256, 1024])
    parser.add_argument("--protocol-packs", type=int, default=1, help="seeds k = 0..K-1 per N")
    parser.add_argument("--check", type=int, nargs="*", default=[], help="check_rebuilt_path N")
    parser.add_argument("--repeats", type=int, default=1)
    parser.add_argument(
        "--out", default="peer_jaxmd_protocol.json", help="file under benchmarks/results"
    )
    args = parser.parse_args()
    import jax
    import jax_md

    jm.jammed(32, 1.4, 0)  # compile our kernels
    common = dict(
        jax=jax.__version__,
        jax_md=getattr(jax_md, "__version__", "0.2.29"),
        machine=platform.platform(),
        date=time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()),
    )
    results = Path(__file__).parent / "results"
    results.mkdir(parents=True, exist_ok=True)
    if args.sizes:
        rows = [r for n in args.sizes for r in one_minimisation(n, args.repeats)]
        out = results / "peer_jaxmd.json"
        out.write_text(
            json.dumps(
                dict(benchmark="peer_jaxmd", **common, one_minimisation=rows),
                indent=1,
                default=float,
            )
        )
        print(f"wrote {out}")
    if args.protocol or args.check:
        commit = subprocess.run(
            ["git", "log", "-1", "--format=%h"], capture_output=True, text=True, check=True
        ).stdout.strip()
        checks = [r for n in args.check for r in check_rebuilt_path(n)]
        rows = []
        out = results / args.out

        def write() -> None:
            doc = dict(benchmark="peer_jaxmd_protocol", **common, commit=commit)
            doc.update(rebuilt_path_check=checks, whole_protocol=rows)
            out.write_text(json.dumps(doc, indent=1, default=float))

        write()
        for n in args.protocol:
            for k in range(args.protocol_packs):
                rows.append(whole_protocol(n, k))
                write()  # after every pack: a run stopped early keeps what it measured
        print(f"wrote {out}")


if __name__ == "__main__":
    main()
