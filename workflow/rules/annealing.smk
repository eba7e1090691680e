# Annealed floors of the isotropic packs (paper Sec. IV.C, App. B; issues 6 and 12):
# isostatic.workflow.jobs.annealing.run_annealing_job on the first `annealing.packs` packs of
# every isotropic size up to `annealing.max_n_beads`; starts, moves, schedule, restarts and the
# responses on the chosen floors all come from the config's `annealing` section.

_ANNEALING = CONFIG["annealing"]
ANNEALING_POINTS = [
    point
    for point in POINTS.values()
    if point.family == "isotropic"
    and (_ANNEALING["max_n_beads"] is None or point.parameters["n_beads"] <= _ANNEALING["max_n_beads"])
]
ANNEALING_JSON = "results/annealing/annealed_floors.json"
ANNEALING_FIGURE = "results/figures/annealed_floors.png"
ANNEALING_RESPONSE_FIGURE = "results/figures/annealed_floor_responses.png"

if ANNEALING_POINTS:
    ALL_TARGETS.extend([ANNEALING_JSON, ANNEALING_FIGURE, ANNEALING_RESPONSE_FIGURE])


rule annealed_floors:
    input:
        [ensemble_store(point) for point in ANNEALING_POINTS],
    output:
        json=ANNEALING_JSON,
        figure=report(
            ANNEALING_FIGURE,
            caption="../report/annealed_floors.rst",
            category="Isotropic packs",
        ),
        responses=report(
            ANNEALING_RESPONSE_FIGURE,
            caption="../report/annealed_floors.rst",
            category="Isotropic packs",
        ),
    log:
        "results/logs/annealing/annealed_floors.log",
    benchmark:
        "results/benchmarks/annealing/annealed_floors.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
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
        response=response_settings(None),  # the isotropic settings
        n_splits=CONFIG["response"]["isotropic_n_splits"],
    script:
        "../scripts/annealed_floors.py"
