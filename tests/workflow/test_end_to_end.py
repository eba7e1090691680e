"""The whole Snakemake workflow on a tiny config, checked against direct library calls (issue 17).

One run of ``snakemake --cores 2`` (target ``all``) on a config with every study section shrunk to
its minimum: two sequential points (N = 80, 4 packs x 4 forcings), one lattice point (N = 100),
two isotropic sizes (N = 32 and 48). Then:

* every job of the plan has written its outputs; every figure is a PNG; every job's log holds
  the ``started`` and ``finished`` lines of :func:`isostatic.workflow.logs.logged_job`;
* one angle-table row's ``<theta>`` is recomputed inline from the ensemble store's positions
  (and with :mod:`isostatic.observables.angles`), its ``phi`` with
  :func:`isostatic.observables.light_cone.light_cone_angle` on the response store and,
  independently, from the arg-max bins of the mean profile (within half a bin);
* the moduli fit JSON's A and B equal :func:`isostatic.statistics.fit_power_law` on the per-point
  moduli JSONs and, with two sizes, the line through the two per-size means; the per-point
  JSON's first pack equals :func:`isostatic.observables.moduli.effective_moduli` on the store;
* ``results/reproduction.md`` has a row per paper figure and table, and its Table 1 values are
  those of the angle table; ``snakemake --report`` renders (no docutils message, the page in it);
* after the run, a dry run with ``response.depth`` edited plans exactly the respond jobs and
  their dependants, and one with ``ensemble.packs.isotropic`` edited exactly the isotropic
  chain (issue 13 item 1: the rules pass these values as params).

Rules with ``threads: 2`` are run with one thread (``--set-threads``): each job then works
serially in its own process (``map_tasks`` without Dask) and two jobs share the two cores, which
halves the wall time on a loaded machine; the Dask path is covered by ``test_ensemble.py``.

The run takes minutes (the ``speed_accuracy`` study builds its own lattices of 600 and 2340
beads whatever the config says), so the module is ``slow``; ``.ci/run`` runs it after the fast
suite.
"""

from __future__ import annotations

import csv
import json
import math
import os
import re
import subprocess
import sys
import time
from collections.abc import Iterable
from pathlib import Path

import numpy as np
import pytest
import yaml

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[2]
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
SERIAL_RULES = (
    "build_ensemble",
    "respond",
    "respond_isotropic",
    "contact_swaps_sequential",
    "contact_swaps_isotropic",
    "density_of_states",
)
#: Rules whose job body also writes the rule's log inside the script's logged_job
#: (isostatic.workflow.jobs.moduli, isostatic.workflow.jobs.null_space); they once rewrote it
#: and lost the "started" line, now they append (checked on their own below).
KNOWN_LOG_FAILURES = {"moduli", "moduli_fit", "null_space_statistics"}
DEPTH = 3.0


#: Every study, the opt-in benchmarks too, so that the run covers every rule.
ALL_STUDIES = [
    "null_stress", "contact_swaps", "contact_angles", "cluster_pull", "annealing", "null_space",
    "density_of_states", "speed_accuracy", "ensemble_size", "pack_building", "relation",
]  # fmt: skip
SEQ = "sequential/bidisperse_alpha1.4_N80"
ISO = "isotropic/alpha1.4_N48"


