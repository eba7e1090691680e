# The reproduction page: every figure and table of the paper, the output that reproduces it, the
# paper's value, this run's value and a status (isostatic.workflow.jobs.reproduction). A core
# rule: it runs after every other target of `all` (its inputs) and reads result files only.

REPRODUCTION_OUTPUTS = ("results/reproduction.md", "results/reproduction.json")


rule reproduction:
    input:
        # Every target of `all` but the page itself: the page is written after all of them.
        lambda wildcards: [t for t in get_final_output() if t not in REPRODUCTION_OUTPUTS],
    output:
        md=report(
            REPRODUCTION_OUTPUTS[0],
            caption="../report/reproduction.rst",
            category="Reproduction",
        ),
        json=REPRODUCTION_OUTPUTS[1],
    log:
        "results/logs/analyse/reproduction.log",
    conda:
        "../envs/isostatic.yaml"
    params:
        studies=list(STUDIES),
        header=f"Run with seed {CONFIG['seed']}; studies: {', '.join(STUDIES) or 'none'}.",
        code=CODE,
    script:
        "../scripts/reproduction.py"
