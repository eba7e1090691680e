# Study ensemble_size (benchmark, opt-in; issue 5, chart 2): light-cone angle, its error and
# c(N_R) against the number of realisations and their compute cost, from the stored response
# profiles of every sequential and lattice point (no re-solving). Costs from the ensemble
# stores' per-pack build times, else the build/respond benchmark files (read if present).

ENSEMBLE_SIZE_OUTPUTS = {
    "json": "results/speed_accuracy/ensemble_size.json",
    "png": "results/figures/ensemble_size.png",
}
STUDY_TARGETS["ensemble_size"] = lambda: list(ENSEMBLE_SIZE_OUTPUTS.values())


rule ensemble_size:
    input:
        responses=[response_store(p) for p in RESPONSE_POINTS],
        ensembles=[ensemble_store(p) for p in RESPONSE_POINTS],
    output:
        json=ENSEMBLE_SIZE_OUTPUTS["json"],
        png=report(
            ENSEMBLE_SIZE_OUTPUTS["png"],
            caption="../../report/ensemble_size.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/ensemble_size.log",
    benchmark:
        "results/benchmarks/ensemble_size.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        points=[ensemble_size_inputs(p) for p in RESPONSE_POINTS],
        n_draws=CONFIG["speed_accuracy"]["ensemble_draws"],
        n_bootstrap=CONFIG["speed_accuracy"]["ensemble_bootstrap"],
        targets=CONFIG["speed_accuracy"]["ensemble_targets"],
        code=CODE,
    script:
        "../../scripts/ensemble_size.py"
