# Snakemake profile for a SLURM cluster (snakemake-executor-plugin-slurm; `pip install
# snakemake-executor-plugin-slurm`). Use it with the paper profile's config, for example
#   snakemake --profile workflow/profiles/slurm --configfile workflow/configs/paper.yaml
# Set slurm_partition / slurm_account for your site. Resources per rule come from the rules'
# `benchmark:` files of the paper profile measured on a 2-core machine (2026-12-13, README "The
# workflow"): runtime is 3x the longest measured job of the rule (at least 10 min), memory 2x the
# largest peak RSS rounded up (at least 2 GB). With more packs per point, a build or response job
# scales linearly in its packs divided by its cpus_per_task: raise runtime accordingly, or send
# the Dask side of each job to a dask-jobqueue cluster (README "Beyond one machine").
executor: slurm
jobs: 200
latency-wait: 60
retries: 1
rerun-incomplete: true
default-resources:
  slurm_partition: "normal"
  slurm_account: ""
  runtime: 30
  mem_mb: 2000
  cpus_per_task: 1
set-threads:
  build_ensemble: 8
  respond: 8
  respond_isotropic: 8
  contact_swaps_sequential: 4
  contact_swaps_isotropic: 4
  null_stress: 4
  pull_at_angle: 4
  pack_building: 4
  relation: 4
set-resources:
  build_ensemble: {runtime: 60, mem_mb: 4000, cpus_per_task: 8}
  respond: {runtime: 30, mem_mb: 4000, cpus_per_task: 8}
  respond_isotropic: {runtime: 30, mem_mb: 4000, cpus_per_task: 8}
  moduli: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  relation: {runtime: 60, mem_mb: 4000, cpus_per_task: 4}
  reproduction: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  moduli_fit: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  null_space_statistics: {runtime: 20, mem_mb: 4000, cpus_per_task: 1}
  annealed_floors: {runtime: 60, mem_mb: 4000, cpus_per_task: 1}
  density_of_states: {runtime: 20, mem_mb: 8000, cpus_per_task: 2}
  speed_accuracy: {runtime: 20, mem_mb: 4000, cpus_per_task: 1}
  ensemble_size: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  pack_building: {runtime: 20, mem_mb: 2000, cpus_per_task: 4}
  angle_table: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  light_cone: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  noise_function_figure: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  hard_top_figure: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  contact_swaps_sequential: {runtime: 60, mem_mb: 4000, cpus_per_task: 4}
  contact_swaps_isotropic: {runtime: 60, mem_mb: 4000, cpus_per_task: 4}
  contact_swaps_summary: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  angle_figures: {runtime: 10, mem_mb: 2000, cpus_per_task: 1}
  null_stress: {runtime: 60, mem_mb: 4000, cpus_per_task: 4}
  pull_at_angle: {runtime: 30, mem_mb: 4000, cpus_per_task: 4}
  cluster_pull: {runtime: 20, mem_mb: 4000, cpus_per_task: 1}
