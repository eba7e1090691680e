# Effective moduli of the isotropic packs (paper Sec. V.A, Fig. ModulusDecay): one cheap job per
# isotropic sweep point (milliseconds a pack), then the power-law fit over the sizes.
# Config: moduli.bootstrap (resamples) and moduli.margin (schema defaults 1000 and 0.1).

MODULI = CONFIG["moduli"]
#: Per-pack moduli of each isotropic sweep point.
MODULI_JSONS = expand("results/moduli/{point}.json", point=[p.id for p in ISOTROPIC_POINTS])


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
        point=isotropic_record,
        margin=MODULI["margin"],
        code=CODE,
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
        bootstrap=MODULI["bootstrap"],
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../scripts/moduli.py"
