# Study null_stress (issue 14; paper Sec. III Fig. PullAtAngle, Sec. V Figs. HardTopContours
# and NullStress, the uniform load of Head et al.) on the points named in
# null_stress.sequential_point and null_stress.isotropic_point (null: the pull at an angle
# only). Job bodies: isostatic.workflow.jobs.null_stress; the scripts turn params.settings (the
# config section) into NullStressSettings.

NULL_STRESS_OUTPUTS = {
    "json": "results/null_stress/null_stress.json",
    "store": "results/null_stress/stress_maps.zarr",
    "figure": "results/figures/null_stress.png",
    "maps_figure": "results/figures/stress_maps.png",
}
PULL_AT_ANGLE_OUTPUTS = {
    "json": "results/pull_at_angle/pull_at_angle.json",
    "figure": "results/figures/pull_at_angle.png",
}
NULL_STRESS_SETTINGS = section("null_stress", "sequential_point", "isotropic_point")


STUDY_TARGETS["null_stress"] = null_stress_targets


rule null_stress:
    input:
        sequential=lambda wildcards: ensemble_store(ns_point("sequential_point")(wildcards)),
        isotropic=lambda wildcards: ensemble_store(ns_point("isotropic_point")(wildcards)),
        moduli=lambda wildcards: f"results/moduli/{ns_point('isotropic_point')(wildcards).id}.json",
        light_cone=lambda wildcards: (
            f"results/fits/light_cone/{ns_point('sequential_point')(wildcards).id}.json"
        ),
    output:
        json=NULL_STRESS_OUTPUTS["json"],
        store=directory(NULL_STRESS_OUTPUTS["store"]),
        figure=report(
            NULL_STRESS_OUTPUTS["figure"],
            caption="../../report/null_stress.rst",
            category="Null-stress test",
            labels={"figure": "stress ratios and uniform load"},
        ),
        maps_figure=report(
            NULL_STRESS_OUTPUTS["maps_figure"],
            caption="../../report/stress_maps.rst",
            category="Null-stress test",
            labels={"figure": "stress maps (hard ceiling)"},
        ),
    log:
        "results/logs/null_stress/null_stress.log",
    benchmark:
        "results/benchmarks/null_stress/null_stress.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        sequential_point=lambda wildcards: ns_point("sequential_point")(wildcards).to_dict(),
        isotropic_point=lambda wildcards: ns_point("isotropic_point")(wildcards).to_dict(),
        settings=NULL_STRESS_SETTINGS,
        response=family_response_settings("sequential"),
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../../scripts/null_stress.py"


rule pull_at_angle:
    input:
        lambda wildcards: ensemble_store(ns_point("sequential_point")(wildcards)),
    output:
        json=PULL_AT_ANGLE_OUTPUTS["json"],
        figure=report(
            PULL_AT_ANGLE_OUTPUTS["figure"],
            caption="../../report/pull_at_angle.rst",
            category="Null-stress test",
            labels={"figure": "pulling at an angle"},
        ),
    log:
        "results/logs/null_stress/pull_at_angle.log",
    benchmark:
        "results/benchmarks/null_stress/pull_at_angle.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        point=lambda wildcards: ns_point("sequential_point")(wildcards).to_dict(),
        settings=NULL_STRESS_SETTINGS,
        response=family_response_settings("sequential"),
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../../scripts/null_stress_pull_at_angle.py"