def tiny_config() -> dict:
    """The tiny config; sections of the schema that exist are shrunk to their minimum. The
    studies' points are those the workflow picked by itself before they were named in the
    config (bidisperse alpha 1.4, the largest isotropic point, every isotropic point)."""
    from isostatic.workflow.config import CONFIG_SCHEMA

    sections = CONFIG_SCHEMA["properties"]
    config: dict = {
        "seed": 2012,
        "sweep": {
            "sequential": {
                "bidisperse_alpha": [1.4],
                "polydisperse_alpha": [2.0],
                "n_beads": [80],
                "width": None,
            },
            "lattice": {"kind": ["kagome_horizontal"], "beta": [0.2], "n_beads": [100]},
            "isotropic": {"alpha": [1.4], "n_beads": [32, 48]},
        },
        # About half of the N = 32 jammed packs give up (a contact-count jump at the target
        # pressure): 6 packs with a 0.7 failure threshold leave a few at each size.
        "ensemble": {
            "packs": {"sequential": 4, "lattice": 2, "isotropic": 6},
            "forcings_per_pack": {"sequential": 4, "lattice": 4, "isotropic": 4},
            "max_failure_rate": 0.7,
        },
        "response": {"depth": DEPTH, "isotropic_n_splits": 2},
        "moduli": {"bootstrap": 20},
        "studies": ALL_STUDIES,
    }
    small = {
        "null_space": {"max_packs": 2},
        "spectrum": {"packs": 1, "point": ISO},
        "speed_accuracy": {
            "n_loads": 1,
            "sizes": [64],  # the sequential builder needs width sqrt(N) >= 7 at alpha 1.4
            "ensemble_draws": 1,
            "ensemble_bootstrap": 2,
            "ensemble_targets": [5.0],
            "pack_building_sizes": [32],
            "pack_building_packs": 1,
            "force_tols": [1e-10],
            "dphi_mins": [1e-6],
        },
        "contact_swaps": {
            "sequential_point": SEQ,
            "isotropic_point": ISO,
            "packs": 1,
            "forcings_per_pack": 2,
            "window": 50,
            "max_attempts": 200,
        },
        "contact_angles": {
            "sequential_point": SEQ,
            "isotropic_point": ISO,
            "bidisperse_point": SEQ,
            "kagome_points": ["lattice/kagome_horizontal_beta0.2_N105"],
        },
        "cluster_pull": {"point": ISO, "packs": 1, "null_space": 2},
        # Two rhombic lattices, one swapped ensemble, the sequential point and the lattice
        # point (its phi from its response store), a few packs each.
        "relation": {
            "sequential_points": [SEQ],
            "lattice_points": ["lattice/kagome_horizontal_beta0.2_N105"],
            "bond_angles": [35, 55],
            "lattice_n_beads": 200,
            "lattice_packs": 2,
            "swap_base": SEQ,
            "swap_targets": [20],
            "swap_packs": 2,
            "n_resamples": 10,
        },
        # The stress ratios keep w_ratio from the walls: small packs need a small w.
        "null_stress": {
            "sequential_point": SEQ,
            "isotropic_point": ISO,
            "packs": 2,
            "forcings_per_pack": 2,
            "angles": [0.0, 30.0],
            "n_locations": 20,
            "bootstrap": 10,
            "w_ratio": 1.5,
            "uniform_margin": 1.0,
        },
        "annealing": {
            "points": ["isotropic/alpha1.4_N32", ISO],
            "packs": 1,
            "steps": 20,
            "max_starts": 1,
            "n_reference": 1,
            "forcings_per_floor": 2,
            # The tiny packs are 5.6-6.7 d high: the default band of +-2.5 d would not fit.
            "band_half_width": 1.0,
        },
    }
    for name, values in small.items():
        if name in sections:
            known = sections[name].get("properties", {})
            config[name] = {k: v for k, v in values.items() if k in known}
    return config


