# Contact swaps (paper Sec. VI, Fig. FixContactAngles; issue 15): reshape P(theta) of a few packs
# and measure their responses; then the contact-angle figures (Figs. PeakedPofTheta,
# VeryBidisperseAngles, KagomeAngles). Config: contact_swaps (schema defaults: 6 packs x 20
# forcings of the sequential bidisperse 1.4 point and of the largest isotropic point).
# Job bodies: isostatic.workflow.jobs.contact_swaps.

from isostatic.workflow.jobs.contact_swaps import (
    ISOTROPIC_EXPERIMENTS,
    SEQUENTIAL_EXPERIMENTS,
    SwapSettings,
    choose_points,
    store_path as swap_store,
    swap_response_settings,
)

SWAPS = CONFIG["contact_swaps"]
SWAP_SEQ, SWAP_ISO = choose_points(CONFIG)
SWAP_ON = bool(SWAPS["enabled"]) and SWAP_SEQ is not None
SWAP_ISO_ON = SWAP_ON and SWAP_ISO is not None
SWAP_EXPERIMENTS = list(SEQUENTIAL_EXPERIMENTS) + (list(ISOTROPIC_EXPERIMENTS) if SWAP_ISO_ON else [])
SWAP_JSONS = ["results/contact_swaps/sequential_swaps.json"] + (
    ["results/contact_swaps/isotropic_swaps.json"] if SWAP_ISO_ON else []
)
SWAP_FIGURES = {
    "light_cones": "results/figures/contact_swaps/light_cones.png",
    "noise": "results/figures/contact_swaps/noise_function.png",
    "fix_contact_angles": "results/figures/contact_swaps/fix_contact_angles.png",
    "progress": "results/figures/contact_swaps/swap_progress.png",
}

# Contact-angle figures: the sequential point of the swaps, the largest isotropic point, the
# bidisperse point of largest alpha (paper: 3.5) and the kagome lattices with their responses.
_BIDISPERSE = sorted(
    (p for p in POINTS.values()
     if p.family == "sequential" and p.parameters["dispersity"] == "bidisperse"),
    key=lambda p: p.parameters["alpha"],
)
ANGLE_INPUTS = {}
if SWAP_SEQ is not None:
    ANGLE_INPUTS["sequential"] = ensemble_store(SWAP_SEQ)
if SWAP_ISO is not None:
    ANGLE_INPUTS["isotropic"] = ensemble_store(SWAP_ISO)
if _BIDISPERSE:
    ANGLE_INPUTS["bidisperse_large"] = ensemble_store(_BIDISPERSE[-1])
KAGOME = []
for _kind in ("kagome_horizontal", "kagome_vertical"):
    _pts = [p for p in RESPONSE_POINTS if p.family == "lattice" and p.parameters["kind"] == _kind]
    if _pts:
        KAGOME.append((_pts[0].id, _kind, ensemble_store(_pts[0]), response_store(_pts[0])))
ANGLE_FIGURES = {
    "peaked": "results/figures/angles/peaked_p_theta.png",
    "bidisperse": "results/figures/angles/very_bidisperse_angles.png",
    "kagome": "results/figures/angles/kagome_angles.png",
    "json": "results/fits/angle_figures.json",
}

if SWAP_ON:
    ALL_TARGETS.append("results/contact_swaps/summary.json")
    ALL_TARGETS.extend(SWAP_FIGURES.values())
if "sequential" in ANGLE_INPUTS:
    ALL_TARGETS.extend(ANGLE_FIGURES.values())


