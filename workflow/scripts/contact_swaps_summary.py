"""Script of the Snakemake rule contact_swaps_summary (isostatic.workflow.jobs.contact_swaps)."""

from isostatic.workflow.jobs.contact_swaps import summary_job
from isostatic.workflow.logs import logged_job


def main(sm) -> None:
    stores = dict(zip(sm.params.experiments, sm.input.stores, strict=True))
    figures = {k: sm.output[k] for k in ("light_cones", "noise", "fix_contact_angles", "progress")}
    with logged_job(sm.log[0], "contact_swaps_summary"):
        summary_job(stores, list(sm.input.swaps), sm.output.summary, figures,
                    seed=int(sm.params.seed), n_splits=int(sm.params.n_splits),
                    log_path=sm.log[0])  # fmt: skip


if __name__ == "__main__":
    main(snakemake)  # noqa: F821 - injected by Snakemake's script directive