def snakemake(workdir: Path, *args: str, timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-s",
            str(ROOT / "Snakefile"),
            "-d",
            str(workdir),
            "--configfile",
            str(workdir / "config.yaml"),
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def planned_jobs(text: str) -> list[dict]:
    """Jobs of a Snakemake (dry-)run printout: rule, input, output and log paths."""
    jobs: list[dict] = []
    current: dict | None = None
    for line in text.splitlines():
        m = re.match(r"^(?:local)?rule (\w+):$", line)
        if m:
            current = {"rule": m.group(1), "input": [], "output": [], "log": []}
            jobs.append(current)
            continue
        m = re.match(r"^    (input|output|log): (.*)$", line)
        if m and current is not None:
            current[m.group(1)] = [p.strip() for p in m.group(2).split(",") if p.strip()]
    return [j for j in jobs if j["rule"] != "all"]


def key(job: dict) -> tuple[str, tuple[str, ...]]:
    return job["rule"], tuple(sorted(job["output"]))


def dependants(jobs: list[dict], roots: Iterable[dict]) -> set:
    """The roots and every job that consumes (transitively) one of their outputs."""
    made = {p: key(j) for j in jobs for p in j["output"]}
    chosen = {key(j) for j in roots}
    changed = True
    while changed:
        changed = False
        for j in jobs:
            if key(j) in chosen:
                continue
            if any(made.get(p) in chosen for p in j["input"]):
                chosen.add(key(j))
                changed = True
    return chosen


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    """The tiny workflow, planned then run once; (workdir, plan, run printout, seconds).

    The plan is a dry run in an empty directory (every job). With ``ISOSTATIC_E2E_WORKDIR`` set
    to a directory holding a finished run of :func:`tiny_config` (e.g. a previous test's), the
    checks run on it without running the workflow again (for iterating on the checks).
    """
    config = yaml.safe_dump(tiny_config())
    empty = tmp_path_factory.mktemp("e2e_plan")
    (empty / "config.yaml").write_text(config)
    dry = snakemake(empty, "-n", "--cores", "2", timeout=300)
    assert dry.returncode == 0, dry.stdout + dry.stderr
    plan = planned_jobs(dry.stdout + dry.stderr)
    assert len(plan) > 20
    reuse = os.environ.get("ISOSTATIC_E2E_WORKDIR")
    if reuse:
        work = Path(reuse)
        assert (work / "config.yaml").read_text() == config, "not a run of tiny_config()"
        return work, plan, (work / "run.out").read_text(), math.nan
    work = tmp_path_factory.mktemp("e2e")
    (work / "config.yaml").write_text(config)
    start = time.perf_counter()
    proc = snakemake(
        work,
        "--cores",
        "2",
        "--keep-going",
        "--set-threads",
        *(f"{rule}=1" for rule in SERIAL_RULES),
        timeout=5400,
    )
    seconds = time.perf_counter() - start
    (work / "run.out").write_text(proc.stdout + proc.stderr)
    return work, plan, proc.stdout + proc.stderr, seconds


def test_every_job_wrote_its_outputs(run):
    work, plan, out, seconds = run
    print(f"workflow wall time {seconds:.0f} s")
    missing = [(j["rule"], p) for j in plan for p in j["output"] if not (work / p).exists()]
    assert not missing, out[-5000:]
    rules = {j["rule"] for j in plan}
    for rule in ("angle_table", "moduli_fit", "light_cone", "noise_function_figure",
                 "hard_top_figure", "null_space_statistics", "density_of_states",
                 "speed_accuracy", "ensemble_size", "pack_building"):  # fmt: skip
        assert rule in rules


def test_every_figure_is_a_png(run):
    work, plan, _, _ = run
    figures = [p for j in plan for p in j["output"] if p.endswith(".png")]
    assert len(figures) >= 15
    for path in figures:
        data = (work / path).read_bytes()
        assert data[:8] == PNG_SIGNATURE, path
        assert len(data) > 1000, path  # an image, not an empty canvas file


def _check_log(work: Path, job: dict) -> None:
    assert job["log"], f"rule {job['rule']} has no log"
    for path in job["log"]:
        text = (work / path).read_text()
        assert re.search(r"INFO .*: started$", text, re.M), (job["rule"], path, text[:500])
        assert re.search(r"INFO .*: finished$", text, re.M), (job["rule"], path, text[-500:])
        assert not re.search(r"ERROR .*: FAILED$", text, re.M), (job["rule"], path)


def test_rewritten_logs_keep_the_started_line(run):
    work, plan, _, _ = run
    for job in plan:
        if job["rule"] in KNOWN_LOG_FAILURES:
            _check_log(work, job)


def test_every_log_has_started_and_finished_lines(run):
    work, plan, _, _ = run
    for job in plan:
        if job["rule"] in KNOWN_LOG_FAILURES:
            continue
        _check_log(work, job)


def test_annealed_floors_runs_and_logs(run):
    work, plan, out, _ = run
    (job,) = [j for j in plan if j["rule"] == "annealed_floors"]
    for path in job["output"]:
        assert (work / path).exists(), out[-3000:]
    text = (work / job["log"][0]).read_text()
    assert "started" in text and "finished" in text
    study = json.loads((work / "results" / "annealing" / "annealed_floors.json").read_text())
    runs = study["runs"]
    assert runs and any(not r["failure"] for r in runs), [r["failure"] for r in runs][:3]
    for r in runs:
        if not r["failure"]:
            # The energy is a null-space dimension: never negative, best <= start.
            assert 0 <= r["best_energy"] <= r["start_energy"]


def test_reproduction_page_has_a_row_per_paper_item(run):
    from isostatic.experiments.reproduction import PAPER_ITEMS

    work, _, out, _ = run
    page = (work / "results" / "reproduction.md").read_text()
    rows = [line for line in page.splitlines() if re.match(r"^\| (Fig\.|Table) \d+ - ", line)]
    assert len(rows) == len(PAPER_ITEMS), out[-3000:]
    for item, row in zip(PAPER_ITEMS, rows, strict=True):
        assert row.startswith(f"| {item.name}: "), row
    record = json.loads((work / "results" / "reproduction.json").read_text())
    items = {i["label"]: i for i in record["items"]}
    assert len(items) == len(PAPER_ITEMS)
    for item in record["items"]:
        # Every study is on: no row is "study off"; every in-scope row found its outputs.
        assert item["status"] != "not in this run (study off)", item
        if not item["status"].startswith("out of scope"):
            assert item["outputs"], item
    # Table 1: <theta> and phi of the table's rows that the paper lists, as in the CSV.
    table = {r["point"]: r for r in _table(work)}
    comps = items["Table:AnglesVsPeakPositions"]["comparisons"]
    assert {c["label"].split(": ")[0] for c in comps} == {
        "sequential/bidisperse_alpha1.4_N80", "sequential/polydisperse_alpha2.0_N80"} & set(table)
    for c in comps:
        point, quantity = c["label"].split(": ")
        column = "theta_mean_deg" if quantity == "<theta>" else "phi_deg"
        if c["run"]["value"] is not None:
            assert c["run"]["value"] == pytest.approx(float(table[point][column]))


def test_report_renders_without_docutils_errors(run):
    work, _, _, _ = run
    proc = snakemake(work, "--report", str(work / "report.html"), timeout=600)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out[-3000:]
    assert not re.search(r"\((WARNING|ERROR|SEVERE)/\d\)", out), out[-3000:]
    html = (work / "report.html").read_text(errors="replace")
    assert "System Message" not in html
    assert "reproduction.md" in html  # the report carries the reproduction page


def _table(work: Path) -> list[dict]:
    with open(work / "results" / "tables" / "contact_angle_vs_light_cone.csv") as fh:
        return list(csv.DictReader(fh))


def _store(work: Path, kind: str, point_id: str) -> Path:
    return work / "results" / kind / f"{point_id}.zarr"


def test_angle_table_row_matches_inline_recomputation(run):
    from isostatic.network import minimum_image
    from isostatic.observables.angles import mean_contact_angle, mean_downward_angle
    from isostatic.observables.light_cone import light_cone_angle
    from isostatic.workflow.stores import read_arrays, read_ensemble

    work, _, _, _ = run
    rows = {r["point"]: r for r in _table(work)}
    assert set(rows) == {
        "sequential/bidisperse_alpha1.4_N80",
        "sequential/polydisperse_alpha2.0_N80",
        "lattice/kagome_horizontal_beta0.2_N105",  # n_beads 100 builds 105 (the id's N)
    }
    # --- <theta>, polydisperse row: the folded angle of every bead-bead contact, pack means.
    point = "sequential/polydisperse_alpha2.0_N80"
    row = rows[point]
    nets = read_ensemble(_store(work, "ensembles", point))
    assert int(row["packs"]) == len(nets) == 4 and int(row["N"]) == 80
    means = []
    for net in nets:
        c = net.contacts[~net.fixed[net.contacts].any(axis=1)]
        d = minimum_image(net.positions[c[:, 1]] - net.positions[c[:, 0]], net.box, net.periodic)
        means.append(np.degrees(np.arccos(np.abs(d[:, 1]) / np.linalg.norm(d, axis=1))).mean())
    assert row["theta_rule"] == "all contacts"
    assert float(row["theta_mean_deg"]) == pytest.approx(np.mean(means), abs=1e-9)
    assert float(row["theta_err_deg"]) == pytest.approx(
        np.std(means, ddof=1) / math.sqrt(len(means)), abs=1e-9
    )
    assert float(row["theta_mean_deg"]) == pytest.approx(mean_contact_angle(nets).mean, abs=1e-9)
    # Bidisperse row: the paper's large-bead downward angle.
    point_b = "sequential/bidisperse_alpha1.4_N80"
    nets_b = read_ensemble(_store(work, "ensembles", point_b))
    m = mean_downward_angle(nets_b, beads="large")
    assert float(rows[point_b]["theta_mean_deg"]) == pytest.approx(m.mean, abs=1e-9)
    # Random packs of frictionless discs: <theta> within a few degrees of the paper's ~43.
    for r in (row, rows[point_b]):
        assert 35.0 < float(r["theta_mean_deg"]) < 52.0

    # --- phi of every row: light_cone_angle on the stored G_y profiles at the stored depth.
    for pid, r in rows.items():
        arrays, attrs = read_arrays(_store(work, "responses", pid))
        profiles = np.asarray(arrays["profiles"])[:, :, 1]
        x = np.asarray(arrays["bin_centres"])
        depth = float(attrs["depth"])
        assert depth == DEPTH
        assert int(r["realisations"]) == profiles.shape[0]
        if pid.startswith("lattice"):
            continue  # the open-line window selection is the analysis' own; not redone here
        cone = light_cone_angle(profiles, x, depth, n_bootstrap=0)
        assert r["phi_status"] == cone.status
        assert float(r["phi_deg"]) == pytest.approx(cone.phi, abs=1e-9)
        # Resolution by hand: h cos^2(phi) / (sqrt(12) depth); the reported error includes it.
        h = float(x[1] - x[0])
        res = math.degrees(h * math.cos(math.radians(cone.phi)) ** 2 / (math.sqrt(12) * depth))
        assert float(r["phi_err_deg"]) >= res * (1 - 1e-9)
        # Independent of the estimator's peak refinement: the arg-max bins of the mean profile
        # on each side of x = 0; the parabola moves each peak by at most half a bin, so phi
        # differs by at most atan'(.) h / 2 / depth <= h / (2 depth) radians.
        g = -profiles.mean(axis=0)
        if cone.status == "two_peaks":
            xl = x[x < 0][np.argmax(g[x < 0])]
            xr = x[x > 0][np.argmax(g[x > 0])]
            phi_bins = math.degrees(math.atan((abs(xl) + xr) / 2 / depth))
        else:
            phi_bins = math.degrees(math.atan(abs(x[np.argmax(g)]) / depth))
        assert float(r["phi_deg"]) == pytest.approx(phi_bins, abs=math.degrees(h / 2 / depth))


def test_moduli_fit_matches_fit_power_law_on_the_point_files(run):
    from isostatic.observables.moduli import effective_moduli
    from isostatic.statistics import fit_power_law
    from isostatic.workflow.stores import read_ensemble

    work, _, _, _ = run
    config = tiny_config()
    fit = json.loads((work / "results" / "fits" / "moduli_power_law.json").read_text())
    sizes, values = [], {"K": [], "G": [], "G_shear": []}
    per_size = {}
    for n in (32, 48):
        point = json.loads(
            (work / "results" / "moduli" / "isotropic" / f"alpha1.4_N{n}.json").read_text()
        )
        ok = [p for p in point["packs"] if p["status"] == "ok"]
        assert ok
        per_size[n] = ok
        for p in ok:
            sizes.append(n)
            for k in values:
                values[k].append(p[k])
        # The job's first pack against effective_moduli on the stored pack.
        net = read_ensemble(_store(work, "ensembles", f"isotropic/alpha1.4_N{n}"))[0]
        direct = effective_moduli(net, margin=0.1)
        assert direct.status == "ok"
        assert point["packs"][0]["K"] == pytest.approx(direct.K, rel=1e-9)
        assert point["packs"][0]["G_shear"] == pytest.approx(direct.G_shear, rel=1e-9)
    for k, v in values.items():
        ref = fit_power_law(
            sizes, v, n_bootstrap=config["moduli"]["bootstrap"], seed=config["seed"]
        )
        got = fit["fits"][k]
        assert got["status"] == "ok"
        assert got["A"] == pytest.approx(ref.A, rel=1e-12)
        assert got["B"] == pytest.approx(ref.B, rel=1e-12)
        assert got["B_err"] == pytest.approx(ref.B_err, rel=1e-12)
        # Two sizes: the fitted line passes through both per-size means, whatever the weights.
        m32 = np.mean([p[k] for p in per_size[32]])
        m48 = np.mean([p[k] for p in per_size[48]])
        b = -math.log(m48 / m32) / math.log(48 / 32)
        assert got["B"] == pytest.approx(b, rel=1e-9)
        assert got["A"] == pytest.approx(m32 * 32**b, rel=1e-9)


def _replan(work: Path, edit) -> set:
    config = yaml.safe_load((work / "config.yaml").read_text())
    edit(config)
    edited = work / "edited"
    edited.mkdir(exist_ok=True)
    path = work / "config_edited.yaml"
    path.write_text(yaml.safe_dump(config))
    proc = subprocess.run(
        [sys.executable, "-m", "snakemake", "-s", str(ROOT / "Snakefile"), "-d", str(work),
         "--configfile", str(path), "-n", "--cores", "2"],
        capture_output=True, text=True, timeout=300, check=False,
    )  # fmt: skip
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return {key(j) for j in planned_jobs(proc.stdout + proc.stderr)}


def _records_depth(path: Path) -> bool:
    """Whether an output records the response depth: a store's root attribute ``depth``, or a
    ``depth`` key anywhere in a JSON file, equal to the config's."""

    def walk(obj) -> bool:
        if isinstance(obj, dict):
            return obj.get("depth") == DEPTH or any(walk(v) for v in obj.values())
        if isinstance(obj, list):
            return any(walk(v) for v in obj)
        return False

    if path.suffix == ".zarr":
        meta = path / "zarr.json"
        return (
            meta.exists()
            and json.loads(meta.read_text()).get("attributes", {}).get("depth") == DEPTH
        )
    if path.suffix == ".json" and path.exists():
        return walk(json.loads(path.read_text()))
    return False


def _depth_plan(run):
    work, plan, _, _ = run

    def deeper(config):
        config["response"]["depth"] = DEPTH + 1.0

    planned = _replan(work, deeper)
    # Every job that measured at the depth (its outputs record it), and their dependants.
    measuring = [j for j in plan if any(_records_depth(work / p) for p in j["output"])]
    return plan, planned, measuring


def test_editing_depth_replans_exactly_the_responses_and_their_dependants(run):
    work, plan, _, _ = run
    untouched = _replan(work, lambda c: None)
    assert untouched == set(), "the finished run should leave nothing to do"
    plan, planned, measuring = _depth_plan(run)
    roots = [j for j in plan if j["rule"] in ("respond", "respond_isotropic")]
    assert len(roots) == 5
    assert {key(j) for j in roots} <= {key(j) for j in measuring}
    # The respond jobs and all their dependants are re-planned ...
    assert dependants(plan, roots) <= planned
    # ... and nothing that does not depend on the depth.
    expected = dependants(plan, measuring)
    assert planned == expected


def test_editing_depth_replans_the_contact_swap_responses(run):
    _, planned, measuring = _depth_plan(run)
    rules = {"contact_swaps_sequential", "contact_swaps_isotropic"}
    swaps = {key(j) for j in measuring if j["rule"] in rules}
    assert swaps and swaps <= planned


def test_editing_isotropic_packs_replans_only_the_isotropic_chain(run):
    work, plan, _, _ = run

    def more(config):
        config["ensemble"]["packs"]["isotropic"] += 1

    planned = _replan(work, more)
    roots = [j for j in plan if j["rule"] == "build_ensemble" and "/isotropic/" in j["output"][0]]
    assert len(roots) == 2
    expected = dependants(plan, roots)
    assert planned == expected
    # ... and no sequential or lattice build or response.
    assert not any(r == "respond" or (r == "build_ensemble" and "isotropic" not in o[0])
                   for r, o in planned)  # fmt: skip
