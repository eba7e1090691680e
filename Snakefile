"""isostatic workflow: build ensembles, compute responses, analyse (see docs/ and design.md).

    snakemake --cores 2            # everything in config.yaml
    snakemake --cores 2 -n         # dry run: lists one build job per sweep point

The config is validated by isostatic.workflow.config before any job is scheduled; an invalid key or value
stops the workflow with a message naming it. Each heavy job uses Dask inside, sized from the
rule's threads (or sends its tasks to dask.scheduler when that is set).
"""

from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version

import sys

from isostatic.workflow.config import sweep_points, validate_config
from isostatic.workflow.cost import estimate_cost
from isostatic.errors import ConfigError

min_version("9.0")


configfile: "config.yaml"


try:
    CONFIG = validate_config(config)
except ConfigError as exc:
    raise WorkflowError(f"invalid configuration: {exc}") from None
# Jobs see the validated config (defaults filled): scripts read only dask.scheduler from it;
# every value that shapes a result reaches its job through the rule's params.
config.clear()
config.update(CONFIG)

#: Sweep points by id ("family/point"); every rule looks its parameters up here.
POINTS = {point.id: point for point in sweep_points(CONFIG)}
FAMILIES = sorted({point.family for point in POINTS.values()})

#: Targets of `rule all`; each included rule file appends its own.
ALL_TARGETS = []


wildcard_constraints:
    family="sequential|lattice|isotropic",
    point="[^/]+",


include: "workflow/rules/common.smk"
include: "workflow/rules/build.smk"
include: "workflow/rules/respond.smk"
include: "workflow/rules/moduli.smk"
include: "workflow/rules/nullspace.smk"
include: "workflow/rules/annealing.smk"
include: "workflow/rules/speed_accuracy.smk"
include: "workflow/rules/analyse.smk"
include: "workflow/rules/spectrum.smk"
include: "workflow/rules/contact_swaps.smk"
include: "workflow/rules/null_stress.smk"
include: "workflow/rules/cluster_pull.smk"


onstart:
    # The effective sweep (config.yaml merged with any --configfile) and its estimated cost.
    print(estimate_cost(CONFIG).summary(), file=sys.stderr)


rule all:
    default_target: True
    input:
        ALL_TARGETS,
