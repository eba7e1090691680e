# Study pack_building (benchmark, opt-in; issue 5, chart 3): jammed packs at small N built with
# one minimiser setting varied at a time (force_tol, dphi_min), the same pack seeds for every
# setting. Serial on one core so that the build times are not inflated by a second worker.

PACK_BUILDING_OUTPUTS = {
    "json": "results/speed_accuracy/pack_building.json",
    "png": "results/figures/pack_building.png",
}
STUDY_TARGETS["pack_building"] = lambda: list(PACK_BUILDING_OUTPUTS.values())


rule pack_building:
    input:
        stamp=GLOBAL_STAMP,
    output:
        json=PACK_BUILDING_OUTPUTS["json"],
        png=report(
            PACK_BUILDING_OUTPUTS["png"],
            caption="../../report/pack_building.rst",
            category="Speed and accuracy",
        ),
    log:
        "results/logs/pack_building.log",
    benchmark:
        "results/benchmarks/pack_building.tsv"
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        seed=CONFIG["seed"],
        sizes=CONFIG["speed_accuracy"]["pack_building_sizes"],
        n_packs=CONFIG["speed_accuracy"]["pack_building_packs"],
        alpha=CONFIG["speed_accuracy"]["pack_building_alpha"],
        force_tols=CONFIG["speed_accuracy"]["force_tols"],
        dphi_mins=CONFIG["speed_accuracy"]["dphi_mins"],
        code=CODE,
    script:
        "../../scripts/pack_building.py"
