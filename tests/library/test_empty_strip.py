"""Issue 13 item 2: empty data never gives a believable light-cone angle."""

import numpy as np
import pytest

from isostatic import light_cone_angle
from isostatic.forcing import ResponseSettings, forcing_candidates
from isostatic.observables.realisations import common_x_range, pack_responses
from isostatic.packs import sequential


def test_all_zero_profiles_are_refused():
    x = np.arange(-10.0, 10.01, 0.5)
    # Before: phi = atan(first bin centre / depth) = 63.4 deg flagged only "single_peak".
    with pytest.raises(ValueError, match="no contact in the strip"):
        light_cone_angle(np.zeros((20, x.size)), x, depth=5.0)


def test_a_realisation_with_nothing_in_the_strip_fails_with_that_reason():
    net = sequential(200, 14.2, 1.4, seed=3)
    thin = ResponseSettings(depth=5.0, strip_height=1e-6, forcings=4)
    beads = forcing_candidates(net, thin)[:4]
    res = pack_responses(net, beads, thin, common_x_range([net], 0.5))
    assert set(res.status) == {"empty_strip"}
    assert "no contact in the strip" in res.reason[0]
    normal = pack_responses(net, beads, ResponseSettings(depth=5.0, forcings=4),
                            common_x_range([net], 0.5))  # fmt: skip
    assert set(normal.status) == {"ok"} and np.all(np.any(normal.profiles != 0, axis=1))
