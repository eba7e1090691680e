# Study annealing: annealed floors of the isotropic packs (paper Sec. IV.C, App. B; issues 6
# and 12): isostatic.workflow.jobs.annealing.run_annealing_job on the first `annealing.packs`
# packs of each point named in `annealing.points`; starts, moves, schedule, restarts and the
# responses on the chosen floors all come from the config's `annealing` section.

_ANNEALING = CONFIG["annealing"]
ANNEALING_OUTPUTS = {
    "json": "results/annealing/annealed_floors.json",
    "figure": "results/figures/annealed_floors.png",
    "responses": "results/figures/annealed_floor_responses.png",
}
STUDY_TARGETS["annealing"] = lambda: list(ANNEALING_OUTPUTS.values())


rule annealed_floors:
    input:
        lambda wildcards: [ensemble_store(p) for p in named_points("annealing", "points")],
    output:
        json=ANNEALING_OUTPUTS["json"],
        figure=report(
            ANNEALING_OUTPUTS["figure"],
            caption="../../report/annealed_floors.rst",
            category="Isotropic packs",
        ),
        responses=report(
            ANNEALING_OUTPUTS["responses"],
            caption="../../report/annealed_floors.rst",
            category="Isotropic packs",
        ),
    log:
        "results/logs/annealing/annealed_floors.log",
    benchmark:
        "results/benchmarks/annealing/annealed_floors.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        max_packs=_ANNEALING["packs"],
        steps=_ANNEALING["steps"],
        heights=_ANNEALING["height_fractions"],
        start_spacing=_ANNEALING["start_spacing"],
        max_starts=_ANNEALING["max_starts"],
        repeats=_ANNEALING["repeats"],
        n_reference=_ANNEALING["n_reference"],
        anneal_options={
            key: _ANNEALING[key]
            for key in (
                "band_half_width", "max_span", "jitter", "temperature", "schedule",
                "restart_after", "local_detours", "aim", "stop_after_zero", "energy",
            )
        },
        forcings_per_floor=_ANNEALING["forcings_per_floor"],
        response=family_response_settings("isotropic"),
        n_splits=CONFIG["response"]["isotropic_n_splits"],
        code=CODE,
    script:
        "../../scripts/annealed_floors.py"
