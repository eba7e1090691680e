"""isostatic workflow: build ensembles, compute responses, analyse (see docs/workflow.md).

    snakemake --cores 2                                   # config.yaml: the sweep and its studies
    snakemake --cores 2 -n                                # dry run: the plan
    snakemake --cores 2 --configfile workflow/configs/paper.yaml   # the paper's ensemble sizes

Before any job: every config file is re-parsed strictly (YAML 1.2 numbers, no duplicate keys,
no aliases: isostatic.workflow.yaml_strict), the merged config is validated against
workflow/schemas/config.schema.yaml (isostatic.workflow.config; an invalid key or value stops
the workflow with a message naming it), its cost is estimated and refused above a day of a
laptop unless allow_expensive is set, and the per-point stamps are refreshed
(isostatic.workflow.provenance). `rule all` is get_final_output() (workflow/rules/common.smk):
the sweep's core outputs plus those of each entry of `studies`. Every rule is defined whatever
the config, so `snakemake --list-rules` is the same for every config. A build or response job
estimated above dask.parallel_above_seconds uses Dask inside, sized from --cores (or sends its
tasks to dask.scheduler when that is set); smaller ones run serially, two side by side.
"""

import os

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version

import sys

from isostatic.errors import ConfigError
from isostatic.workflow.config import sweep_points, validate_config
from isostatic.workflow.cost import check_cost
from isostatic.workflow.yaml_strict import load_strict

min_version("9.0")


configfile: "config.yaml"


try:
    # Snakemake has read these files as YAML 1.1; refuse what YAML 1.2 reads otherwise, repeated
    # keys and aliases before any value is used (issue 28.4-5).
    for _path in dict.fromkeys([*workflow.overwrite_configfiles, *workflow.configfiles]):
        load_strict(_path)
    CONFIG = validate_config(config)
    COST = check_cost(CONFIG)
except ConfigError as exc:
    raise WorkflowError(f"invalid configuration: {exc}") from None
# Jobs see the validated config (defaults filled): scripts read only dask.scheduler from it;
# every value that shapes a result reaches its job through the rule's params.
config.clear()
config.update(CONFIG)

# One BLAS thread per job process (Dask's workers set the same): every job is sized by its
# rule's threads and parallel only through Dask processes, and a multi-threaded BLAS on small
# matrices beside another job oversubscribes the cores (measured: a serial isotropic response
# job 5 core seconds with one BLAS thread, 31-38 with two, on 2 busy cores).
for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

#: Sweep points by id ("family/point"); every rule looks its parameters up here.
POINTS = {point.id: point for point in sweep_points(CONFIG)}


wildcard_constraints:
    family="sequential|lattice|isotropic",
    point="[^/]+",


include: "workflow/rules/common.smk"
include: "workflow/rules/build.smk"
include: "workflow/rules/respond.smk"
include: "workflow/rules/moduli.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/studies/null_space.smk"
include: "workflow/rules/studies/annealing.smk"
include: "workflow/rules/studies/density_of_states.smk"
include: "workflow/rules/studies/contact_swaps.smk"
include: "workflow/rules/studies/contact_angles.smk"
include: "workflow/rules/studies/null_stress.smk"
include: "workflow/rules/studies/cluster_pull.smk"
include: "workflow/rules/studies/speed_accuracy.smk"
include: "workflow/rules/studies/ensemble_size.smk"
include: "workflow/rules/studies/pack_building.smk"
include: "workflow/rules/studies/relation.smk"
include: "workflow/rules/reproduction.smk"


onstart:
    # The effective sweep (config.yaml merged with any --configfile) and its estimated cost.
    print(COST.summary(workflow.cores), file=sys.stderr)
    print(f"isostatic: code version {CODE}", file=sys.stderr)


rule all:
    default_target: True
    input:
        get_final_output(),
