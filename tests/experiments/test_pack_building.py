"""The pack-building study (isostatic.experiments.pack_building), in memory: settings, task list,
seeding, the per-setting summary and the builder's own defaults."""

from __future__ import annotations

import dataclasses
import inspect
import math

import pytest

from isostatic.experiments.pack_building import (
    PackBuildRecord,
    build_one,
    build_settings,
    default_dphi_min_of_jammed,
    pack_building_defaults,
    pack_building_study,
    pack_building_tasks,
    summarise_pack_building,
)
from isostatic.packs.jammed import default_tolerances, jammed


def record(pack, scan, status="isostatic", phi=0.84, time=1.0, ft=1e-13, dm=1e-12, n=64):
    return PackBuildRecord(n, pack, scan, ft, dm, status, "" if status == "isostatic" else "x",
                           time, time / 2, 3, 100, phi, 1e-3, 0, 1)  # fmt: skip


def test_the_defaults_are_jammeds_own():
    assert default_dphi_min_of_jammed() == inspect.signature(jammed).parameters["dphi_min"].default
    assert default_dphi_min_of_jammed() == 1e-12
    defaults = pack_building_defaults((64, 4096), 1.4)
    assert defaults["dphi_min"] == 1e-12
    assert defaults["force_tol_by_size"] == {
        "64": default_tolerances(64, 1.4)["force_tol"],
        "4096": pytest.approx(1e-13 * 1024 / 4096),
    }
    # The reference row is listed once, a dphi_min scan value equal to the default is dropped.
    settings = build_settings(force_tols=(1e-8,), dphi_mins=(1e-6, 1e-12))
    assert settings == [("reference", None, 1e-12), ("force_tol", 1e-8, 1e-12),
                        ("dphi_min", None, 1e-6)]  # fmt: skip


def test_tasks_cover_every_size_setting_and_pack_in_order():
    settings = build_settings(force_tols=(1e-8,), dphi_mins=(1e-6,))
    tasks = pack_building_tasks(5, (32, 64), 2, 1.4, settings)
    assert len(tasks) == 2 * 3 * 2
    assert tasks[0] == (5, 32, 0, "reference", 1e-13, 1e-12, 1.4)
    assert tasks[1][2] == 1 and tasks[-1] == (5, 64, 1, "dphi_min", 1e-13, 1e-6, 1.4)
    with pytest.raises(ValueError, match="n_packs"):
        pack_building_tasks(5, (32,), 0, 1.4)
    with pytest.raises(ValueError, match="n_packs"):
        pack_building_tasks(5, (32,), True, 1.4)


def test_the_same_seed_gives_the_same_pack_for_every_setting():
    a = build_one(3, 32, 0, "reference", 1e-13, 1e-12, 1.4)
    b = build_one(3, 32, 0, "force_tol", 1e-13, 1e-12, 1.4)  # same setting, other label
    assert a.status == "isostatic" and a.reason == "" and a.excess == 0
    assert 0.75 < a.phi < 0.9 and a.build_time > 0 and a.minimisations >= 1
    assert (a.phi, a.pressure, a.rattlers) == (b.phi, b.pressure, b.rattlers)
    other = build_one(3, 32, 1, "reference", 1e-13, 1e-12, 1.4)
    assert other.phi != a.phi
    with pytest.raises(ValueError):  # a bad setting is the caller's error, not an outcome
        build_one(3, 32, 0, "dphi_min", 1e-13, 1.0, 1.4)
    (c,) = pack_building_study(3, sizes=(32,), n_packs=1, settings=[("reference", None, 1e-12)])
    assert dataclasses.replace(c, build_time=0.0, cpu_time=0.0) == dataclasses.replace(
        a, build_time=0.0, cpu_time=0.0
    )


def test_summary_pairs_packs_with_the_reference_setting():
    records = [
        record(0, "reference", phi=0.840), record(1, "reference", phi=0.842),
        record(0, "force_tol", phi=0.841, ft=1e-8, time=0.5),
        record(1, "force_tol", status="gave_up", phi=math.nan, ft=1e-8, time=0.7),
        record(0, "dphi_min", status="error", phi=math.nan, dm=1e-4),
    ]  # fmt: skip
    ref, scan, coarse = summarise_pack_building(records)
    assert (ref.scan, ref.n_packs, ref.n_isostatic, ref.success_fraction) == ("reference", 2, 2, 1)
    assert ref.phi_mean == pytest.approx(0.841) and ref.phi_paired_deviation == 0.0
    assert ref.phi_std == pytest.approx(math.sqrt(2e-6))
    assert scan.success_fraction == 0.5 and scan.statuses == {"isostatic": 1, "gave_up": 1}
    assert scan.phi_paired_deviation == pytest.approx(0.001)  # pack 0 only: isostatic in both
    assert scan.build_time_median == pytest.approx(0.6) and math.isnan(scan.phi_std)
    assert coarse.n_isostatic == 0 and math.isnan(coarse.phi_mean)
    assert math.isnan(coarse.phi_paired_deviation) and coarse.statuses == {"error": 1}
