# Study relation: does phi follow <theta>? Rhombic lattices whose bond angle sets <theta>, packs
# of one sequential point swapped toward P(theta) targets at other angles, the sequential points
# named in relation.sequential_points and the lattice sweep points of relation.lattice_points
# (their phi the angle table's, from their phi-estimates files); every phi estimator per row and the
# fits phi = a + b <theta> (isostatic.experiments.relation_study); at the lattice and sequential
# rows also eta = sigma_xx / sigma_yy (point loads, uniform top load) against the headline phi:
# the null-stress law sqrt(eta) = tan(phi) (isostatic.experiments.eta_relation). The sweep points'
# phi is the angle table's: the light-cone jobs' phi-estimates files.

RELATION_OUTPUTS = {
    "json": "results/fits/relation_phi_theta.json",
    "table": "results/tables/relation_phi_theta.csv",
    "figure": "results/figures/relation/phi_vs_theta.png",
    "estimators_figure": "results/figures/relation/phi_estimators.png",
    "eta_json": "results/fits/relation_eta_phi.json",
    "eta_table": "results/tables/relation_eta_phi.csv",
    "eta_figure": "results/figures/relation/sqrt_eta_vs_tan_phi.png",
}
STUDY_TARGETS["relation"] = lambda: list(RELATION_OUTPUTS.values())


rule relation:
    input:
        sequential=lambda wildcards: [ensemble_store(p) for p in named_points("relation", "sequential_points")],
        sequential_responses=lambda wildcards: [response_store(p) for p in named_points("relation", "sequential_points")],
        lattice=lambda wildcards: [ensemble_store(p) for p in named_points("relation", "lattice_points")],
        lattice_responses=lambda wildcards: [response_store(p) for p in named_points("relation", "lattice_points")],
        sequential_phi=lambda wildcards: [phi_file(p) for p in named_points("relation", "sequential_points")],
        lattice_phi=lambda wildcards: [phi_file(p) for p in named_points("relation", "lattice_points")],
        stamp=GLOBAL_STAMP,
    output:
        json=RELATION_OUTPUTS["json"],
        table=RELATION_OUTPUTS["table"],
        figure=report(
            RELATION_OUTPUTS["figure"],
            caption="../../report/relation.rst",
            category="Contact angles",
            labels={"figure": "phi vs <theta>"},
        ),
        estimators_figure=report(
            RELATION_OUTPUTS["estimators_figure"],
            caption="../../report/phi_estimators.rst",
            category="Contact angles",
            labels={"figure": "phi by estimator"},
        ),
        eta_json=RELATION_OUTPUTS["eta_json"],
        eta_table=RELATION_OUTPUTS["eta_table"],
        eta_figure=report(
            RELATION_OUTPUTS["eta_figure"],
            caption="../../report/relation_eta_phi.rst",
            category="Contact angles",
            labels={"figure": "sqrt(eta) vs tan(phi)"},
        ),
    log:
        "results/logs/relation/relation.log",
    benchmark:
        "results/benchmarks/relation/relation.tsv"
    # One task per row, serially: a two-worker Dask cluster doubled the CPU (144 core s against
    # 68 in the default config, identical outputs; benchmarks/README.md) and was slower in wall.
    threads: 1
    # The longest single job (~70 s): started as soon as its stores exist, beside the other
    # jobs, not last (it was the run's tail).
    priority: 3
    conda:
        "../../envs/isostatic.yaml"
    params:
        labels=lambda wildcards: [p.id for p in named_points("relation", "sequential_points")],
        points=lambda wildcards: [p.to_dict() for p in named_points("relation", "sequential_points")],
        lattice_points=lambda wildcards: [p.to_dict() for p in named_points("relation", "lattice_points")],
        settings=section("relation", "sequential_points", "lattice_points"),
        null_stress=section("null_stress", "sequential_point", "isotropic_point"),
        response=family_response_settings("sequential"),
        lattice_response=family_response_settings("lattice"),
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../../scripts/relation.py"