if SWAP_ON:

    rule contact_swaps_sequential:
        input:
            ensemble_store(SWAP_SEQ),
        output:
            sequential_original=directory(swap_store("sequential_original")),
            sequential_flat=directory(swap_store("sequential_flat")),
            sequential_restored=directory(swap_store("sequential_restored")),
            hyperstatic_original=directory(swap_store("hyperstatic_original")),
            hyperstatic_peaked=directory(swap_store("hyperstatic_peaked")),
            swaps="results/contact_swaps/sequential_swaps.json",
        log:
            "results/logs/contact_swaps/sequential.log",
        benchmark:
            "results/benchmarks/contact_swaps/sequential.tsv"
        threads: 2
        conda:
            "../envs/isostatic.yaml"
        params:
            point=SWAP_SEQ.to_dict(),
            swaps=dataclasses.asdict(SwapSettings.from_config(CONFIG)),
            settings=dataclasses.asdict(swap_response_settings(CONFIG, "sequential")),
            seed=CONFIG["seed"],
            max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        script:
            "../scripts/contact_swaps_sequential.py"


if SWAP_ISO_ON:

    rule contact_swaps_isotropic:
        input:
            ensemble=ensemble_store(SWAP_ISO),
            target=ensemble_store(SWAP_SEQ),
        output:
            isotropic_ceiling_original=directory(swap_store("isotropic_ceiling_original")),
            isotropic_peaked=directory(swap_store("isotropic_peaked")),
            swaps="results/contact_swaps/isotropic_swaps.json",
        log:
            "results/logs/contact_swaps/isotropic.log",
        benchmark:
            "results/benchmarks/contact_swaps/isotropic.tsv"
        threads: 2
        conda:
            "../envs/isostatic.yaml"
        params:
            point=SWAP_ISO.to_dict(),
            target_point=SWAP_SEQ.to_dict(),
            swaps=dataclasses.asdict(SwapSettings.from_config(CONFIG)),
            settings=dataclasses.asdict(swap_response_settings(CONFIG, "isotropic")),
            seed=CONFIG["seed"],
            max_failure_rate=CONFIG["ensemble"]["max_failure_rate"],
        script:
            "../scripts/contact_swaps_isotropic.py"


if SWAP_ON:

    rule contact_swaps_summary:
        input:
            stores=[swap_store(name) for name in SWAP_EXPERIMENTS],
            swaps=SWAP_JSONS,
        output:
            summary="results/contact_swaps/summary.json",
            light_cones=report(
                SWAP_FIGURES["light_cones"],
                caption="../report/contact_swaps_light_cones.rst",
                category="Contact angles",
            ),
            noise=report(
                SWAP_FIGURES["noise"],
                caption="../report/contact_swaps_noise.rst",
                category="Contact angles",
            ),
            fix_contact_angles=report(
                SWAP_FIGURES["fix_contact_angles"],
                caption="../report/fix_contact_angles.rst",
                category="Contact angles",
            ),
            progress=report(
                SWAP_FIGURES["progress"],
                caption="../report/contact_swaps.rst",
                category="Contact angles",
            ),
        log:
            "results/logs/contact_swaps/summary.log",
        conda:
            "../envs/isostatic.yaml"
        params:
            experiments=SWAP_EXPERIMENTS,
            seed=CONFIG["seed"],
            n_splits=CONFIG["response"]["isotropic_n_splits"],
        script:
            "../scripts/contact_swaps_summary.py"


if "sequential" in ANGLE_INPUTS:

    rule angle_figures:
        input:
            ensembles=list(ANGLE_INPUTS.values()),
            kagome=[k[3] for k in KAGOME],
        output:
            peaked=report(
                ANGLE_FIGURES["peaked"],
                caption="../report/peaked_p_theta.rst",
                category="Contact angles",
            ),
            bidisperse=report(
                ANGLE_FIGURES["bidisperse"],
                caption="../report/very_bidisperse_angles.rst",
                category="Contact angles",
            ),
            kagome=report(
                ANGLE_FIGURES["kagome"],
                caption="../report/kagome_angles.rst",
                category="Contact angles",
            ),
            json=ANGLE_FIGURES["json"],
        log:
            "results/logs/contact_swaps/angle_figures.log",
        conda:
            "../envs/isostatic.yaml"
        params:
            inputs={**ANGLE_INPUTS, "kagome": [list(k) for k in KAGOME]},
            seed=CONFIG["seed"],
        script:
            "../scripts/contact_swaps_angle_figures.py"
