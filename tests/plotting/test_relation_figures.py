"""The relation figures draw their rows (checked on the Artists): an off-scale sqrt(eta) is an
arrow at the top edge with its value, the lattice sweep points are named, and rows kept out of
the phi-vs-<theta> fit are drawn beside it."""

from __future__ import annotations

from types import SimpleNamespace

import matplotlib.pyplot as plt
import numpy as np

from isostatic.plotting.relation import plot_relation, plot_sqrt_eta_vs_tan_phi


def _record(label, family, tan, root, error=0.05):
    return {"label": label, "family": family, "tan_phi": tan, "tan_phi_error": 0.02,
            "resolved": True, "sqrt_eta_point": root, "sqrt_eta_point_error": error,
            "sqrt_eta_uniform": root, "sqrt_eta_uniform_error": error}  # fmt: skip


def test_an_off_scale_row_is_an_arrow_with_its_value_and_lattices_are_named():
    records = [_record(f"r{i}", "rhombic", t, t) for i, t in enumerate((0.5, 0.8, 1.2))]
    records.append(_record("lattice/kagome_horizontal_beta0.2_N2340", "lattice", 0.6, 2014.0, 860))
    ax = plot_sqrt_eta_vs_tan_phi(records, {})
    top = ax.get_ylim()[1]
    assert top < 10  # the other rows are not squashed to the bottom
    texts = [t.get_text() for t in ax.texts]
    assert any("kagome_horizontal_beta0.2_N2340 (uniform): 2.01e+03" in t for t in texts)
    assert "kagome_horizontal" in texts  # the point-load marker is named by its kind
    plt.close(ax.figure)
    # A row whose eta is not measured by a method is drawn open and its arrow says so.
    records[-1] = {**records[-1], "measured_point": True, "measured_uniform": False}
    ax = plot_sqrt_eta_vs_tan_phi(records, {})
    texts = [t.get_text() for t in ax.texts]
    assert any(t.endswith("(uniform): 2.01e+03 ± 8.6e+02, not measured") for t in texts), texts
    assert not any("(point)" in t and "not measured" in t for t in texts)
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "uniform top load, not fitted (phi unresolved or eta not measured)" in labels
    plt.close(ax.figure)


def test_rows_with_another_theta_rule_are_drawn_beside_the_fit():
    x = np.array([25.0, 45.0, 65.0])
    fit = SimpleNamespace(
        x=x, y=x, x_error=np.full(3, 0.1), y_error=np.full(3, 0.5), a=0.0, b=1.0, a_error=0.1,
        b_error=0.01, chi2_dof=1.0, error_scale=1.0, error_unit="packs", name="phi vs <theta>",
    )  # fmt: skip
    ax = plot_relation(fit, ["rhombic", "lattice", "rhombic"], flagged=[(40.0, 30.0, 5.0)],
                       others=[(30.0, 30.8, 2.0), (60.0, 60.8, 0.4)])  # fmt: skip
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "lattice sweep points" in labels and "unresolved (not fitted)" in labels
    assert any(label.startswith("kagome lattices") for label in labels)
    plt.close(ax.figure)
