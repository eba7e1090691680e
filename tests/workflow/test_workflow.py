"""The Snakemake skeleton: lint-clean, one build job per sweep point, config checked first."""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import yaml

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
        timeout=120,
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
    assert not (tmp_path / "results").exists()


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
