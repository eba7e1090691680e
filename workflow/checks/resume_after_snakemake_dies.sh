#!/usr/bin/env bash
# Resume check: kill ONLY the Snakemake process of a reduced sweep mid-run (its
# running jobs become orphans and finish on their own), then follow the README's procedure
#   snakemake --unlock && snakemake --cores 2 --rerun-incomplete
# and compare every stored array with an uninterrupted run.
#   bash workflow/checks/resume_after_snakemake_dies.sh [KILL_AFTER=40]
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
kill_after=${1:-40}
work=$(mktemp -d)
python - "$repo/config.yaml" "$work" <<'PY'
import os, sys, yaml
c = yaml.safe_load(open(sys.argv[1]))
c["sweep"]["sequential"].update(bidisperse_alpha=[1.4], polydisperse_alpha=[3.0], n_beads=[200])
c["sweep"]["lattice"].update(kind=["diagonal"], n_beads=[300])
c["sweep"]["isotropic"].update(n_beads=[64])
c["ensemble"]["packs"] = {"sequential": 6, "lattice": 4, "isotropic": 6}
c["ensemble"]["forcings_per_pack"] = {"sequential": 5, "lattice": 5, "isotropic": 5}
c["studies"] = []  # the sweep's core only: the studies name points this reduced sweep lacks
# Free-top floor cuts of 64-bead packs: many point loads need a larger cluster than the cap
# allows and fail (recorded per realisation), as in workflow/configs/smoke.yaml.
c["ensemble"]["max_failure_rate"] = 0.8
for d in "AB":
    os.makedirs(f"{sys.argv[2]}/{d}")
    yaml.safe_dump(c, open(f"{sys.argv[2]}/{d}/config.yaml", "w"))
PY
targets="results/tables/contact_angle_vs_light_cone.csv results/fits/moduli_power_law.json"
sm() { snakemake -s "$repo/Snakefile" -d "$work/$1" --configfile "$work/$1/config.yaml" "${@:2}"; }
sm A --cores 2 $targets > "$work/A.log" 2>&1
# exec: the background process IS Snakemake, so the kill below hits it and not a wrapper shell.
(exec snakemake -s "$repo/Snakefile" -d "$work/B" --configfile "$work/B/config.yaml" --cores 2 \
    $targets > "$work/B1.log" 2>&1) &
pid=$!
sleep "$kill_after"
kill -9 "$pid" 2>/dev/null || true   # the Snakemake process only: its jobs run on as orphans
echo "killed Snakemake (pid $pid) after $kill_after s; orphaned jobs:" \
    "$(pgrep -fc "$work/B/.snakemake" || true)"
while pgrep -f "$work/B/.snakemake" > /dev/null; do sleep 2; done
sm B --unlock > /dev/null 2>&1
sm B --cores 2 --rerun-incomplete $targets > "$work/B2.log" 2>&1
python "$repo/workflow/checks/compare_results.py" "$work/A" "$work/B"
echo "scratch runs in $work"
