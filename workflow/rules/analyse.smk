# Final rules: read stores only (no heavy compute). Figures and tables go into the HTML report
# (snakemake --report results/report.html) with the captions under workflow/report/.

report: "../report/workflow.rst"

# Targets: core_output() in common.smk. NOISE_INPUTS (common.smk) are chosen by
# isostatic.workflow.targets.noise_inputs.

TABLE_POINTS = RESPONSE_POINTS


# One job per sequential or lattice point runs the pack bootstrap of every phi estimator once
# (the phi-estimates file, read by the angle table and the relation study) and draws both of the
# point's figures: the light cone at the response depth with its fit, and the map at every
# stored depth.
rule light_cone:
    input:
        ensemble="results/ensembles/{family}/{point}.zarr",
        responses="results/responses/{family}/{point}.zarr",
    output:
        phi="results/fits/phi_estimates/{family}/{point}.json",
        light_cone=report(
            "results/figures/light_cone/{family}/{point}.png",
            caption="../report/light_cone.rst",
            category="Light cones",
            subcategory="{family}",
            labels={"family": "{family}", "point": "{point}"},
        ),
        fit="results/fits/light_cone/{family}/{point}.json",
        response_map=report(
            "results/figures/response_map/{family}/{point}.png",
            caption="../report/response_map.rst",
            category="Light cones",
            subcategory="{family}",
            labels={"figure": "response map", "point": "{point}"},
        ),
    wildcard_constraints:
        family="sequential|lattice",
    log:
        "results/logs/analyse/light_cone/{family}/{point}.log",
    # The relation study (priority 3) and the angle table wait for these files.
    priority: 3
    conda:
        "../envs/isostatic.yaml"
    params:
        point=point_record,
        code=CODE,
    script:
        "../scripts/light_cone.py"


rule angle_table:
    input:
        ensembles=[ensemble_store(p) for p in TABLE_POINTS],
        responses=[response_store(p) for p in TABLE_POINTS],
        phi=[phi_file(p) for p in TABLE_POINTS],
    output:
        csv=report(
            "results/tables/contact_angle_vs_light_cone.csv",
            caption="../report/angle_table.rst",
            category="Tables",
        ),
        md="results/tables/contact_angle_vs_light_cone.md",
    log:
        "results/logs/analyse/angle_table.log",
    conda:
        "../envs/isostatic.yaml"
    params:
        points=[p.to_dict() for p in TABLE_POINTS],
        code=CODE,
    script:
        "../scripts/angle_table.py"


rule noise_function_figure:
    input:
        [path for _, path in NOISE_INPUTS],
    output:
        figure=report(
            "results/figures/noise_function.png",
            caption="../report/noise_function.rst",
            category="Isotropic packs",
        ),
        fit="results/fits/noise_function.json",
    log:
        "results/logs/analyse/noise_function.log",
    conda:
        "../envs/isostatic.yaml"
    params:
        labels=[label for label, _ in NOISE_INPUTS],
        n_splits=CONFIG["response"]["isotropic_n_splits"],
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../scripts/noise_function.py"


rule hard_top_figure:
    input:
        ceiling="results/responses/isotropic_ceiling/{point}.zarr",
        floor="results/responses/isotropic_floor/{point}.zarr",
        hyperstatic="results/responses/isotropic_hyperstatic_ceiling/{point}.zarr",
    output:
        figure=report(
            "results/figures/hard_top_response/{point}.png",
            caption="../report/hard_top.rst",
            category="Isotropic packs",
            labels={"figure": "hard-top response", "point": "{point}"},
        ),
        fit="results/fits/hard_top_response/{point}.json",
    log:
        "results/logs/analyse/hard_top/{point}.log",
    conda:
        "../envs/isostatic.yaml"
    params:
        point=isotropic_record,
        code=CODE,
    script:
        "../scripts/hard_top_figure.py"


