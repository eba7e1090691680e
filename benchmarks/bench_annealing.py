"""Speed of the exact fast null-space count of floors and of a full annealing run.

Run: ``python benchmarks/bench_annealing.py [--quick] [--skip-dense]``. Writes
``benchmarks/results/bench_annealing.json``.

``--search [SIZES]`` (issue 12) instead measures the search itself against N: for each size the
packs ``jammed(N, 1.4, seed)`` of :data:`SEARCH_PLAN` (cached as npz under ``--cache``, default
``/tmp/isostatic_packs``: an N = 2,048 pack costs about a minute to build) go through
:func:`isostatic.experiments.annealing.annealing_study` with starts every 2 d (at most the
plan's number per pack) and :data:`SEARCH_OPTIONS`; it writes
``benchmarks/results/bench_annealing_search.json`` (the study's summary per N, with process CPU
times) and the chart ``benchmarks/results/annealing_search.png`` (fraction of starts reaching a
zero floor and successes per core-minute against N). Run it pinned to one core
(``taskset -c 0``). Targets (issue 6): the count on a pack of N = 2,000
under 10 ms (a dense SVD takes ~20 s), one full annealing run (1000 steps) at N = 500 under a
minute. BLAS is limited to one thread (the reduced SVDs are small; threads only contend). Wall
and process CPU times are both reported, with the load average, because the machine is shared.
Every timed count is also checked against the full sparse rank (and one against a dense SVD).

``--structural [SIZES]`` (issue 12, second round) runs the search with the structural energy
(:mod:`isostatic.floors.structural_count`) and the plan :data:`STRUCTURAL_PLAN` (every start
height 2 d apart, 3 runs per height, 400 steps), first comparing structural and exact counts on
the floors an exact-energy run visits (N <= 1,024); writes
``benchmarks/results/bench_annealing_structural.json`` and ``annealing_search_structural.png``.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

from isostatic.errors import ConvergenceError  # noqa: E402
from isostatic.floors.annealing import anneal_floor  # noqa: E402
from isostatic.floors.null_count import FloorNullCounter  # noqa: E402
from isostatic.floors.paths import band_beads, floor_from_path  # noqa: E402
from isostatic.mechanics.rank import rank_analysis  # noqa: E402
from isostatic.packs.jammed import jammed  # noqa: E402


def _timed(fn):
    w, c = time.perf_counter(), time.process_time()
    out = fn()
    return out, time.perf_counter() - w, time.process_time() - c


def _reference_rank(floor):
    """Full sparse rank; a larger iteration budget when the default one does not converge."""
    try:
        return rank_analysis(floor, method="sparse")
    except ConvergenceError:
        return rank_analysis(floor, method="sparse", max_iterations=400)


def count_benchmark(n_beads: int, seed: int, half_widths, n_floors: int, dense: bool) -> dict:
    net, t_build, _ = _timed(lambda: jammed(n_beads, 1.4, seed))
    out = {
        "n_beads_requested": n_beads,
        "n_beads": net.n_beads,
        "n_contacts": net.n_contacts,
        "status": net.info["status"],
        "build_seconds": t_build,
        "band": [],
    }
    for hw in half_widths:
        # Floors to time: the states of a short hot annealing run (many distinct paths), at the
        # first of a few heights whose band holds a once-wrapping path.
        res = None
        for height in 0.25 * net.box[1] + np.arange(6.0):
            try:
                res = anneal_floor(
                    net,
                    steps=4 * n_floors,
                    seed=seed,
                    height=height,
                    band_half_width=hw,
                    temperature=50.0,
                    record_paths=True,
                    confine=True,
                )
                break
            except ValueError:
                continue
        if res is None:
            out["band"].append({"half_width": hw, "error": "no once-wrapping path in the band"})
            continue
        band = band_beads(net, height, hw)
        counter, t_init, c_init = _timed(lambda band=band: FloorNullCounter(net, band))
        floors, seen = [], set()
        for p in res.visited:
            key = tuple(p.tolist())
            if key not in seen:
                seen.add(key)
                floors.append(p)
        floors = floors[:n_floors]
        walls, cpus, dims, routes = [], [], [], []
        for p in floors:
            d, w, c = _timed(lambda p=p, counter=counter: counter.count_detail(p))
            walls.append(w)
            cpus.append(c)
            dims.append(d.dimension)
            routes.append(d.method)
        # Exactness at this size: the full sparse rank of a few floors.
        check = []
        for p in floors[:: max(1, len(floors) // 5)]:
            ra, t_sparse, _ = _timed(lambda p=p: _reference_rank(floor_from_path(net, p)))
            check.append(
                {
                    "fast": counter.count(p),
                    "sparse": ra.null_space_dimension,
                    "sparse_seconds": t_sparse,
                }
            )
        out["band"].append(
            {
                "half_width": hw,
                "height": float(height),
                "band_beads": int(band.sum()),
                "reduced_shape": list(counter.reduced_shape),
                "init_seconds": t_init,
                "init_cpu_seconds": c_init,
                "n_counts": len(walls),
                "count_ms_median": 1e3 * statistics.median(walls),
                "count_ms_max": 1e3 * max(walls),
                "count_cpu_ms_median": 1e3 * statistics.median(cpus),
                "routes": {r: routes.count(r) for r in set(routes)},
                "dimensions": dims,
                "check_against_sparse": check,
                "all_equal": all(c["fast"] == c["sparse"] for c in check),
            }
        )
    if dense and out["band"]:
        p = floors[0]
        floor = floor_from_path(net, p)
        ra, t_dense, _ = _timed(lambda: rank_analysis(floor, method="dense"))
        out["dense"] = {
            "seconds": t_dense,
            "dimension": ra.null_space_dimension,
            "fast": counter.count(p),
            "equal": ra.null_space_dimension == counter.count(p),
        }
    return out


def annealing_benchmark(
    n_beads: int, seed: int, steps: int, half_width: float, confine: bool = False
) -> dict:
    net = jammed(n_beads, 1.4, seed)
    height = 0.25 * net.box[1]
    res, wall, cpu = _timed(
        lambda: anneal_floor(
            net,
            steps=steps,
            seed=seed,
            height=height,
            band_half_width=half_width,
            confine=confine,
        )
    )
    zero_ok = [
        rank_analysis(floor_from_path(net, p), method="dense").null_space_dimension == 0
        for p in res.zero_null_floors[:5]
    ]
    return {
        "n_beads_requested": n_beads,
        "n_beads": net.n_beads,
        "steps": steps,
        "band_half_width": half_width,
        "confine": confine,
        "band_beads": res.band_size,
        "counters_built": res.counters_built,
        "seconds": wall,
        "cpu_seconds": cpu,
        "start_energy": int(res.energies[0]),
        "best_energy": res.best_energy,
        "zero_null_floors": len(res.zero_null_floors),
        "zero_floors_checked_dense": zero_ok,
        "acceptance_rate": res.acceptance_rate,
        "rejections": res.rejections,
        "counts_reduced": res.n_reduced,
        "counts_full": res.n_full,
    }


#: N -> (pack seeds, starts per pack at most, steps per start) of ``--search``.
SEARCH_PLAN = {
    64: ((1, 2, 3), 4, 1000),
    128: ((1, 2, 3), 4, 1000),
    256: ((1, 2, 3), 4, 1000),
    512: ((1, 2, 3, 4), 6, 1000),
    1024: ((1, 2, 3, 4, 6, 21), 4, 2000),
    2048: ((1, 2), 4, 1500),
}
#: The search options of ``--search`` (:func:`isostatic.floors.annealing.anneal_floor`).
SEARCH_OPTIONS = {
    "band_half_width": 2.5,
    "restart_after": 300,
    "jitter": 0.2,
    "max_span": 8,
    "stop_after_zero": 200,
}


def cached_pack(n_beads: int, seed: int, cache: Path, alpha: float = 1.4):
    """``jammed(n_beads, alpha, seed)``, from an npz cache when built before."""
    from isostatic.network import ContactNetwork

    f = cache / f"jammed_{n_beads}_{alpha}_{seed}.npz"
    if f.exists():
        d = np.load(f, allow_pickle=False)
        return ContactNetwork(
            d["positions"], d["radii"], d["contacts"], tuple(d["box"]), (True, True),
            info=json.loads(str(d["info"])),
        )  # fmt: skip
    net = jammed(n_beads, alpha, seed)
    cache.mkdir(parents=True, exist_ok=True)
    tmp = f.with_suffix(".tmp.npz")
    info = json.dumps(dict(net.info), default=lambda o: getattr(o, "tolist", lambda: repr(o))())
    np.savez(tmp, positions=net.positions, radii=net.radii, contacts=net.contacts,
             box=np.array(net.box), info=info)  # fmt: skip
    os.replace(tmp, f)
    return net


def isostatic_packs(n_beads: int, seeds, cache: Path) -> list:
    """The cached packs ``jammed(n_beads, 1.4, seed)`` of ``seeds`` that reached isostaticity."""
    packs = [cached_pack(n_beads, s, cache) for s in seeds]
    return [p for p in packs if p.info.get("status") == "isostatic"]


def search_rows(summaries: dict, label: str = "") -> list[dict]:
    """Per-N rows for :func:`isostatic.plotting.annealing.plot_search_success`."""
    return [
        dict(
            n_beads=int(n),
            starts=s["starts"],
            fraction=s["fraction_starts_zero"],
            per_core_minute=s["success_per_core_minute"],
            label=label,
        )
        for n, s in sorted(summaries.items(), key=lambda kv: int(kv[0]))
    ]


def search_benchmark(sizes, cache: Path) -> dict:
    from isostatic.experiments.annealing import annealing_study
    from isostatic.forcing import ResponseSettings

    settings = ResponseSettings(depth=5.0, forcings=10, rule="interior", floor_margin=2.0,
                                cluster=True)  # fmt: skip
    out = {"options": SEARCH_OPTIONS, "plan": {}, "summary": {}, "cpu_seconds": {}}
    for n in sizes:
        seeds, max_starts, steps = SEARCH_PLAN[n]
        packs = isostatic_packs(n, seeds, cache)
        c0 = time.process_time()
        study = annealing_study({n: packs}, seed=2012, steps=steps, start_spacing=2.0,
                                max_starts=max_starts, n_reference=3,
                                anneal_options=SEARCH_OPTIONS, responses=settings)  # fmt: skip
        out["plan"][str(n)] = {"seeds": list(seeds), "max_starts": max_starts, "steps": steps}
        out["summary"][str(n)] = study.summary()[str(n)]
        out["cpu_seconds"][str(n)] = time.process_time() - c0
        s = out["summary"][str(n)]
        print(f"N={n}: {s['fraction_starts_zero']:.2f} of {s['starts']} starts, "
              f"{s['success_per_core_minute']:.2f} per core-minute", flush=True)  # fmt: skip
    return out


#: N -> (pack seeds, repeats per start height, steps per start) of ``--structural``.
STRUCTURAL_PLAN = {
    64: ((1, 2, 3), 3, 400),
    128: ((1, 2, 3), 3, 400),
    256: ((1, 2, 3), 3, 400),
    512: ((1, 2, 3, 4), 3, 400),
    1024: ((1, 2, 3, 4, 5, 6), 3, 400),
    2048: ((1, 2), 3, 400),
}
#: The search options of ``--structural``: the config defaults of issue 12's second round.
STRUCTURAL_OPTIONS = {
    "energy": "structural",
    "band_half_width": 2.5,
    "restart_after": 150,
    "jitter": 0.2,
    "max_span": 8,
    "stop_after_zero": 50,
}


def structural_agreement(net, steps: int = 300, every: int = 5) -> dict:
    """Structural against exact counts on the floors one exact-energy run visits."""
    from isostatic.floors.null_count import _CounterCache
    from isostatic.floors.structural_count import StructuralFloorCounter

    run = anneal_floor(net, steps=steps, seed=1, band_half_width=2.5, max_span=8, jitter=0.2,
                       restart_after=150, record_paths=True)  # fmt: skip
    paths = run.visited[::every]
    structural = StructuralFloorCounter(net)
    exact = _CounterCache(net, 2.5, 16)
    c0 = time.process_time()
    s_counts = [structural.count(p) for p in paths]
    s_cpu = (time.process_time() - c0) / len(paths)
    c0 = time.process_time()
    e_counts = [exact.count(p) for p in paths]
    e_cpu = (time.process_time() - c0) / len(paths)
    return {
        "floors": len(paths),
        "mismatches": int(sum(a != b for a, b in zip(s_counts, e_counts, strict=True))),
        "structural_ms_per_count": 1e3 * s_cpu,
        "exact_ms_per_count_with_band_builds": 1e3 * e_cpu,
        "energies": sorted(set(e_counts)),
    }


def structural_benchmark(sizes, cache: Path) -> dict:
    from isostatic.experiments.annealing import annealing_study

    out = {"options": STRUCTURAL_OPTIONS, "plan": {}, "summary": {}, "cpu_seconds": {},
           "agreement": {}, "choices": {}}  # fmt: skip
    for n in sizes:
        seeds, repeats, steps = STRUCTURAL_PLAN[n]
        packs = isostatic_packs(n, seeds, cache)
        if n <= 1024:
            out["agreement"][str(n)] = structural_agreement(packs[0])
        c0 = time.process_time()
        study = annealing_study({n: packs}, seed=2012, steps=steps, start_spacing=2.0,
                                n_reference=3, repeats=repeats,
                                anneal_options=STRUCTURAL_OPTIONS)  # fmt: skip
        out["plan"][str(n)] = {"seeds": list(seeds), "repeats": repeats, "steps": steps,
                               "isostatic_packs": len(packs)}  # fmt: skip
        out["summary"][str(n)] = study.summary()[str(n)]
        out["choices"][str(n)] = [c.to_dict() for c in study.choices]
        out["cpu_seconds"][str(n)] = time.process_time() - c0
        s = out["summary"][str(n)]
        print(f"N={n}: {s['fraction_starts_zero']:.3f} of {s['starts']} starts, "
              f"{s['packs_with_zero_floor']}/{s['packs']} packs, "
              f"{s['success_per_core_minute']:.2f} per core-minute, "
              f"chosen s_min/s_max {s['chosen_s_min_relative']}", flush=True)  # fmt: skip
    return out


def search_chart(out: dict, path: Path) -> None:
    from isostatic.plotting.annealing import plot_search_success
    from isostatic.workflow.figures import save_figure

    ax = plot_search_success(search_rows(out["summary"]))
    save_figure(ax.figure, path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true", help="N = 500 count only, 200 steps")
    ap.add_argument("--skip-dense", action="store_true", help="skip the dense-SVD reference")
    ap.add_argument("--search", nargs="?", const="64,128,256,512,1024,2048", default=None,
                    help="measure the search against N (comma-separated sizes)")  # fmt: skip
    ap.add_argument("--structural", nargs="?", const="64,128,256,512,1024,2048", default=None,
                    help="the search with the structural energy against N")  # fmt: skip
    ap.add_argument("--cache", default="/tmp/isostatic_packs", help="npz pack cache (--search)")
    args = ap.parse_args()
    if args.structural is not None:
        sizes = [int(v) for v in args.structural.split(",")]
        out = structural_benchmark(sizes, Path(args.cache))
        out.update(machine=platform.platform(), load_average_end=os.getloadavg())
        res = Path(__file__).parent / "results"
        res.mkdir(exist_ok=True)
        name = "bench_annealing_structural"
        (res / f"{name}.json").write_text(json.dumps(out, indent=1, default=float))
        search_chart(out, res / "annealing_search_structural.png")
        return
    if args.search is not None:
        sizes = [int(v) for v in args.search.split(",")]
        out = search_benchmark(sizes, Path(args.cache))
        out.update(machine=platform.platform(), load_average_end=os.getloadavg())
        res = Path(__file__).parent / "results"
        res.mkdir(exist_ok=True)
        (res / "bench_annealing_search.json").write_text(json.dumps(out, indent=1, default=float))
        search_chart(out, res / "annealing_search.png")
        return
    load = os.getloadavg()
    results = {
        "machine": platform.platform(),
        "cpu_count": os.cpu_count(),
        "load_average_start": load,
        "blas_threads": os.environ.get("OMP_NUM_THREADS"),
    }
    n_count = 500 if args.quick else 2000
    results["count"] = count_benchmark(
        n_count, 7, (1.0, 1.5, 2.0), 20 if args.quick else 50, not args.skip_dense
    )
    steps = 200 if args.quick else 1000
    results["anneal"] = [
        annealing_benchmark(500, s, steps, hw, confine)
        for s in (1, 2, 3)
        for hw, confine in ((1.5, False), (2.0, False), (1.5, True))
    ]
    results["load_average_end"] = os.getloadavg()
    path = Path(__file__).parent / "results" / "bench_annealing.json"
    path.parent.mkdir(exist_ok=True)
    path.write_text(json.dumps(results, indent=2, default=float))
    c = results["count"]
    for b in c["band"]:
        if "error" in b:
            print(f"band +-{b['half_width']}: {b['error']}")
            continue
        print(
            f"N={c['n_beads']} band +-{b['half_width']}: H {b['reduced_shape']}, init "
            f"{b['init_seconds']:.2f} s, count median {b['count_ms_median']:.2f} ms wall / "
            f"{b['count_cpu_ms_median']:.2f} ms cpu, routes {b['routes']}, exact {b['all_equal']}"
        )
    if "dense" in c:
        print(f"dense SVD: {c['dense']['seconds']:.1f} s, equal {c['dense']['equal']}")
    for a in results["anneal"]:
        print(
            f"anneal N={a['n_beads']} {a['steps']} steps, band +-{a['band_half_width']}"
            f"{' confined' if a['confine'] else ''}: {a['seconds']:.1f} s, "
            f"{a['counters_built']} counters, energy {a['start_energy']} -> "
            f"{a['best_energy']}, {a['zero_null_floors']} zero floors"
        )
    print(f"load average {load} -> {results['load_average_end']}; wrote {path}")


if __name__ == "__main__":
    main()
