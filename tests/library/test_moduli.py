"""Effective moduli (paper Sec. V.A) and the power-law fit (isostatic.observables.moduli)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from isostatic.floors.cuts import floor_cut, hard_ceiling, with_floor_and_ceiling
from isostatic.observables.moduli import PAPER_EXPONENTS, effective_moduli, moduli_loads
from isostatic.observables.stress import region_average_stress
from isostatic.packs.jammed import jammed
from isostatic.packs.triangular import periodic_triangular_lattice
from isostatic.statistics import fit_power_law

ROW = math.sqrt(3.0) / 2.0
K_TRI, G_TRI, NU_TRI = math.sqrt(3.0) / 2.0, math.sqrt(3.0) / 4.0, 1.0 / 3.0


def lattice_with_boundaries(columns: int, rows: int):
    """Triangular spring lattice cut through the centres of row 0, with floor and ceiling."""
    lat = periodic_triangular_lattice(columns, rows)
    return hard_ceiling(floor_cut(lat, 0.5 * ROW))


# ------------------------------------------------------------------ closed form
@pytest.mark.parametrize(("columns", "rows"), [(6, 6), (8, 10), (12, 12), (9, 20), (24, 24)])
def test_triangular_lattice_closed_form(columns, rows):
    net = lattice_with_boundaries(columns, rows)
    m = effective_moduli(net)
    assert m.status == "ok", m.reason
    # Affine response: exact up to round-off at every size (module docstring).
    assert m.K == pytest.approx(K_TRI, rel=1e-9)
    assert m.G == pytest.approx(G_TRI, rel=1e-9)
    assert m.nu == pytest.approx(NU_TRI, rel=1e-9)
    assert m.G_shear == pytest.approx(G_TRI, rel=1e-9)
    assert m.n_line_beads == columns
    lx = float(columns)
    # Half of the unit load goes up: the upper half is in tension (compression-positive sign).
    assert m.sigma[0, 1, 1] == pytest.approx(-0.5 / lx, rel=1e-9)
    assert m.sigma[0, 0, 0] == pytest.approx(-0.5 / lx * NU_TRI, rel=1e-9)
    assert abs(m.sigma[1, 0, 1]) == pytest.approx(0.5 / lx, rel=1e-9)
    assert np.all(m.residual < 1e-12)


def test_lattice_from_doubly_periodic_input_and_point_weighting():
    lat = periodic_triangular_lattice(8, 8)
    m = effective_moduli(lat, floor_height=0.5 * ROW)
    assert m.K == pytest.approx(K_TRI, rel=1e-9)
    # Point weighting counts rows of contact points: on this 8x8 lattice the region holds the
    # contact points of 2 rows of bonds instead of 0.3 * 8 = 2.4 -> a factor 2/2.4 in sigma,
    # (2/2.4)^2 in the moduli; nu is unaffected.
    p = effective_moduli(lat, floor_height=0.5 * ROW, weighting="point")
    assert p.nu == pytest.approx(NU_TRI, rel=1e-9)
    assert p.K / m.K == pytest.approx((2 / 2.4) ** 2, rel=1e-9)


def test_moduli_loads():
    net = lattice_with_boundaries(6, 8)
    loads, beads = moduli_loads(net)
    assert loads.shape == (2, net.n_beads, 2)
    np.testing.assert_array_equal(beads, np.arange(24, 30))  # row 4 of 8
    assert loads[0, :, 1].sum() == pytest.approx(-1.0)
    assert loads[1, :, 0].sum() == pytest.approx(1.0)
    assert np.count_nonzero(loads) == 2 * beads.size
    with pytest.raises(ValueError, match="fixed"):
        moduli_loads(net, line_height=0.5 * ROW)


def test_bad_parameters():
    net = lattice_with_boundaries(6, 6)
    with pytest.raises(ValueError, match="margin"):
        effective_moduli(net, margin=-0.1)
    with pytest.raises(ValueError, match="ceiling"):
        effective_moduli(net, margin=0.2, region_height=0.4)
    with pytest.raises(ValueError, match="region_height"):
        effective_moduli(net, region_height=0.0)


def test_failure_is_recorded_with_reason():
    net = lattice_with_boundaries(6, 8)
    _, beads = moduli_loads(net)
    b = int(beads[0])
    # Keep only the horizontal contacts of one loaded bead: its y row of M is empty, so the
    # vertical load on it cannot be balanced.
    keep = ~np.any(net.contacts == b, axis=1) | (np.abs(net.contact_normals()[:, 1]) < 1e-12)
    broken = net.replace(contacts=net.contacts[keep], end_active=net.end_active[keep])
    m = effective_moduli(broken)
    assert m.status == "failed"
    assert "InconsistentLoadError" in m.reason
    assert all(math.isnan(v) for v in (m.K, m.G, m.nu, m.G_shear))
    assert m.scalars()["K"] is None


# ------------------------------------------------------------------ jammed packs
@pytest.fixture(scope="module")
def jammed_pack():
    net = jammed(64, 1.4, seed=11)
    assert net.info["status"] == "isostatic"
    return net


def test_jammed_pack_moduli_and_force_transmission(jammed_pack):
    m = effective_moduli(jammed_pack)
    assert m.status == "ok", m.reason
    assert m.K > 0 and m.G_shear > 0 and m.K + m.G > 0
    assert np.all(m.residual < 1e-9)
    # The region averages (segment weighting) are exact integrals: the vertical force carried
    # through the upper half plus the lower half is the unit load. Mirror region below the line.
    net = with_floor_and_ceiling(jammed_pack)
    loads, _ = moduli_loads(net)
    from isostatic.mechanics.solvers import ForceSolver

    f = ForceSolver(net).solve(loads).forces
    lx, ly = net.box
    line = net.info["floor_height"] + 0.5 * ly
    x0, x1, y0, y1 = m.region
    below = (x0, x1, 2 * line - y1, 2 * line - y0)
    up = region_average_stress(net, f, m.region, weighting="segment")
    down = region_average_stress(net, f, below, weighting="segment")
    np.testing.assert_allclose(up, m.sigma, rtol=1e-12, atol=1e-15)
    assert (down[0, 1, 1] - up[0, 1, 1]) * lx == pytest.approx(1.0, rel=1e-8)
    assert abs(down[1, 0, 1] - up[1, 0, 1]) * lx == pytest.approx(1.0, rel=1e-8)
    # Energy identity: K + G = A sigma_yy^2 / |f|^2 (unit springs).
    assert m.K + m.G == pytest.approx(lx * ly * m.sigma[0, 1, 1] ** 2 / m.f2[0], rel=1e-12)


@pytest.mark.slow
def test_jammed_ensemble_moduli_decrease_and_nu_near_one():
    values = {}
    for n in (64, 256):
        rows = []
        for s in range(16):
            net = jammed(n, 1.4, seed=500 + s)
            if net.info["status"] != "isostatic":
                continue
            m = effective_moduli(net)
            assert m.status == "ok", m.reason
            rows.append((m.K, m.G, m.nu, m.G_shear))
        values[n] = np.array(rows)
    k64, k256 = values[64][:, 0].mean(), values[256][:, 0].mean()
    gs64, gs256 = values[64][:, 3].mean(), values[256][:, 3].mean()
    assert 0 < k256 < k64
    assert 0 < gs256 < gs64
    nu256 = values[256][:, 2].mean()
    assert 0.6 < nu256 < 1.1  # paper: about 0.9 at N = 500


# ------------------------------------------------------------------ fit
def test_fit_power_law_recovers_exponent():
    rng = np.random.default_rng(3)
    sizes = np.repeat([64, 128, 256, 512, 1024], 40)
    values = 2.0 * sizes**-0.85 * (1 + 0.1 * rng.standard_normal(sizes.size))
    fit = fit_power_law(sizes, values, n_bootstrap=400, seed=1)
    assert fit.weighted
    assert fit.B == pytest.approx(0.85, abs=3 * fit.B_err + 1e-3)
    assert fit.A == pytest.approx(2.0, abs=3 * fit.A_err + 1e-3)
    # Bootstrap error near the analytic one: 0.1 / sqrt(40) relative per size.
    x = np.log([64, 128, 256, 512, 1024])
    analytic = (0.1 / math.sqrt(40)) / math.sqrt(((x - x.mean()) ** 2).sum())
    assert fit.B_err == pytest.approx(analytic, rel=0.3)
    assert 0.0 < fit.chi2_dof < 5.0 and fit.r2 > 0.999
    np.testing.assert_array_equal(fit.counts, 40)
    again = fit_power_law(sizes, values, n_bootstrap=400, seed=1)
    assert again.B_err == fit.B_err


def test_fit_power_law_bookkeeping_and_errors():
    sizes = [64, 64, 128, 128, 256]
    values = [1.0, np.nan, 0.8, 0.7, 0.6]
    fit = fit_power_law(sizes, values, n_bootstrap=50)
    assert fit.n_excluded == 1
    np.testing.assert_array_equal(fit.counts, [1, 2, 1])
    assert not fit.weighted and math.isnan(fit.chi2_dof)
    d = fit.as_dict()
    assert d["sizes"] == [64, 128, 256] and d["chi2_dof"] is None
    with pytest.raises(ValueError, match="two sizes"):
        fit_power_law([64, 64], [1.0, 2.0])
    with pytest.raises(ValueError, match="positive"):
        fit_power_law([64, 128], [1.0, -2.0])
    with pytest.raises(ValueError, match="n_bootstrap"):
        fit_power_law([64, 128], [1.0, 2.0], n_bootstrap=3)
    assert PAPER_EXPONENTS["K"]["B"] == 0.21


# ------------------------------------------------------------------ workflow functions
def test_moduli_jobs_write_json_and_figure(tmp_path):
    import json

    from isostatic.workflow.jobs.moduli import run_moduli_fit_job, run_moduli_job
    from isostatic.workflow.stores import write_ensemble

    outputs = []
    for n in (64, 128):
        nets = [jammed(n, 1.4, seed=700 + s) for s in range(3)]
        nets = [net for net in nets if net.info["status"] == "isostatic"]
        params = {"alpha": 1.4, "n_beads": n}
        store = tmp_path / f"N{n}.zarr"
        write_ensemble(
            store, nets, attrs={"family": "isotropic", "parameters": params, "config_seed": 1,
                                "point_id": f"isotropic/N{n}"},
        )  # fmt: skip
        out = tmp_path / "moduli" / f"N{n}.json"
        data = run_moduli_job(
            store, out, point_id=f"isotropic/N{n}", parameters=params, log_path=tmp_path / "l.log"
        )
        on_disk = json.loads(out.read_text())
        assert on_disk["n_ok"] == len(nets) == data["n_ok"]
        direct = effective_moduli(nets[0])
        assert on_disk["packs"][0]["K"] == pytest.approx(direct.K, rel=1e-12)
        assert on_disk["packs"][0]["status"] == "ok"
        outputs.append(out)
    assert not [p for p in (tmp_path / "moduli").iterdir() if p.suffix == ".tmp"]
    fit = run_moduli_fit_job(
        outputs, tmp_path / "fit.json", tmp_path / "fig.png", n_bootstrap=50, seed=3
    )
    assert fit["fits"]["K"]["status"] == "ok"
    assert fit["fits"]["K"]["sizes"] == [64, 128]
    assert fit["paper"]["G"]["B"] == 0.85
    assert (tmp_path / "fig.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "fit.json").read_text())["fits"]["K"]["counts"]


def test_nonrattler_sizes_are_group_means():
    from isostatic.experiments.moduli import nonrattler_sizes
    from isostatic.statistics import fit_power_law

    req = np.array([64, 64, 128, 128, 128], dtype=float)
    kept = np.array([62, 60, 125, 122, 122], dtype=float)
    np.testing.assert_allclose(nonrattler_sizes(req, kept), [61, 61, 123, 123, 123])
    # A pure power law in the kept N is recovered exactly against the group means.
    n_kept = nonrattler_sizes(req, kept)
    fit = fit_power_law(n_kept, 2.0 * n_kept**-0.4, n_bootstrap=10)
    assert fit.B == pytest.approx(0.4, rel=1e-12)
