"""Config values the schema accepts but a job would reject, or that would give empty or
memory-exhausting profiles, stop the workflow before any job (issue 13), naming the key."""

import copy

import pytest

from isostatic.errors import ConfigError
from isostatic.workflow.config import default_config, validate_config
from isostatic.workflow.cost import WARN_CORE_HOURS, estimate_cost


def _with(section, key, value):
    config = copy.deepcopy(default_config())
    config[section][key] = value
    return config


def _sweep(family, **entry):
    config = copy.deepcopy(default_config())
    config["sweep"][family].update(entry)
    return config


@pytest.mark.parametrize(
    "config,key",
    [
        (_with("response", "strip_height", 1e-6), "response.strip_height"),
        (_with("response", "strip_height", 50.0), "response.strip_height"),
        (_with("response", "bin_width", 1e-4), "response.bin_width"),
        (_with("response", "bin_width", 9.0), "response.bin_width"),
        (_sweep("isotropic", n_beads=[8]), "sweep.isotropic.n_beads[0]"),
        (_sweep("lattice", beta=[0.2, 3.0]), "sweep.lattice.beta[1]"),
        (_sweep("sequential", bidisperse_alpha=[1.4], width=2.0), "sweep.sequential.width"),
        # the structural annealing energy has no null vectors to aim at, no bands to search
        (_with("annealing", "aim", 0.5), "annealing.aim"),
        (_with("annealing", "local_detours", True), "annealing.local_detours"),
    ],
)
def test_bad_values_are_refused_before_any_job(config, key):
    with pytest.raises(ConfigError, match=key.replace("[", r"\[").replace("]", r"\]")):
        validate_config(config)


def test_the_shipped_configs_pass():
    validate_config(default_config())


def test_cost_estimate_lists_the_sweep_and_warns_when_large():
    config = validate_config(default_config())
    cost = estimate_cost(config)
    assert len(cost.points) == len({p for p, _, _ in cost.points}) > 0
    assert cost.core_hours < WARN_CORE_HOURS and "WARNING" not in cost.summary()
    big = copy.deepcopy(default_config())
    big["ensemble"] = {"packs": {"sequential": 10, "lattice": 10, "isotropic": 2000}}
    big["sweep"]["isotropic"]["n_beads"] = [4096]
    big_cost = estimate_cost(validate_config(big))
    # 2000 jammed packs of 4,096 beads at ~6 s (N/1024)^1.95 each: ~50 core-hours.
    assert 30 < big_cost.core_hours < 100 and "WARNING" in big_cost.summary()


def test_cost_accounts_for_alpha_bootstrap_splits_and_forcings():
    """Issue 28.10: every parameter that scales the work raises the estimate."""
    base = validate_config(default_config())
    cost = estimate_cost(base).core_seconds
    for section, key, value in (
        ("moduli", "bootstrap", 100000),
        ("response", "isotropic_n_splits", 10000),
    ):
        config = copy.deepcopy(base)
        config[section][key] = value
        assert estimate_cost(validate_config(config)).core_seconds > cost + 60, key
    wide = copy.deepcopy(base)
    wide["sweep"]["sequential"]["bidisperse_alpha"] = [1.4, 2.0, 2.5, 3.0, 10.0]
    more = copy.deepcopy(base)
    more["ensemble"]["forcings_per_pack"]["isotropic"] = 2000
    for config in (wide, more):
        assert estimate_cost(validate_config(config)).core_seconds > cost


def test_summary_never_rounds_to_zero_and_uses_the_cores():
    config = validate_config(
        {
            "seed": 1,
            "sweep": {"isotropic": {"n_beads": [64]}},
            "ensemble": {"packs": {"isotropic": 2}},
        }
    )
    text = estimate_cost(config).summary(cores=1)
    assert "0.00" not in text and "on 1 core)" in text
    assert " s of core time" in text  # seconds: a tiny run is not "0.00 core-hours"


def test_expensive_runs_are_refused_unless_allowed():
    from isostatic.workflow.cost import REFUSE_CORE_HOURS, check_cost

    big = copy.deepcopy(default_config())
    big["ensemble"]["packs"]["isotropic"] = 20000
    big["sweep"]["isotropic"]["n_beads"] = [4096]
    config = validate_config(big)
    assert estimate_cost(config).core_hours > REFUSE_CORE_HOURS
    with pytest.raises(
        ConfigError, match=r"core-hours, above the limit of 48 .*allow_expensive: true"
    ):
        check_cost(config)
    config["allow_expensive"] = True
    assert check_cost(config).core_hours > REFUSE_CORE_HOURS
    assert check_cost(validate_config(default_config())).core_hours < WARN_CORE_HOURS
