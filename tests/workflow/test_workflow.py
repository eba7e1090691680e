"""The Snakemake skeleton: lint-clean, one build job per sweep point, config checked first
(strictly), the same rules for every config, studies switched by `studies`, and provenance
stamps that re-run builds when the seed, the pack count or the code change, also without
.snakemake/."""

from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from isostatic.workflow import provenance
from isostatic.workflow.config import load_config, sweep_points

ROOT = Path(__file__).resolve().parents[2]


def snakemake(workdir: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [
            sys.executable,
            "-m",
            "snakemake",
            "-s",
            str(ROOT / "Snakefile"),
            "-d",
            str(workdir),
            *args,
        ],
        capture_output=True,
        text=True,
        timeout=300,  # the machine is shared: a loaded 2-core box needs minutes for two builds
        check=False,
    )


def test_lint_is_clean(tmp_path):
    shutil.copy(ROOT / "config.yaml", tmp_path / "config.yaml")
    proc = snakemake(tmp_path, "--lint")
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "good condition" in proc.stdout + proc.stderr


def test_dry_run_plans_one_build_per_sweep_point(tmp_path):
    shutil.copy(ROOT / "config.yaml", tmp_path / "config.yaml")
    proc = snakemake(tmp_path, "-n", "--cores", "2")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    n_points = len(sweep_points(load_config(ROOT / "config.yaml")))
    assert re.search(rf"build_ensemble\s+{n_points}\b", out), out
    for point in sweep_points(load_config(ROOT / "config.yaml"))[:3]:
        assert f"results/ensembles/{point.id}.zarr" in out
    # Nothing but the provenance stamps (written at parse time, one per point and a global one).
    assert [p.name for p in (tmp_path / "results").iterdir()] == [".stamps"]
    stamps = sorted((tmp_path / "results" / ".stamps").rglob("*.json"))
    assert len(stamps) == n_points + 1


def _job_threads(out: str) -> dict[str, set[int]]:
    """Threads per rule of a dry run's plan (Snakemake prints a line only above 1)."""
    threads: dict[str, set[int]] = {}
    for block in re.split(r"\n(?=rule \w+:)", out):
        name = re.match(r"rule (\w+):", block)
        if name:
            n = re.search(r"threads: (\d+)", block)
            threads.setdefault(name.group(1), set()).add(int(n.group(1)) if n else 1)
    return threads


def test_small_point_jobs_run_serially_and_large_ones_on_every_core(tmp_path):
    # A job estimated below dask.parallel_above_seconds (the default config's every point) runs
    # serially, so Snakemake runs two of them on 2 cores without starting a Dask cluster each;
    # with the threshold at 0, every build and response job takes all of --cores.
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    serial = _job_threads(snakemake(tmp_path, "-n", "--cores", "2").stdout)
    config["dask"]["parallel_above_seconds"] = 0
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    parallel = _job_threads(snakemake(tmp_path, "-n", "--cores", "2").stdout)
    for rule in ("build_ensemble", "respond", "respond_isotropic"):
        assert serial[rule] == {1}, serial
        assert parallel[rule] == {2}, parallel


def test_bad_config_stops_before_any_job(tmp_path):
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["sweep"]["sequential"]["bidisperse_alpha"] = [1.4, 2.0, 0.5]
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))
    proc = snakemake(tmp_path, "-n", "--cores", "1")
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert "sweep.sequential.bidisperse_alpha[2] = 0.5: must be >= 1" in out
    assert "build_ensemble" not in out


def _tiny_config(tmp_path: Path, alphas) -> None:
    config = yaml.safe_load((ROOT / "config.yaml").read_text())
    config["sweep"]["sequential"].update(
        bidisperse_alpha=list(alphas), polydisperse_alpha=[], n_beads=[40]
    )
    config["ensemble"]["packs"] = {"sequential": 2, "lattice": 1, "isotropic": 1}
    config["studies"] = []  # a custom sweep: config.yaml's study points are not in it
    (tmp_path / "config.yaml").write_text(yaml.safe_dump(config))


