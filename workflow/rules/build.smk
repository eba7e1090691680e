# Build one ensemble store per sweep point (packs in CSR layout; docs/store_schema.md). The
# point's stamp (common.smk) is the input: a changed seed, pack count or code version re-runs the
# build, and with it everything downstream, even without .snakemake/ metadata.


rule build_ensemble:
    input:
        stamp="results/.stamps/{family}/{point}.json",
    output:
        directory("results/ensembles/{family}/{point}.zarr"),
    log:
        "results/logs/build/{family}/{point}.log",
    benchmark:
        "results/benchmarks/build/{family}/{point}.tsv"
    threads: job_threads("build")
    # Before the independent speed_accuracy study, which would otherwise hold a core.
    priority: 2
    conda:
        "../envs/isostatic.yaml"
    params:
        point=point_record,
        n_packs=n_packs,
        seed=CONFIG["seed"],
        max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        code=CODE,
    script:
        "../scripts/build_ensemble.py"
