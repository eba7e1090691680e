"""The reproduction page: status logic on synthetic values, one row per paper figure and table
(out-of-scope ones with a reason), and the job on a synthetic results folder."""

from __future__ import annotations

import csv
import json
import math
import os
import re
from pathlib import Path

import pytest

from isostatic.experiments import reproduction as rp
from isostatic.experiments.angle_table import PAPER_VALUES
from isostatic.workflow.jobs.reproduction import present_outputs, reproduction_job

#: The paper's figures, in order of their first \begin{figure}, and its one table.
PAPER_FIGURES = (
    "CompareStressCartoon", "CompareDensityOfStates", "AveragingResponses", "SampleComputation",
    "PullAtAngle", "AddFloor", "HyperstaticNullVectors", "NumberNullVectors", "ClusterPull",
    "NoiseFunction", "ModifyFloor", "HardTopDoS", "HardTopResponse", "HardTopContours",
    "NullStress", "ModulusDecay", "PeakedPofTheta", "VeryBidisperseAngles", "IsostaticLattices",
    "KagomeAngles", "FixContactAngles",
)  # fmt: skip


#: Words of the LaTeX captions that the plain captions write otherwise ("Sec.", "<theta>").
LATEX_WORDS = {"Section", "Figure", "Equation", "langle", "rangle", "varphi"}


def pv(value=1.0, error=0.1):
    return rp.PaperValue("q", value, error, "deg", "paper")


def meas(value, error=0.1, reason=""):
    return rp.Measurement(value, error, "deg", "results/x.csv", reason)


# ------------------------------------------------------------------------------ compare
def test_within_error_at_the_limit_and_differs_beyond():
    scale = math.hypot(0.1, 0.1)
    inside = rp.compare("a", pv(), meas(1.0 + 1.9 * scale))
    outside = rp.compare("a", pv(), meas(1.0 + 3.0 * scale))
    assert inside.status == "within error" and inside.notes == ""
    assert outside.status == "differs (3.0 sigma)"
    assert outside.sigma == pytest.approx(3.0)
    assert outside.notes == "differs: see the row's notes in results/x.csv"


def test_errors_add_in_quadrature_and_nan_errors_are_left_out():
    # Paper without an error: the run's error alone.
    c = rp.compare("a", pv(error=math.nan), meas(1.3, 0.1))
    assert c.sigma == pytest.approx(3.0) and c.status.startswith("differs")
    c = rp.compare("a", pv(error=0.3), meas(1.3, 0.4))
    assert c.sigma == pytest.approx(0.6) and c.status == "within error"


def test_no_error_at_all():
    assert rp.compare("a", pv(error=math.nan), meas(1.0, math.nan)).status == "within error"
    c = rp.compare("a", pv(error=math.nan), meas(1.1, math.nan))
    assert c.status == "differs (no error)" and math.isinf(c.sigma)


def test_measured_reason_replaces_the_generic_note():
    c = rp.compare("a", pv(), meas(5.0, reason="phi fit status: no peak"))
    assert c.notes == "phi fit status: no peak"


def test_not_measured():
    assert rp.compare("a", pv(), None).status == "not measured"
    assert rp.compare("a", pv(), meas(math.nan)).status == "not measured"


# ------------------------------------------------------------------------------ item status
ITEM = rp.PaperItem("Fig.", 9, "Fig:X", "x", ("results/a.png",), "some_study")
CORE = rp.PaperItem("Fig.", 9, "Fig:X", "x", ("results/a.png",))


def test_item_status_cases():
    within = rp.compare("w", pv(), meas(1.0))
    far = rp.compare("f", pv(), meas(2.0))
    farther = rp.compare("g", pv(), meas(3.0))
    out = rp.PaperItem("Fig.", 1, "Fig:Y", "y", out_of_scope="a cartoon")
    assert rp.item_status(out, studies=[], outputs_present=[]).status == "out of scope (a cartoon)"
    off = rp.item_status(ITEM, studies=[], outputs_present=[])
    assert off.status == "not in this run (study off)" and "some_study" in off.notes
    assert rp.item_status(CORE, studies=[], outputs_present=[]).status.endswith("missing)")
    assert rp.item_status(CORE, studies=[], outputs_present=["results/a.png"]).status == (
        "figure only"
    )
    ok = rp.item_status(CORE, studies=[], outputs_present=["a"], comparisons=[within])
    assert ok.status == "within error"
    bad = rp.item_status(CORE, studies=[], outputs_present=["a"],
                         comparisons=[within, far, farther])  # fmt: skip
    assert bad.status == "differs (14.1 sigma)"
    assert "f:" in bad.notes and "g:" in bad.notes and "w:" not in bad.notes


def test_core_values_count_when_the_figure_study_is_off():
    r = rp.item_status(ITEM, studies=[], outputs_present=[], comparisons=[rp.compare(
        "w", pv(), meas(1.0))])  # fmt: skip
    assert r.status == "within error" and "some_study" in r.notes