def _build_targets(tmp_path: Path) -> list[str]:
    points = sweep_points(load_config(tmp_path / "config.yaml"))
    return [f"results/ensembles/{p.id}.zarr" for p in points if p.family == "sequential"]


def test_changing_one_sweep_value_reruns_only_its_jobs(tmp_path):
    _tiny_config(tmp_path, [1.4, 2.0])
    proc = snakemake(tmp_path, "--cores", "1", *_build_targets(tmp_path))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _tiny_config(tmp_path, [1.4, 2.5])  # one value changed
    proc = snakemake(tmp_path, "-n", "--cores", "1", *_build_targets(tmp_path))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert re.search(r"build_ensemble\s+1\b", out), out  # only the new point is built
    planned = re.findall(r"output: (\S+)", out)
    assert planned == ["results/ensembles/sequential/bidisperse_alpha2.5_N40.zarr"], out


def _rules(workdir: Path, *args: str) -> list[str]:
    proc = snakemake(workdir, "--list-rules", *args)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return sorted(line.strip() for line in proc.stdout.splitlines() if line.strip())


def test_rules_are_the_same_for_every_config_and_studies_switch_targets(tmp_path):
    shutil.copy(ROOT / "config.yaml", tmp_path / "config.yaml")
    (tmp_path / "none.yaml").write_text("studies: []\n")
    files = [str(tmp_path / "config.yaml"), str(tmp_path / "none.yaml")]
    rules = _rules(tmp_path)
    assert rules == _rules(tmp_path, "--configfile", *files)
    assert {"null_stress", "speed_accuracy", "contact_swaps_summary"} <= set(rules)
    proc = snakemake(tmp_path, "-n", "--cores", "2", "--configfile", *files)
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    planned = set(re.findall(r"^rule (\w+):$", out, flags=re.M)) - {"all"}
    core = {
        "build_ensemble", "respond", "respond_isotropic", "light_cone",
        "hard_top_figure", "moduli", "moduli_fit", "angle_table", "noise_function_figure",
        "reproduction",
    }  # fmt: skip
    assert planned == core, out


def test_default_config_plans_the_paper_studies_and_no_benchmark(tmp_path):
    shutil.copy(ROOT / "config.yaml", tmp_path / "config.yaml")
    proc = snakemake(tmp_path, "-n", "--cores", "2")
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    planned = set(re.findall(r"^rule (\w+):$", out, flags=re.M))
    assert {"null_stress", "pull_at_angle", "contact_swaps_summary", "cluster_pull"} <= planned
    assert {"annealed_floors", "angle_figures", "density_of_states", "relation"} <= planned
    assert not {"speed_accuracy", "ensemble_size", "pack_building"} & planned


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("seed: 012\n", "extra.yaml, line 1: seed = 012: a leading zero"),
        ("ensemble:\n  max_failure_rate: 0.5\nensemble:\n  packs: {isotropic: 3}\n",
         "extra.yaml, line 3: duplicate key 'ensemble' (lines 1 and 3)"),
        ("moduli: &m {bootstrap: 10}\nnull_space: *m\n", "extra.yaml, line 1: anchor &m"),
        ("null_stress: {sequential_point: sequential/nowhere}\n",
         "null_stress.sequential_point = 'sequential/nowhere': not a sweep point"),
        ("ensemble: {packs: {isotropic: 90000}}\nsweep: {isotropic: {n_beads: [8192]}}\n"
         "studies: []\n", "Shrink the sweep or the ensembles, or set allow_expensive: true"),
    ],
)  # fmt: skip
def test_config_files_are_checked_strictly_before_any_job(tmp_path, text, message):
    shutil.copy(ROOT / "config.yaml", tmp_path / "config.yaml")
    (tmp_path / "extra.yaml").write_text(text)
    files = [str(tmp_path / "config.yaml"), str(tmp_path / "extra.yaml")]
    proc = snakemake(tmp_path, "-n", "--cores", "1", "--configfile", *files)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert message in out, out
    assert "build_ensemble" not in out


