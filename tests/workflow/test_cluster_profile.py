"""The SLURM profile (issue 16): it parses, gives every rule resources, and Snakemake accepts it
in a dry run of the paper profile (the cluster itself cannot run here)."""

import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[2]
PROFILE = ROOT / "workflow" / "profiles" / "slurm"


def _rules() -> set[str]:
    out = subprocess.run(
        [sys.executable, "-m", "snakemake", "--list-rules", "-s", str(ROOT / "Snakefile"),
         "-d", str(ROOT)], capture_output=True, text=True, check=True, cwd=ROOT,
    )  # fmt: skip
    return {line.strip() for line in out.stdout.splitlines() if line.strip()} - {"all"}


def test_profile_gives_every_rule_resources():
    profile = yaml.safe_load((PROFILE / "config.yaml").read_text())
    assert profile["executor"] == "slurm"
    resources = profile["set-resources"]
    missing = _rules() - set(resources)
    assert not missing, f"rules without SLURM resources: {sorted(missing)}"
    for rule, res in resources.items():
        assert res["runtime"] >= 10 and res["mem_mb"] >= 2000 and res["cpus_per_task"] >= 1, rule
    for rule, threads in profile["set-threads"].items():
        assert resources[rule]["cpus_per_task"] == threads, rule


def test_dry_run_with_the_profile_succeeds(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "snakemake", "--dry-run", "--profile", str(PROFILE),
         "--configfile", str(ROOT / "workflow/configs/paper.yaml"),
         "-s", str(ROOT / "Snakefile"), "-d", str(tmp_path)],
        capture_output=True, text=True, cwd=ROOT,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr[-3000:]
    assert "build_ensemble" in out.stdout
