# Cluster pulls (paper Sec. IV.B, Fig. ClusterPull): one floor-cut pack of the isotropic point
# nearest cluster_pull.n_beads with k ~ cluster_pull.null_space, forced on a cluster and drawn;
# cluster sizes against k and point projections of every isotropic floor response store.

from isostatic.workflow.jobs.cluster_pull import nearest_point

CLUSTER_PULL_POINT = nearest_point(ISOTROPIC_POINTS, CONFIG["cluster_pull"]["n_beads"])

if CLUSTER_PULL_POINT is not None:
    ALL_TARGETS.extend(
        ["results/cluster_pull/cluster_pull.json", "results/figures/cluster_pull.png"]
    )

    rule cluster_pull:
        input:
            ensemble=ensemble_store(CLUSTER_PULL_POINT),
            floors=[response_store(p, "isotropic_floor") for p in ISOTROPIC_POINTS],
        output:
            data="results/cluster_pull/cluster_pull.json",
            figure=report(
                "results/figures/cluster_pull.png",
                caption="../report/cluster_pull.rst",
                category="Isotropic packs",
                labels={"figure": "cluster pull", "point": CLUSTER_PULL_POINT.name},
            ),
        log:
            "results/logs/cluster_pull/cluster_pull.log",
        benchmark:
            "results/benchmarks/cluster_pull/cluster_pull.tsv"
        threads: 1
        conda:
            "../envs/isostatic.yaml"
        params:
            point=CLUSTER_PULL_POINT.to_dict(),
            labels=[p.name for p in ISOTROPIC_POINTS],
            settings=response_settings,
            null_space=CONFIG["cluster_pull"]["null_space"],
            packs=CONFIG["cluster_pull"]["packs"],
            height_step=CONFIG["cluster_pull"]["height_step"],
            require_cluster=CONFIG["cluster_pull"]["require_cluster"],
        script:
            "../scripts/cluster_pull.py"
