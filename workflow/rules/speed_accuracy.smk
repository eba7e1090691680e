# Speed against accuracy (issue 5): every force solver and both null-space counts on packs of
# each family at two or three sizes. Builds its own small packs from the config seed.


SPEED_ACCURACY = {
    "solvers_json": "results/speed_accuracy/solvers.json",
    "solvers_png": "results/figures/solver_speed_accuracy.png",
    "rank_json": "results/speed_accuracy/null_space_counting.json",
    "rank_png": "results/figures/null_space_counting.png",
}
ALL_TARGETS.extend(SPEED_ACCURACY.values())


rule speed_accuracy:
    output:
        solvers_json=SPEED_ACCURACY["solvers_json"],
        solvers_png=report(
            SPEED_ACCURACY["solvers_png"],
            caption="../report/solver_speed_accuracy.rst",
            category="Speed and accuracy",
        ),
        rank_json=SPEED_ACCURACY["rank_json"],
        rank_png=report(
            SPEED_ACCURACY["rank_png"],
            caption="../report/null_space_counting.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/speed_accuracy.log",
    benchmark:
        "results/benchmarks/speed_accuracy.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        n_loads=CONFIG["speed_accuracy"]["n_loads"],
        sizes=CONFIG["speed_accuracy"]["sizes"],
    script:
        "../scripts/speed_accuracy.py"


# Chart 2 (issue 5): light-cone angle, its error and c(N_R) against the number of realisations
# and their compute cost, from the stored response profiles of the sequential and lattice points
# (no re-solving). Costs from the ensemble stores' per-pack build times, else the build/respond
# benchmark files (read if present; they are written by the jobs that make the inputs).

from isostatic.workflow.jobs.ensemble_size import ensemble_size_inputs

ENSEMBLE_SIZE_POINTS = RESPONSE_POINTS
SPEED_ACCURACY_STUDY = {
    "ensemble_size_json": "results/speed_accuracy/ensemble_size.json",
    "ensemble_size_png": "results/figures/ensemble_size.png",
    "pack_building_json": "results/speed_accuracy/pack_building.json",
    "pack_building_png": "results/figures/pack_building.png",
}
ALL_TARGETS.extend(SPEED_ACCURACY_STUDY.values())


rule ensemble_size:
    input:
        responses=[f"results/responses/{p.id}.zarr" for p in ENSEMBLE_SIZE_POINTS],
        ensembles=[f"results/ensembles/{p.id}.zarr" for p in ENSEMBLE_SIZE_POINTS],
    output:
        json=SPEED_ACCURACY_STUDY["ensemble_size_json"],
        png=report(
            SPEED_ACCURACY_STUDY["ensemble_size_png"],
            caption="../report/ensemble_size.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/ensemble_size.log",
    benchmark:
        "results/benchmarks/ensemble_size.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        points=[ensemble_size_inputs(p) for p in ENSEMBLE_SIZE_POINTS],
        n_draws=CONFIG["speed_accuracy"]["ensemble_draws"],
        n_bootstrap=CONFIG["speed_accuracy"]["ensemble_bootstrap"],
        targets=CONFIG["speed_accuracy"]["ensemble_targets"],
    script:
        "../scripts/ensemble_size.py"


# Chart 3 (issue 5): jammed packs at small N built with one minimiser setting varied at a time
# (force_tol, dphi_min), the same pack seeds for every setting. Serial on one core so that the
# build times are not inflated by a second worker; ~1 minute.


rule pack_building:
    output:
        json=SPEED_ACCURACY_STUDY["pack_building_json"],
        png=report(
            SPEED_ACCURACY_STUDY["pack_building_png"],
            caption="../report/pack_building.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/pack_building.log",
    benchmark:
        "results/benchmarks/pack_building.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        sizes=CONFIG["speed_accuracy"]["pack_building_sizes"],
        n_packs=CONFIG["speed_accuracy"]["pack_building_packs"],
        alpha=CONFIG["speed_accuracy"]["pack_building_alpha"],
        force_tols=CONFIG["speed_accuracy"]["force_tols"],
        dphi_mins=CONFIG["speed_accuracy"]["dphi_mins"],
    script:
        "../scripts/pack_building.py"