def test_stamps_rerun_builds_without_snakemake_metadata(tmp_path):
    """Issue 28.2-3: a changed seed, pack count or code version re-runs the builds after
    .snakemake/ is gone; an unchanged config leaves a finished run alone."""
    _tiny_config(tmp_path, [1.4])
    targets = _build_targets(tmp_path)
    proc = snakemake(tmp_path, "--cores", "1", *targets)
    assert proc.returncode == 0, proc.stdout + proc.stderr

    def plan(**edits) -> list[str]:
        config = yaml.safe_load((tmp_path / "config.yaml").read_text())
        config.update(edits)
        (tmp_path / "edited.yaml").write_text(yaml.safe_dump(config))
        shutil.rmtree(tmp_path / ".snakemake", ignore_errors=True)
        edited = str(tmp_path / "edited.yaml")
        proc = snakemake(tmp_path, *targets, "-n", "--cores", "1", "--configfile", edited)
        assert proc.returncode == 0, proc.stdout + proc.stderr
        return re.findall(r"output: (\S+)", proc.stdout + proc.stderr)

    assert plan() == []
    assert plan(seed=2013) == targets
    assert plan() == targets  # back to the old seed: the stamp moved again
    proc = snakemake(tmp_path, "--cores", "1", *targets)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    # Another code version (what a library edit gives, here pinned by hand) re-runs them too.
    assert plan(provenance={"code": "pinned-v1"}) == targets
    config = yaml.safe_load((tmp_path / "config.yaml").read_text())
    packs = {**config["ensemble"]["packs"], "sequential": 3}
    assert plan(ensemble={**config["ensemble"], "packs": packs}) == targets
    stamp = json.loads((tmp_path / "results/.stamps" / f"{targets[0][18:-5]}.json").read_text())
    assert stamp["packs"] == 3 and stamp["seed"] == 2012 and stamp["code"] == provenance.code_hash()


def test_code_hash_covers_the_library_and_not_the_workflow(tmp_path, monkeypatch):
    """Issue 28.3: a library edit changes the hash; one of workflow/ or plotting/ does not."""
    package = tmp_path / "isostatic"
    shutil.copytree(
        ROOT / "src" / "isostatic", package, ignore=shutil.ignore_patterns("__pycache__")
    )
    monkeypatch.setattr(provenance, "_PACKAGE", package)

    def digest() -> str:
        provenance.code_hash.cache_clear()
        return provenance.code_hash()

    try:
        before = digest()
        assert re.fullmatch(r"[0-9a-f]{16}", before)
        with open(package / "workflow" / "cost.py", "a") as fh:
            fh.write("# cosmetic\n")
        with open(package / "plotting" / "__init__.py", "a") as fh:
            fh.write("# cosmetic\n")
        assert digest() == before
        with open(package / "mechanics" / "__init__.py", "a") as fh:
            fh.write("# a physics fix\n")
        assert digest() != before
    finally:
        provenance.code_hash.cache_clear()
    pinned = {"provenance": {"code": "v0.2-cosmetic"}}
    assert provenance.code_version(pinned) == "v0.2-cosmetic"


def test_write_stamp_keeps_the_mtime_of_an_unchanged_stamp(tmp_path):
    path = tmp_path / "s" / "p.json"
    assert provenance.write_stamp(path, {"seed": 1})
    mtime = path.stat().st_mtime_ns
    assert not provenance.write_stamp(path, {"seed": 1})
    assert path.stat().st_mtime_ns == mtime
    assert provenance.write_stamp(path, {"seed": 2})
    assert json.loads(path.read_text()) == {"seed": 2}
