# Study contact_swaps (paper Sec. VI, Fig. FixContactAngles; issue 15): reshape P(theta) of a
# few packs of the points named in contact_swaps.sequential_point / isotropic_point (null: the
# sequential experiments only) and measure their responses. Job bodies:
# isostatic.workflow.jobs.contact_swaps; the scripts turn params.swaps (the config section) into
# SwapSettings.

#: Experiments (response stores) of the two swap jobs, in the order of the summary.
SWAP_SEQUENTIAL = (
    "sequential_original", "sequential_flat", "sequential_restored",
    "hyperstatic_original", "hyperstatic_peaked",
)  # fmt: skip
SWAP_ISOTROPIC = ("isotropic_ceiling_original", "isotropic_peaked")
SWAP_FIGURES = {
    "light_cones": "results/figures/contact_swaps/light_cones.png",
    "noise": "results/figures/contact_swaps/noise_function.png",
    "fix_contact_angles": "results/figures/contact_swaps/fix_contact_angles.png",
    "progress": "results/figures/contact_swaps/swap_progress.png",
}
SWAP_SETTINGS = section("contact_swaps", "sequential_point", "isotropic_point")
STUDY_TARGETS["contact_swaps"] = lambda: [
    "results/contact_swaps/summary.json",
    *SWAP_FIGURES.values(),
]


rule contact_swaps_sequential:
    input:
        lambda wildcards: ensemble_store(swap_point("sequential_point")(wildcards)),
    output:
        **{name: directory(swap_store(name)) for name in SWAP_SEQUENTIAL},
        swaps="results/contact_swaps/sequential_swaps.json",
    log:
        "results/logs/contact_swaps/sequential.log",
    benchmark:
        "results/benchmarks/contact_swaps/sequential.tsv"
    # Serial: a two-worker Dask cluster tripled the CPU (46 core s against 13 for both jobs
    # of the default config, identical outputs; benchmarks/README.md).
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        point=lambda wildcards: swap_point("sequential_point")(wildcards).to_dict(),
        swaps=SWAP_SETTINGS,
        settings=swap_response_settings("sequential"),
        seed=CONFIG["seed"],
        max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        code=CODE,
    script:
        "../../scripts/contact_swaps_sequential.py"


rule contact_swaps_isotropic:
    input:
        ensemble=lambda wildcards: ensemble_store(swap_point("isotropic_point")(wildcards)),
        target=lambda wildcards: ensemble_store(swap_point("sequential_point")(wildcards)),
    output:
        **{name: directory(swap_store(name)) for name in SWAP_ISOTROPIC},
        swaps="results/contact_swaps/isotropic_swaps.json",
    log:
        "results/logs/contact_swaps/isotropic.log",
    benchmark:
        "results/benchmarks/contact_swaps/isotropic.tsv"
    # Serial: a two-worker Dask cluster tripled the CPU (46 core s against 13 for both jobs
    # of the default config, identical outputs; benchmarks/README.md).
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        point=lambda wildcards: swap_point("isotropic_point")(wildcards).to_dict(),
        target_point=lambda wildcards: swap_point("sequential_point")(wildcards).to_dict(),
        swaps=SWAP_SETTINGS,
        settings=swap_response_settings("isotropic"),
        seed=CONFIG["seed"],
        max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        code=CODE,
    script:
        "../../scripts/contact_swaps_isotropic.py"


rule contact_swaps_summary:
    input:
        stores=lambda wildcards: [swap_store(name) for name in swap_experiments()],
        swaps=lambda wildcards: ["results/contact_swaps/sequential_swaps.json"]
        + (["results/contact_swaps/isotropic_swaps.json"] if swap_isotropic_on() else []),
    output:
        summary="results/contact_swaps/summary.json",
        light_cones=report(
            SWAP_FIGURES["light_cones"],
            caption="../../report/contact_swaps_light_cones.rst",
            category="Contact angles",
        ),
        noise=report(
            SWAP_FIGURES["noise"],
            caption="../../report/contact_swaps_noise.rst",
            category="Contact angles",
        ),
        fix_contact_angles=report(
            SWAP_FIGURES["fix_contact_angles"],
            caption="../../report/fix_contact_angles.rst",
            category="Contact angles",
        ),
        progress=report(
            SWAP_FIGURES["progress"],
            caption="../../report/contact_swaps.rst",
            category="Contact angles",
        ),
    log:
        "results/logs/contact_swaps/summary.log",
    conda:
        "../../envs/isostatic.yaml"
    params:
        experiments=lambda wildcards: swap_experiments(),
        seed=CONFIG["seed"],
        n_splits=CONFIG["response"]["isotropic_n_splits"],
        code=CODE,
    script:
        "../../scripts/contact_swaps_summary.py"
