# Annealed floors of the isotropic packs (issue 6, "Annealed floors"; paper Sec. IV.C):
# isostatic.workflow.jobs.annealing.run_annealing_job: the first 3 packs of every isotropic size,
# 4 start heights, 1000 steps each (the paper: "on the order of 10^3").

ANNEALING_POINTS = [point for point in POINTS.values() if point.family == "isotropic"]
ANNEALING_JSON = "results/annealing/annealed_floors.json"
ANNEALING_FIGURE = "results/figures/annealed_floors.png"

if ANNEALING_POINTS:
    ALL_TARGETS.extend([ANNEALING_JSON, ANNEALING_FIGURE])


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
    log:
        "results/logs/annealing/annealed_floors.log",
    benchmark:
        "results/benchmarks/annealing/annealed_floors.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        max_packs=3,
        steps=1000,
        heights=[0.0, 0.25, 0.5, 0.75],
        n_reference=3,
    script:
        "../scripts/annealed_floors.py"
