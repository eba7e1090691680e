"""Script of the Snakemake rule angle_figures (isostatic.workflow.jobs.angle_figures)."""

from isostatic.workflow.jobs.angle_figures import angle_figures_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    inputs = dict(sm.params.inputs)
    inputs["kagome"] = [tuple(k) for k in inputs.get("kagome", [])]
    outputs = {k: sm.output[k] for k in ("peaked", "bidisperse", "kagome", "json")}
    with logged_job(sm.log[0], "angle_figures"):
        angle_figures_job(inputs, outputs, seed=int(sm.params.seed), log_path=sm.log[0])


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
