# Named helpers shared by the files of rules (point subsets, paths, params, the per-point stamps,
# the studies' helpers) and get_final_output(), the targets of `all`. The Snakefile defines
# CONFIG (validated once) and POINTS before including this file. Every config value a job uses reaches it through the
# params built here, so an edit re-runs exactly the jobs whose params change (Snakemake's params
# rerun trigger); the stamps do the same for the seed, the pack counts and the code version when
# .snakemake/ is gone (isostatic.workflow.provenance).

import dataclasses

from isostatic.forcing import ResponseSettings
from isostatic.workflow.cost import point_seconds
from isostatic.workflow.provenance import code_version, write_stamp
from isostatic.workflow.targets import noise_inputs


# ------------------------------------------------------------------------------ point subsets
def points_of(*families):
    """Sweep points of the given families, in config order."""
    return [p for p in POINTS.values() if p.family in families]


RESPONSE_POINTS = points_of("sequential", "lattice")
ISOTROPIC_POINTS = points_of("isotropic")
#: The three response experiments of every isotropic point (one job writes all three).
ISOTROPIC_EXPERIMENTS = ("isotropic_floor", "isotropic_ceiling", "isotropic_hyperstatic_ceiling")
STUDIES = tuple(CONFIG["studies"])
#: Targets of each study, registered by its file under workflow/rules/studies/.
STUDY_TARGETS = {}


def sweep_point(wildcards):
    """The SweepPoint of a job's {family}/{point} wildcards; an unknown id is an error."""
    point_id = f"{wildcards.family}/{wildcards.point}"
    if point_id not in POINTS:
        raise WorkflowError(
            f"{point_id!r} is not a sweep point of the config; known: {sorted(POINTS)}"
        )
    return POINTS[point_id]


def isotropic_point(wildcards):
    """The SweepPoint of an isotropic job's {point} wildcard."""
    return POINTS[f"isotropic/{wildcards.point}"]


def named_point(section, key):
    """The sweep point a study names at CONFIG[section][key] (None when null); the config
    check has made sure that a named point of a study in `studies` exists."""
    point_id = CONFIG[section][key]
    return None if point_id is None else POINTS[point_id]


def named_points(section, key):
    """The sweep points a study names in the list CONFIG[section][key]."""
    return [POINTS[point_id] for point_id in CONFIG[section][key]]


# ------------------------------------------------------------------------------ paths
def ensemble_store(point):
    """Path of a sweep point's ensemble store."""
    return f"results/ensembles/{point.id}.zarr"


def response_store(point, experiment=None):
    """Path of a sweep point's response store: results/responses/{family}/{point}.zarr, or for
    an isotropic experiment (ISOTROPIC_EXPERIMENTS) results/responses/{experiment}/{point}.zarr."""
    if experiment is None:
        return f"results/responses/{point.id}.zarr"
    return f"results/responses/{experiment}/{point.name}.zarr"


def phi_file(point):
    """Path of a response point's phi-estimates file (isostatic.workflow.phi_file)."""
    return f"results/fits/phi_estimates/{point.id}.json"


NOISE_INPUTS = noise_inputs(list(POINTS.values()))


# ------------------------------------------------------------------------------ provenance
#: The code version in every job's params: the library's content hash, or the pinned string.
CODE = code_version(CONFIG)
#: Stamp of the studies that build their own packs (seed and code only).
GLOBAL_STAMP = "results/.stamps/global.json"


def stamp_path(point):
    """The stamp of a sweep point: what shapes its ensemble, an input of its build job."""
    return f"results/.stamps/{point.id}.json"


# Written at parse time only when the content changes, so an unchanged config keeps the mtimes.
for _point in POINTS.values():
    write_stamp(
        stamp_path(_point),
        {
            "point": _point.to_dict(),
            "seed": CONFIG["seed"],
            "packs": CONFIG["ensemble"]["packs"][_point.family],
            "max_failure_rate": CONFIG["ensemble"]["max_failure_rate"],
            "code": CODE,
        },
    )
write_stamp(GLOBAL_STAMP, {"seed": CONFIG["seed"], "code": CODE})


# ------------------------------------------------------------------------------ params
def point_record(wildcards):
    """The job's sweep point as a plain dict (SweepPoint(**record) rebuilds it)."""
    return sweep_point(wildcards).to_dict()


def isotropic_record(wildcards):
    """An isotropic job's sweep point as a plain dict."""
    return isotropic_point(wildcards).to_dict()


def job_threads(stage):
    """Threads of a point's ``build`` or ``respond`` job: 1 (serial, no Dask cluster to start)
    when its estimated serial time is below dask.parallel_above_seconds, else all of --cores."""

    def threads(wildcards):
        family = getattr(wildcards, "family", "isotropic")
        seconds = point_seconds(CONFIG, POINTS[f"{family}/{wildcards.point}"])[stage]
        return 1 if seconds < CONFIG["dask"]["parallel_above_seconds"] else (workflow.cores or 1)

    return threads


