# Study cluster_pull (paper Sec. IV.B, Fig. ClusterPull): one floor-cut pack of the isotropic
# point named in cluster_pull.point with k ~ cluster_pull.null_space, forced on a cluster and
# drawn; cluster sizes against k and point projections of every isotropic floor response store.

CLUSTER_PULL_OUTPUTS = {
    "data": "results/cluster_pull/cluster_pull.json",
    "figure": "results/figures/cluster_pull.png",
}
STUDY_TARGETS["cluster_pull"] = lambda: list(CLUSTER_PULL_OUTPUTS.values())


rule cluster_pull:
    input:
        ensemble=lambda wildcards: ensemble_store(named_point("cluster_pull", "point")),
        floors=[response_store(p, "isotropic_floor") for p in ISOTROPIC_POINTS],
    output:
        data=CLUSTER_PULL_OUTPUTS["data"],
        figure=report(
            CLUSTER_PULL_OUTPUTS["figure"],
            caption="../../report/cluster_pull.rst",
            category="Isotropic packs",
            labels={"figure": "cluster pull"},
        ),
    log:
        "results/logs/cluster_pull/cluster_pull.log",
    benchmark:
        "results/benchmarks/cluster_pull/cluster_pull.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        point=lambda wildcards: named_point("cluster_pull", "point").to_dict(),
        labels=[p.name for p in ISOTROPIC_POINTS],
        settings=response_settings,
        null_space=CONFIG["cluster_pull"]["null_space"],
        packs=CONFIG["cluster_pull"]["packs"],
        height_step=CONFIG["cluster_pull"]["height_step"],
        require_cluster=CONFIG["cluster_pull"]["require_cluster"],
        code=CODE,
    script:
        "../../scripts/cluster_pull.py"
