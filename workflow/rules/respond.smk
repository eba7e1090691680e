# Response jobs: one per sweep point (Dask inside: one task = one pack with all its forcings).
# Stores: results/responses/{family}/{point}.zarr (schema: isostatic.workflow.jobs.respond).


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
    threads: job_threads("respond")
    # Before the independent speed_accuracy study, which would otherwise hold a core.
    priority: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        point=point_record,
        settings=response_settings,
        seed=CONFIG["seed"],
        max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        code=CODE,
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
    threads: job_threads("respond")
    # Before the independent speed_accuracy study, which would otherwise hold a core.
    priority: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        point=isotropic_record,
        settings=response_settings,
        seed=CONFIG["seed"],
        max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        code=CODE,
    script:
        "../scripts/respond_isotropic.py"