# ------------------------------------------------------------------------------ catalogue
def test_catalogue_is_the_papers_figures_then_its_table_in_order():
    figs = [i for i in rp.PAPER_ITEMS if i.kind == "Fig."]
    tables = [i for i in rp.PAPER_ITEMS if i.kind == "Table"]
    assert [i.label for i in figs] == [f"Fig:{name}" for name in PAPER_FIGURES]
    assert [i.number for i in figs] == list(range(1, len(PAPER_FIGURES) + 1))
    assert [(i.number, i.label) for i in tables] == [(1, "Table:AnglesVsPeakPositions")]
    for item in rp.PAPER_ITEMS:
        assert bool(item.outputs) != bool(item.out_of_scope), item.label
    assert set(rp.CAPTIONS) == {i.label for i in rp.PAPER_ITEMS}


@pytest.mark.skipif("ISOSTATIC_PAPER_TEX" not in os.environ, reason="paper .tex not given")
def test_catalogue_against_the_tex():
    tex = Path(os.environ["ISOSTATIC_PAPER_TEX"]).read_text()
    labels = re.findall(r"\\begin\{(figure|table)\}.*?\\label\{([^}]+)\}", tex, flags=re.S)
    for kind, prefix in (("figure", "Fig."), ("table", "Table")):
        in_tex = [label for k, label in labels if k == kind]
        ours = sorted((i for i in rp.PAPER_ITEMS if i.kind == prefix), key=lambda i: i.number)
        assert in_tex == [i.label for i in ours]
    # Each caption's first sentence, LaTeX made plain: its words are the page's.
    for label, sentence in rp.CAPTIONS.items():
        caption = tex.split(f"\\caption{{\\label{{{label}}}", 1)[1]
        words = re.findall(r"[A-Za-z]{4,}", sentence)
        tex_words = [w for w in re.findall(r"[A-Za-z]{4,}", caption[: 2 * len(sentence)])
                     if w not in LATEX_WORDS]  # fmt: skip
        assert words == tex_words[: len(words)], label


def test_page_has_a_row_per_item_and_out_of_scope_rows_say_why():
    results = [rp.item_status(i, studies=[], outputs_present=[]) for i in rp.PAPER_ITEMS]
    page = rp.reproduction_markdown(results)
    rows = [line for line in page.splitlines() if line.startswith("| Fig.")
            or line.startswith("| Table")]  # fmt: skip
    assert len(rows) == len(rp.PAPER_ITEMS)
    for item, row in zip(rp.PAPER_ITEMS, rows, strict=True):
        assert row.startswith(f"| {item.name}: {rp.CAPTIONS[item.label]} |")
        if item.out_of_scope:
            assert f"out of scope ({item.out_of_scope})" in row


# ------------------------------------------------------------------------------ builders
def table_row(**kw):
    row = {"point": "sequential/bidisperse_alpha1.4_N80", "family": "sequential",
           "type": "bidisperse", "value": "1.4", "theta_mean_deg": "43.0",
           "theta_err_deg": "0.5", "phi_deg": "41.0", "phi_err_deg": "2.0", "phi_status": "ok",
           "mean_dominated": "False"}  # fmt: skip
    return {**row, **kw}


def test_table_comparisons_use_the_libraries_paper_values():
    comps = rp.table_comparisons([table_row(), table_row(value="1.7")], PAPER_VALUES)
    assert [c.label.split(": ")[1] for c in comps] == ["<theta>", "phi"]
    theta, phi = comps
    assert (theta.paper.value, theta.paper.error) == PAPER_VALUES[
        ("sequential", "bidisperse", 1.4)][:2]  # fmt: skip
    assert theta.measured.value == 43.0 and theta.status == "within error"
    assert phi.paper.value == PAPER_VALUES[("sequential", "bidisperse", 1.4)][2]


def test_table_reason_from_the_row():
    row = table_row(phi_deg="80", phi_status="no peak", mean_dominated="True")
    phi = rp.table_comparisons([row], PAPER_VALUES)[1]
    assert phi.status.startswith("differs")
    assert "no peak" in phi.notes and "dominated" in phi.notes


def test_reasons_quote_the_headline_and_the_readings_of_theta():
    # paper: bidisperse 1.4 has <theta> 43.4 +- 0.6; the run's 40.3 differs by ~4 sigma, and
    # the relation table's readings on the same packs say which reading lies nearest.
    row = table_row(theta_mean_deg="40.3", theta_err_deg="0.3", phi_deg="80",
                    phi_headline_deg="42.5", phi_headline_err_deg="2.4",
                    phi_headline_estimator="depth_fit", phi_headline_resolved="True",
                    tail_alpha="1.7")  # fmt: skip
    readings = {row["point"]: {
        "theta_large_downward_deg": 40.3, "theta_large_downward_error_deg": 0.3,
        "theta_force_carrying_deg": 43.0, "theta_force_carrying_error_deg": 0.4}}  # fmt: skip
    theta, phi = rp.table_comparisons([row], PAPER_VALUES, readings)
    assert theta.status.startswith("differs")
    assert "large_downward 40.3 +- 0.3" in theta.notes and "nearest: force_carrying" in theta.notes
    assert "headline rule reads 42.5 +- 2.4 deg (depth_fit)" in phi.notes
    assert "tail exponent 1.7 < 2" in phi.notes
    # Without the relation study the reason says what is not known.
    theta_alone = rp.table_comparisons([row], PAPER_VALUES)[0]
    assert "not stated" in theta_alone.notes


