# Study speed_accuracy (benchmark, opt-in; issue 5): every force solver and both null-space
# counts on packs of each family at two or three sizes. Builds its own small packs from the
# config seed (the global stamp carries the seed and the code version).

SPEED_ACCURACY = {
    "solvers_json": "results/speed_accuracy/solvers.json",
    "solvers_png": "results/figures/solver_speed_accuracy.png",
    "rank_json": "results/speed_accuracy/null_space_counting.json",
    "rank_png": "results/figures/null_space_counting.png",
}
STUDY_TARGETS["speed_accuracy"] = lambda: list(SPEED_ACCURACY.values())


rule speed_accuracy:
    input:
        stamp=GLOBAL_STAMP,
    output:
        solvers_json=SPEED_ACCURACY["solvers_json"],
        solvers_png=report(
            SPEED_ACCURACY["solvers_png"],
            caption="../../report/solver_speed_accuracy.rst",
            category="Speed and accuracy",
        ),
        rank_json=SPEED_ACCURACY["rank_json"],
        rank_png=report(
            SPEED_ACCURACY["rank_png"],
            caption="../../report/null_space_counting.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/speed_accuracy.log",
    benchmark:
        "results/benchmarks/speed_accuracy.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        n_loads=CONFIG["speed_accuracy"]["n_loads"],
        sizes=CONFIG["speed_accuracy"]["sizes"],
        code=CODE,
    script:
        "../../scripts/speed_accuracy.py"
