# Effective moduli of the isotropic packs (paper Sec. V.A, Fig. ModulusDecay): one cheap job per
# isotropic sweep point (milliseconds a pack), then the power-law fit over the sizes.
# Config: CONFIG["moduli"] with "bootstrap" (resamples, default 1000) and "margin" (default 0.1).

MODULI = CONFIG.get("moduli", {})
MODULI_POINTS = [p for p in POINTS.values() if p.family == "isotropic"]
#: Per-pack moduli of each isotropic sweep point.
MODULI_JSONS = [f"results/moduli/{p.id}.json" for p in MODULI_POINTS]


ALL_TARGETS.extend(MODULI_JSONS)
if MODULI_POINTS:
    ALL_TARGETS.extend(
        ["results/fits/moduli_power_law.json", "results/figures/moduli_power_law.png"]
    )


rule moduli:
    input:
        "results/ensembles/isotropic/{point}.zarr",
    output:
        "results/moduli/isotropic/{point}.json",
    log:
        "results/logs/moduli/isotropic/{point}.log",
    benchmark:
        "results/benchmarks/moduli/isotropic/{point}.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        point_id=lambda wildcards: f"isotropic/{wildcards.point}",
        parameters=lambda wildcards: dict(POINTS[f"isotropic/{wildcards.point}"].parameters),
        margin=MODULI.get("margin", 0.1),
    script:
        "../scripts/moduli.py"


rule moduli_fit:
    input:
        MODULI_JSONS,
    output:
        fit="results/fits/moduli_power_law.json",
        figure=report(
            "results/figures/moduli_power_law.png",
            caption="../report/moduli.rst",
            category="Isotropic packs",
            labels={"figure": "moduli power law"},
        ),
    log:
        "results/logs/analyse/moduli_fit.log",
    benchmark:
        "results/benchmarks/analyse/moduli_fit.tsv"
    threads: 1
    conda:
        "../envs/isostatic.yaml"
    params:
        bootstrap=MODULI.get("bootstrap", 1000),
        seed=CONFIG["seed"],
    script:
        "../scripts/moduli.py"
