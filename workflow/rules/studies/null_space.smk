# Study null_space: null-space statistics of straight floors in every isotropic point's packs
# (paper Figs. HyperstaticNullVectors, NumberNullVectors; Appendix B):
# isostatic.workflow.jobs.null_space.run_nullspace_job.

NULLSPACE_JSON = "results/nullspace/null_space_statistics.json"
NULLSPACE_FIGURES = expand(
    "results/figures/null_space_{name}.png", name=["decay", "dimension", "histogram"]
)
STUDY_TARGETS["null_space"] = lambda: [NULLSPACE_JSON, *NULLSPACE_FIGURES]


rule null_space_statistics:
    input:
        [ensemble_store(point) for point in ISOTROPIC_POINTS],
    output:
        json=NULLSPACE_JSON,
        figures=NULLSPACE_FIGURES,
    log:
        "results/logs/nullspace/null_space_statistics.log",
    benchmark:
        "results/benchmarks/nullspace/null_space_statistics.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        spacing=CONFIG["null_space"]["spacing"],
        # At most this many packs per size: the statistics converge long before the paper's
        # ensemble sizes, and all 600 paper-size packs take tens of minutes.
        max_packs=CONFIG["null_space"]["max_packs"],
        code=CODE,
    script:
        "../../scripts/nullspace.py"
