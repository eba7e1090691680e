"""The null-space study (isostatic.experiments.null_space) groups packs by nominal size and keeps
the isostatic ones only."""

from __future__ import annotations

import json

from isostatic.experiments.null_space import group_isostatic_packs, null_space_study
from isostatic.observables.null_space import null_space_statistics


def with_info(net, **info):
    return net.replace(info={**net.info, **info})


def test_grouping_skips_non_isostatic_packs_and_caps_each_size(small_jammed_pack):
    net = small_jammed_pack
    nets = [
        with_info(net, n_beads=64),
        with_info(net, n_beads=64, status="gave_up"),
        with_info(net, n_beads=64),
        with_info(net, n_beads=128),
        with_info(net, n_beads=64),
    ]
    packs, skipped = group_isostatic_packs(nets, max_packs=2)
    assert sorted(packs) == [64, 128] and [len(packs[64]), len(packs[128])] == [2, 1]
    assert packs[64][1] is nets[2]  # the first isostatic packs, in the order given
    assert skipped == {"64": 1}
    everything, _ = group_isostatic_packs(nets)
    assert len(everything[64]) == 3


def test_study_is_the_statistics_of_the_grouped_packs(small_jammed_pack):
    nets = [with_info(small_jammed_pack, n_beads=64), with_info(small_jammed_pack, status="x")]
    study = null_space_study(nets, spacing=2.0, heights_per_pack=2)
    direct = null_space_statistics({64: nets[:1]}, spacing=2.0, heights_per_pack=2)
    assert study.n_packs == {64: 1} and study.skipped == {"64": 1}
    # Compared as JSON text (NaN != NaN in a dict comparison).
    assert json.dumps(study.statistics.to_dict(), sort_keys=True) == json.dumps(
        direct.to_dict(), sort_keys=True
    )
    # Straight floors through an isostatic pack do have null vectors (paper Appendix B).
    assert study.statistics.n_packs == {64: 1} and study.statistics.failures == ()
    assert study.statistics.profile.n_vectors > 0
