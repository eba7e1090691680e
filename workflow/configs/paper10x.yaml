# Ten times the paper's ensembles (issue 16): a cluster configuration. Give it on top of the
# paper config, which sets everything else:
#   snakemake --profile workflow/profiles/slurm \
#     --configfile workflow/configs/paper.yaml workflow/configs/paper10x.yaml
# Estimated cost (isostatic.workflow.cost, from benchmarks/README.md per-pack costs; printed at the
# start of the run): see README "Beyond one machine". On 2 cores this is days; on a cluster with
# build/respond jobs of 8 cores each (the SLURM profile) the sweep points run in parallel.
ensemble:
  packs: {sequential: 2970, lattice: 450, isotropic: 1200}
  forcings_per_pack: {sequential: 10, lattice: 10, isotropic: 20}
# Days on a laptop: above the cost limit of isostatic.workflow.cost.
allow_expensive: true