def test_kagome_comparisons():
    rows = [table_row(family="lattice", type="kagome_vertical", value="0.2", theta_mean_deg="59",
                      theta_err_deg="1", phi_deg="50", phi_err_deg="2"), table_row()]  # fmt: skip
    theta, phi = rp.kagome_comparisons(rows)
    assert theta.paper.value == 60.0 and theta.status == "within error"
    assert phi.status == "differs (5.0 sigma)"


def test_moduli_comparisons():
    fit = {"paper": {"K": {"B": 0.21, "B_err": 0.01}, "G": {"B": 0.85, "B_err": 0.07}},
           "fits_nonrattler": {"K": {"status": "ok", "B": 0.2, "B_err": 0.01},
                               "G": {"status": "failed", "reason": "one size"}}}  # fmt: skip
    k, g = rp.moduli_comparisons(fit)
    assert k.label.startswith("B_K") and k.status == "within error"
    assert g.status == "not measured"


def test_noise_comparisons():
    noise = {"curves": [
        {"label": "sequential bidisperse alpha=1.4 N=80", "log_log_slope": -0.48,
         "log_log_slope_err": 0.05},
        {"label": "isotropic N=48 (floor, free top)", "log_log_slope": -0.5,
         "log_log_slope_err": 0.05},
        {"label": "isotropic N=32 (floor, free top)"}]}  # fmt: skip
    seq, iso, none = rp.noise_comparisons(noise)
    assert seq.paper.value == -0.5 and seq.status == "within error"
    assert iso.paper.value == 0.0 and iso.status == "differs (10.0 sigma)"
    assert none.status == "not measured"


# ------------------------------------------------------------------------------ the job
def test_present_outputs_expands_points(tmp_path):
    (tmp_path / "results/figures/light_cone/sequential").mkdir(parents=True)
    for name in ("b.png", "a.png"):
        (tmp_path / "results/figures/light_cone/sequential" / name).write_bytes(b"")
    outs = ["results/figures/light_cone/sequential/{point}.png", "results/none.json"]
    assert present_outputs(outs, tmp_path) == [
        "results/figures/light_cone/sequential/a.png",
        "results/figures/light_cone/sequential/b.png",
    ]


def test_job_writes_the_page_and_its_record(tmp_path):
    tables = tmp_path / "results/tables"
    tables.mkdir(parents=True)
    row = table_row()
    with open(tables / "contact_angle_vs_light_cone.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(row))
        writer.writeheader()
        writer.writerow(row)
    md, js = tmp_path / "results/reproduction.md", tmp_path / "results/reproduction.json"
    reproduction_job(["contact_angles"], md, js, root=tmp_path, header="seed 1")
    page = md.read_text()
    assert "seed 1" in page
    record = json.loads(js.read_text())
    assert [i["label"] for i in record["items"]] == [i.label for i in rp.PAPER_ITEMS]
    table = next(i for i in record["items"] if i["kind"] == "Table")
    assert table["status"] == "within error"
    assert table["outputs"] == ["results/tables/contact_angle_vs_light_cone.csv"]
    assert {c["label"] for c in table["comparisons"]} == {
        "sequential/bidisperse_alpha1.4_N80: <theta>", "sequential/bidisperse_alpha1.4_N80: phi"}
    kagome = next(i for i in record["items"] if i["label"] == "Fig:KagomeAngles")
    assert kagome["status"] == "figure only"


def test_poisson_comparison_at_n500_only():
    fit = {"paper": {"nu_at_N500": 0.9},
           "poisson_ratio": [{"n_beads": 200, "mean": 0.5, "sem": 0.01},
                             {"n_beads": 500, "mean": 0.86, "sem": 0.03}]}  # fmt: skip
    (c,) = rp.poisson_comparisons(fit)
    assert c.paper.value == 0.9 and c.measured.value == 0.86
    assert c.status == "within error"
    assert rp.poisson_comparisons({**fit, "poisson_ratio": fit["poisson_ratio"][:1]}) == []


def test_a_table_without_matching_rows_is_table_only_and_says_why():
    table = rp.PAPER_ITEMS[-1]
    r = rp.item_status(table, studies=[], outputs_present=list(table.outputs),
                       unmatched="no matching row")  # fmt: skip
    assert (r.status, r.notes) == ("table only", "no matching row")


def test_job_on_a_run_without_the_papers_alphas(tmp_path):
    tables = tmp_path / "results/tables"
    tables.mkdir(parents=True)
    row = table_row(value="1.6", point="sequential/bidisperse_alpha1.6_N80")
    with open(tables / "contact_angle_vs_light_cone.csv", "w", newline="") as fh:
        writer = csv.DictWriter(fh, fieldnames=list(row))
        writer.writeheader()
        writer.writerow(row)
    results = reproduction_job([], tmp_path / "r.md", tmp_path / "r.json", root=tmp_path)
    table = results[-1]
    assert table.status == "table only" and "alpha" in table.notes
