"""The default workflow's isotropic packs, built by one version of the jammed builder.

Run as ``python benchmarks/bench_jammed_default_packs.py MODULE_FILE OUT.npz`` (``--config
config.yaml``) where MODULE_FILE is a copy of ``src/isostatic/packs/jammed.py``. Builds every
pack of every isotropic sweep point of the config (default: the repository's ``config.yaml``: N
= 64-512, ``ensemble.packs.isotropic`` packs each, the config seed) with the workflow's own
seeds (``isostatic.experiments.ensemble.pack_seed_sequence``) and writes, per pack, the
positions, radii, box and contacts plus a summary (status, restarts, minimisations, FIRE steps).
Two such files from two versions are compared with ``--compare A.npz B.npz``: it prints which
packs differ (any position, radius, box or contact not bit-identical).
"""

import argparse
import json
import time
from pathlib import Path

import numpy as np
from _module_under_test import load_module

_load = load_module


def build(module_path: str, out: str, config_path: str) -> None:
    from isostatic.experiments.ensemble import pack_seed_sequence
    from isostatic.workflow.config import load_config, sweep_points

    jm = _load(module_path)
    config = load_config(config_path)
    seed = int(config["seed"])
    n_packs = int(config["ensemble"]["packs"]["isotropic"])
    arrays, rows = {}, []
    for point in sweep_points(config):
        if point.family != "isotropic":
            continue
        params = dict(point.parameters)
        for k in range(n_packs):
            ss = pack_seed_sequence(seed, point.family, params, k)
            c0 = time.process_time()
            net = jm.jammed(n_beads=params["n_beads"], alpha=params["alpha"], seed=ss)
            cpu = time.process_time() - c0
            tag = f"{point.id}#{k}"
            arrays[tag + "/x"] = net.positions
            arrays[tag + "/r"] = net.radii
            arrays[tag + "/box"] = np.asarray(net.box)
            arrays[tag + "/c"] = net.contacts
            info = net.info
            rows.append(dict(pack=tag, status=info["status"], restarts=info["restarts"],
                             minimisations=info["minimisations"],
                             steps=info["minimiser_steps"], cpu_s=cpu))  # fmt: skip
            print(tag, info["status"], info["restarts"], info["minimisations"],
                  info["minimiser_steps"], f"{cpu:.2f}", flush=True)  # fmt: skip
    np.savez_compressed(out, summary=json.dumps(dict(module=module_path, rows=rows)), **arrays)


def compare(a: str, b: str) -> None:
    fa, fb = np.load(a), np.load(b)
    ra = {r["pack"]: r for r in json.loads(str(fa["summary"]))["rows"]}
    rb = {r["pack"]: r for r in json.loads(str(fb["summary"]))["rows"]}
    differ = []
    for tag in ra:
        same = all(
            np.array_equal(fa[f"{tag}/{f}"], fb[f"{tag}/{f}"]) for f in ("x", "r", "box", "c")
        )
        if not same:
            differ.append(tag)
    print(f"{len(ra)} packs; {len(differ)} differ: {differ}")
    for tag in differ:
        print(" ", tag, "A:", ra[tag], "B:", rb[tag])
    restarted = [t for t, r in ra.items() if r["restarts"] > 0]
    print("packs with restarts in A:", restarted)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("module", nargs="?")
    p.add_argument("out", nargs="?")
    p.add_argument("--config", default=str(Path(__file__).resolve().parents[1] / "config.yaml"))
    p.add_argument("--compare", nargs=2, metavar=("A", "B"))
    a = p.parse_args()
    if a.compare:
        compare(*a.compare)
    else:
        build(a.module, a.out, a.config)


if __name__ == "__main__":
    main()
