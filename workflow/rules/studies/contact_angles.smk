# Study contact_angles: the contact-angle figures (paper Figs. PeakedPofTheta,
# VeryBidisperseAngles, KagomeAngles) of the points named in the contact_angles section: a
# sequential point, optionally an isotropic one, a very bidisperse one (paper alpha 3.5) and
# kagome lattices with their responses. Job body: isostatic.workflow.jobs.contact_swaps.

ANGLE_FIGURES = {
    "peaked": "results/figures/angles/peaked_p_theta.png",
    "bidisperse": "results/figures/angles/very_bidisperse_angles.png",
    "kagome": "results/figures/angles/kagome_angles.png",
    "json": "results/fits/angle_figures.json",
}
STUDY_TARGETS["contact_angles"] = lambda: list(ANGLE_FIGURES.values())


rule angle_figures:
    input:
        ensembles=lambda wildcards: list(angle_inputs()[0].values()),
        kagome=lambda wildcards: [k[3] for k in angle_inputs()[1]],
    output:
        peaked=report(
            ANGLE_FIGURES["peaked"],
            caption="../../report/peaked_p_theta.rst",
            category="Contact angles",
        ),
        bidisperse=report(
            ANGLE_FIGURES["bidisperse"],
            caption="../../report/very_bidisperse_angles.rst",
            category="Contact angles",
        ),
        kagome=report(
            ANGLE_FIGURES["kagome"],
            caption="../../report/kagome_angles.rst",
            category="Contact angles",
        ),
        json=ANGLE_FIGURES["json"],
    log:
        "results/logs/contact_swaps/angle_figures.log",
    conda:
        "../../envs/isostatic.yaml"
    params:
        inputs=lambda wildcards: {**angle_inputs()[0], "kagome": angle_inputs()[1]},
        seed=CONFIG["seed"],
        code=CODE,
    script:
        "../../scripts/contact_swaps_angle_figures.py"
