#!/usr/bin/env bash
# Reproducibility check of the workflow: a reduced sweep run three ways in scratch
# directories: uninterrupted on 2 cores (A), killed with SIGKILL after KILL_AFTER seconds and
# re-run (B), and on 1 core (C); then every stored array of B and C is compared with A.
#   bash workflow/checks/resume_and_cores.sh [KILL_AFTER=35]
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
kill_after=${1:-35}
work=$(mktemp -d)
python - "$repo/config.yaml" "$work" <<'PY'
import sys, yaml
c = yaml.safe_load(open(sys.argv[1]))
c["sweep"]["sequential"].update(bidisperse_alpha=[1.4, 2.0], polydisperse_alpha=[3.0], n_beads=[200])
c["sweep"]["lattice"].update(kind=["diagonal", "kagome_vertical"], n_beads=[300])
c["sweep"]["isotropic"].update(n_beads=[64, 128])
c["ensemble"]["packs"] = {"sequential": 6, "lattice": 4, "isotropic": 6}
c["ensemble"]["forcings_per_pack"] = {"sequential": 5, "lattice": 5, "isotropic": 5}
c["studies"] = []  # the sweep's core only: the studies name points this reduced sweep lacks
# Free-top floor cuts of 64-bead packs: many point loads need a larger cluster than the cap
# allows and fail (recorded per realisation), as in workflow/configs/smoke.yaml.
c["ensemble"]["max_failure_rate"] = 0.8
for d in "ABC":
    import os
    os.makedirs(f"{sys.argv[2]}/{d}")
    yaml.safe_dump(c, open(f"{sys.argv[2]}/{d}/config.yaml", "w"))
PY
targets="results/tables/contact_angle_vs_light_cone.csv results/fits/moduli_power_law.json results/figures/noise_function.png"
run() { (cd "$work/$1" && snakemake -s "$repo/Snakefile" -d "$work/$1" --cores "$2" $targets); }
run A 2 > "$work/A.log" 2>&1
setsid bash -c "cd $work/B && snakemake -s $repo/Snakefile -d $work/B --cores 2 $targets" > "$work/B1.log" 2>&1 &
sleep "$kill_after"
kill -9 -- -"$!" 2>/dev/null || true
sleep 2
(cd "$work/B" && snakemake -s "$repo/Snakefile" -d "$work/B" --unlock > /dev/null 2>&1)
run B 2 > "$work/B2.log" 2>&1
run C 1 > "$work/C.log" 2>&1
python "$repo/workflow/checks/compare_results.py" "$work/A" "$work/B"
python "$repo/workflow/checks/compare_results.py" "$work/A" "$work/C"
echo "scratch runs in $work"
