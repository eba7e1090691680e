# Response jobs: one per sweep point (Dask inside: one task = one pack with all its forcings).
# Stores: results/responses/{family}/{point}.zarr (schema in isostatic.workflow.jobs.respond).

from isostatic.workflow.jobs.respond import response_store_path as response_store

RESPONSE_POINTS = [p for p in POINTS.values() if p.family in ("sequential", "lattice")]
ISOTROPIC_POINTS = [p for p in POINTS.values() if p.family == "isotropic"]


ALL_TARGETS.extend(response_store(p) for p in RESPONSE_POINTS)
ALL_TARGETS.extend(response_store(p, "isotropic_floor") for p in ISOTROPIC_POINTS)
ALL_TARGETS.extend(response_store(p, "isotropic_ceiling") for p in ISOTROPIC_POINTS)
ALL_TARGETS.extend(response_store(p, "isotropic_hyperstatic_ceiling") for p in ISOTROPIC_POINTS)


rule respond:
    input:
        "results/ensembles/{family}/{point}.zarr",
    output:
        directory("results/responses/{family}/{point}.zarr"),
    wildcard_constraints:
        family="sequential|lattice",
    log:
        "results/logs/respond/{family}/{point}.log",
    benchmark:
        "results/benchmarks/respond/{family}/{point}.tsv"
    threads: 2
    # Before the independent speed_accuracy study, which would otherwise hold a core.
    priority: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        point_id=lambda wildcards: sweep_point(wildcards).id,
    script:
        "../scripts/respond.py"


rule respond_isotropic:
    input:
        "results/ensembles/isotropic/{point}.zarr",
    output:
        floor=directory("results/responses/isotropic_floor/{point}.zarr"),
        ceiling=directory("results/responses/isotropic_ceiling/{point}.zarr"),
        # The same packs with contacts between all nearest-neighbour pairs (Z ~ 5.7), same
        # forcings; computed in the same Dask task per pack as the other two.
        hyperstatic=directory("results/responses/isotropic_hyperstatic_ceiling/{point}.zarr"),
    log:
        "results/logs/respond/isotropic/{point}.log",
    benchmark:
        "results/benchmarks/respond/isotropic/{point}.tsv"
    threads: 2
    # Before the independent speed_accuracy study, which would otherwise hold a core.
    priority: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        point_id=lambda wildcards: f"isotropic/{wildcards.point}",
    script:
        "../scripts/respond_isotropic.py"
