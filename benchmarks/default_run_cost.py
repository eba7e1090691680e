"""Per-rule cost of a workflow run, from the rules' own Snakemake ``benchmark:`` files.

    python benchmarks/default_run_cost.py [RESULTS_DIR] [--wall SECONDS] [--json OUT]

Reads ``RESULTS_DIR/benchmarks/**/*.tsv`` (default ``results``): one file per job, the rule being
the first folder below ``benchmarks/``. Prints a Markdown table (rule, jobs, wall seconds summed
over the rule's jobs, CPU seconds, largest resident memory) sorted by CPU, with the machine
(``lscpu`` model, cores) and the date; ``--wall`` adds the measured wall time of the whole run
(e.g. from ``/usr/bin/time snakemake --cores 2``). ``--json`` also writes the numbers.
"""

from __future__ import annotations

import argparse
import csv
import datetime as dt
import json
import os
import platform
import subprocess
from collections import defaultdict
from pathlib import Path


def read_benchmarks(results: Path) -> dict[str, dict[str, float]]:
    """rule -> {"jobs", "wall_s", "cpu_s", "max_rss_mb"} summed (max for memory)."""
    out: dict[str, dict[str, float]] = defaultdict(
        lambda: {"jobs": 0, "wall_s": 0.0, "cpu_s": 0.0, "max_rss_mb": 0.0}
    )
    root = results / "benchmarks"
    for path in sorted(root.rglob("*.tsv")):
        rule = path.relative_to(root).parts[0]
        if rule.endswith(".tsv"):
            rule = rule[: -len(".tsv")]
        with open(path, encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh, delimiter="\t"))
        if not rows:
            continue
        row = rows[-1]  # the last run of this job
        rec = out[rule]
        rec["jobs"] += 1
        rec["wall_s"] += float(row["s"])
        cpu = row.get("cpu_time", "NA")
        rec["cpu_s"] += float(cpu) if cpu not in ("", "NA", "-") else 0.0
        rss = row.get("max_rss", "NA")
        if rss not in ("", "NA", "-"):
            rec["max_rss_mb"] = max(rec["max_rss_mb"], float(rss))
    return dict(out)


def machine() -> str:
    """CPU model and core count of this machine."""
    model = platform.processor() or "unknown CPU"
    try:
        info = subprocess.run(["lscpu"], capture_output=True, text=True, check=False).stdout
        for line in info.splitlines():
            if line.startswith("Model name:"):
                model = line.split(":", 1)[1].strip()
    except OSError:
        pass
    return f"{model}, {os.cpu_count()} cores"


def table(rules: dict[str, dict[str, float]], wall: float | None) -> str:
    """The Markdown table, most CPU first, with a total row."""
    lines = [
        "| rule | jobs | wall s (sum over jobs) | CPU s | max RSS MB |",
        "| --- | ---: | ---: | ---: | ---: |",
    ]
    for rule, r in sorted(rules.items(), key=lambda kv: -kv[1]["cpu_s"]):
        lines.append(
            f"| {rule} | {r['jobs']} | {r['wall_s']:.1f} | {r['cpu_s']:.1f} | "
            f"{r['max_rss_mb']:.0f} |"
        )
    jobs = sum(r["jobs"] for r in rules.values())
    cpu = sum(r["cpu_s"] for r in rules.values())
    wall_sum = sum(r["wall_s"] for r in rules.values())
    lines.append(f"| **all** | {jobs} | {wall_sum:.1f} | {cpu:.1f} | |")
    if wall is not None:
        lines.append("")
        lines.append(f"Wall time of the whole run: {wall:.0f} s.")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("results", nargs="?", default="results", type=Path)
    parser.add_argument("--wall", type=float, default=None, help="measured wall seconds")
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    rules = read_benchmarks(args.results)
    date = dt.datetime.now(dt.UTC).strftime("%Y-%m-%d")
    print(f"Machine: {machine()}; date {date}.\n")
    print(table(rules, args.wall))
    if args.json is not None:
        record = {"machine": machine(), "date": date, "wall_s": args.wall, "rules": rules}
        args.json.write_text(json.dumps(record, indent=1))


if __name__ == "__main__":
    main()
