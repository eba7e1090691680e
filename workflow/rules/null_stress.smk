# The null-stress test (issue 14; paper Sec. III Fig. PullAtAngle, Sec. V Figs. HardTopContours
# and NullStress, the uniform load of Head et al.). Config: null_stress (schema defaults: the
# sequential bidisperse 1.4 point, the isotropic point nearest N = 500, 10 forcings per pack,
# angles 0-60 degrees, w = 1 d for the maps and 4 d for the ratios).
# Job bodies: isostatic.workflow.jobs.null_stress.

from isostatic.workflow.jobs.null_stress import (
    NullStressSettings,
    choose_points as null_stress_points,
    output_paths as null_stress_paths,
)

NULL_STRESS = CONFIG["null_stress"]
NS_SEQ, NS_ISO = null_stress_points(CONFIG)
NS_PATHS = null_stress_paths()
NS_SETTINGS = NullStressSettings.from_config(CONFIG).to_dict()
NS_ON = bool(NULL_STRESS["enabled"]) and NS_SEQ is not None
NS_ISO_ON = NS_ON and NS_ISO is not None


if NS_ON:
    ALL_TARGETS.extend(NS_PATHS["pull_at_angle"].values())
if NS_ISO_ON:
    ALL_TARGETS.extend(
        [NS_PATHS["null_stress"][k] for k in ("json", "figure", "maps_figure")]
    )


if NS_ISO_ON:

    rule null_stress:
        input:
            sequential=ensemble_store(NS_SEQ),
            isotropic=ensemble_store(NS_ISO),
            moduli=f"results/moduli/{NS_ISO.id}.json",
            light_cone=f"results/fits/light_cone/{NS_SEQ.id}.json",
        output:
            json=NS_PATHS["null_stress"]["json"],
            store=directory(NS_PATHS["null_stress"]["store"]),
            figure=report(
                NS_PATHS["null_stress"]["figure"],
                caption="../report/null_stress.rst",
                category="Null-stress test",
                labels={"figure": "stress ratios and uniform load"},
            ),
            maps_figure=report(
                NS_PATHS["null_stress"]["maps_figure"],
                caption="../report/stress_maps.rst",
                category="Null-stress test",
                labels={"figure": "stress maps (hard ceiling)"},
            ),
        log:
            "results/logs/null_stress/null_stress.log",
        benchmark:
            "results/benchmarks/null_stress/null_stress.tsv"
        threads: 1
        conda:
            "../envs/isostatic.yaml"
        params:
            sequential_point=NS_SEQ.to_dict(),
            isotropic_point=NS_ISO.to_dict(),
            settings=NS_SETTINGS,
            response=family_response_settings("sequential"),
            seed=CONFIG["seed"],
        script:
            "../scripts/null_stress.py"


if NS_ON:

    rule pull_at_angle:
        input:
            ensemble_store(NS_SEQ),
        output:
            json=NS_PATHS["pull_at_angle"]["json"],
            figure=report(
                NS_PATHS["pull_at_angle"]["figure"],
                caption="../report/pull_at_angle.rst",
                category="Null-stress test",
                labels={"figure": "pulling at an angle"},
            ),
        log:
            "results/logs/null_stress/pull_at_angle.log",
        benchmark:
            "results/benchmarks/null_stress/pull_at_angle.tsv"
        threads: 1
        conda:
            "../envs/isostatic.yaml"
        params:
            point=NS_SEQ.to_dict(),
            settings=NS_SETTINGS,
            response=family_response_settings("sequential"),
            seed=CONFIG["seed"],
        script:
            "../scripts/null_stress_pull_at_angle.py"
