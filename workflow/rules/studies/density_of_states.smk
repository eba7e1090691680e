# Study density_of_states: the density of states before and after the hard ceiling, and of the
# hyperstatic comparison packs (paper Figs. HardTopDoS and CompareDensityOfStates). One job:
# dense SVDs of M for the first spectrum.packs packs of the point named in spectrum.point.

DOS_OUTPUTS = {
    "data": "results/spectrum/density_of_states.json",
    "figure": "results/figures/density_of_states.png",
}
STUDY_TARGETS["density_of_states"] = lambda: list(DOS_OUTPUTS.values())


rule density_of_states:
    input:
        lambda wildcards: ensemble_store(named_point("spectrum", "point")),
    output:
        data=DOS_OUTPUTS["data"],
        figure=report(
            DOS_OUTPUTS["figure"],
            caption="../../report/density_of_states.rst",
            category="Isotropic packs",
            labels={"figure": "density of states"},
        ),
    log:
        "results/logs/spectrum/density_of_states.log",
    benchmark:
        "results/benchmarks/spectrum/density_of_states.tsv"
    # Serial over packs, one BLAS thread (the Snakefile sets it): another job runs beside it.
    threads: 1
    conda:
        "../../envs/isostatic.yaml"
    params:
        point=lambda wildcards: named_point("spectrum", "point").to_dict(),
        n_packs=CONFIG["spectrum"]["packs"],
        code=CODE,
    script:
        "../../scripts/density_of_states.py"