def n_packs(wildcards):
    """Packs to build for the job's family (ensemble.packs.<family>)."""
    return CONFIG["ensemble"]["packs"][wildcards.family]


def response_settings(wildcards):
    """The response settings of the job's family (response.*, forcings_per_pack) as a dict."""
    family = getattr(wildcards, "family", "isotropic")
    return dataclasses.asdict(ResponseSettings.from_config(CONFIG, family))


def family_response_settings(family):
    """The response settings of a family (response.*, forcings_per_pack) as a dict."""
    return dataclasses.asdict(ResponseSettings.from_config(CONFIG, family))


def section(name, *drop):
    """A validated config section as a plain dict, without the keys that name points."""
    return {k: v for k, v in CONFIG[name].items() if k not in drop}


# ------------------------------------------------------------------------------ study helpers
# Used by the files under studies/ (which hold rules only); they read the points a study names.
def null_stress_targets():
    out = list(PULL_AT_ANGLE_OUTPUTS.values())
    if named_point("null_stress", "isotropic_point") is not None:
        out += [NULL_STRESS_OUTPUTS[k] for k in ("json", "figure", "maps_figure")]
    return out


def ns_point(key):
    return lambda wildcards: named_point("null_stress", key)


def swap_store(experiment):
    """Workflow path of a swap experiment's response store."""
    return f"results/contact_swaps/responses/{experiment}.zarr"


def swap_response_settings(family):
    """The family's response settings with contact_swaps.forcings_per_pack forcings."""
    return {
        **family_response_settings(family),
        "forcings": CONFIG["contact_swaps"]["forcings_per_pack"],
    }


def swap_isotropic_on():
    """Whether the isotropic experiments run (contact_swaps.isotropic_point is not null)."""
    return named_point("contact_swaps", "isotropic_point") is not None


def swap_experiments():
    """The experiments the summary reads: the isotropic ones only with an isotropic point."""
    return list(SWAP_SEQUENTIAL) + (list(SWAP_ISOTROPIC) if swap_isotropic_on() else [])


def swap_point(key):
    return lambda wildcards: named_point("contact_swaps", key)


def angle_inputs():
    """The job's inputs: {role: ensemble store} and, for the kagome lattices, [id, kind,
    ensemble store, response store] rows."""
    inputs = {}
    for role, key in (
        ("sequential", "sequential_point"),
        ("isotropic", "isotropic_point"),
        ("bidisperse_large", "bidisperse_point"),
    ):
        point = named_point("contact_angles", key)
        if point is not None:
            inputs[role] = ensemble_store(point)
    kagome = [
        [p.id, p.parameters["kind"], ensemble_store(p), response_store(p)]
        for p in named_points("contact_angles", "kagome_points")
    ]
    return inputs, kagome


def ensemble_size_inputs(point):
    """Workflow paths of a sequential or lattice point for the ensemble-size job."""
    kind = point.parameters.get("dispersity", point.parameters.get("kind", ""))
    return {
        "id": point.id,
        "kind": str(kind),
        "response": response_store(point),
        "ensemble": ensemble_store(point),
        "build_benchmark": f"results/benchmarks/build/{point.id}.tsv",
        "respond_benchmark": f"results/benchmarks/respond/{point.id}.tsv",
    }


# ------------------------------------------------------------------------------ targets
def core_output():
    """The sweep's own outputs: ensembles, responses, phi estimates, light cones, response maps,
    hard-top figures, moduli and their fit, the angle table and the noise function."""
    resp = [p.id for p in RESPONSE_POINTS]
    iso = [p.name for p in ISOTROPIC_POINTS]
    out = expand("results/ensembles/{point}.zarr", point=POINTS)
    out += expand("results/responses/{point}.zarr", point=resp)
    out += expand(
        "results/responses/{experiment}/{point}.zarr", experiment=ISOTROPIC_EXPERIMENTS, point=iso
    )
    out += expand("results/figures/{figure}/{point}.png", figure=["light_cone", "response_map"], point=resp)
    out += expand("results/fits/phi_estimates/{point}.json", point=resp)
    out += expand("results/figures/hard_top_response/{point}.png", point=iso)
    out += expand("results/moduli/isotropic/{point}.json", point=iso)
    if iso:
        out += ["results/fits/moduli_power_law.json", "results/figures/moduli_power_law.png"]
    if resp:
        out += expand("results/tables/contact_angle_vs_light_cone.{ext}", ext=["csv", "md"])
    if NOISE_INPUTS:
        out.append("results/figures/noise_function.png")
    return out


def get_final_output():
    """The targets of `all`, the default target: the core outputs, each study's and the
    reproduction page (REPRODUCTION_OUTPUTS, workflow/rules/reproduction.smk)."""
    out = core_output()
    for study in STUDIES:
        out += STUDY_TARGETS[study]()
    return out + list(REPRODUCTION_OUTPUTS)
