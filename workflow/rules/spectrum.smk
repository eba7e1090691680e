# Density of states before and after the hard ceiling, and of the hyperstatic comparison packs
# (paper Figs. HardTopDoS and CompareDensityOfStates). One job: dense SVDs of M for the first
# spectrum.packs packs of the largest isotropic point whose 2N fits the dense limit.

from isostatic.workflow.jobs.spectrum import dos_point

DOS_POINT = dos_point(list(POINTS.values()))

if DOS_POINT is not None:
    ALL_TARGETS.extend(
        ["results/spectrum/density_of_states.json", "results/figures/density_of_states.png"]
    )

    rule density_of_states:
        input:
            ensemble_store(DOS_POINT),
        output:
            data="results/spectrum/density_of_states.json",
            figure=report(
                "results/figures/density_of_states.png",
                caption="../report/density_of_states.rst",
                category="Isotropic packs",
                labels={"figure": "density of states", "point": DOS_POINT.name},
            ),
        log:
            "results/logs/spectrum/density_of_states.log",
        benchmark:
            "results/benchmarks/spectrum/density_of_states.tsv"
        # Serial over packs; the dense SVDs use the BLAS threads.
        threads: 2
        conda:
            "../envs/isostatic.yaml"
        params:
            point=DOS_POINT.to_dict(),
            n_packs=CONFIG["spectrum"]["packs"],
        script:
            "../scripts/density_of_states.py"
