"""The linearised pursuit loop, the seed's terminal-error formula and the lead-time rule (DIGEST §5)."""
import math

import control
import numpy as np
import pandas as pd
import pytest

from navloop.analysis import pursuit_linear as pl
from navloop.analysis import terminal_error_plots as plots
from navloop.analysis.terminal_error import compare_simulated_with_linear

T = 600.0
DA = 1e-3


def test_python_control_matches_closed_form_to_1e_9():
    check = pl.formula_check()
    assert check["cases"] == 4 * 3 * 3
    assert check["max_rel_error"] <= 1e-9
    assert check["printed_max_rel_error"] <= 1e-9


def test_check_does_not_depend_on_the_grid():
    # forced_response is exact for constant inputs: a coarse grid is as good as a fine one
    coarse = pl.formula_check(taus=(3.0, 40.0), delta_as=(2e-3,), n_points=21)
    assert coarse["max_rel_error"] <= 1e-9


def test_a_wrong_closed_form_would_fail_the_check():
    tau = 20.0
    t = np.linspace(0.0, 10 * tau, 501)
    simulated = control.forced_response(pl.pursuit_loop(tau), t, np.vstack([np.full(501, DA), np.zeros(501)])).outputs[0]
    flipped = pl.printed_formula_error(t, tau, DA) - 2 * (DA / 6) * tau**2  # constant offset with the wrong sign
    assert np.max(np.abs(simulated - flipped)) / np.max(np.abs(simulated)) > 1e-3


@pytest.mark.parametrize("tau", [0.5, 2.0, 20.0, 300.0])
def test_poles_are_minus_two_plus_minus_i_sqrt2_over_tau(tau):
    expected = np.sort_complex(np.array([-2 - 1j * math.sqrt(2), -2 + 1j * math.sqrt(2)]) / tau)
    np.testing.assert_allclose(pl.pursuit_poles(tau), expected, rtol=1e-12)
    eig = np.sort_complex(np.linalg.eigvals(pl.pursuit_loop(tau).A))
    # the loop's pair and the INS error's double integrator
    assert np.sum(np.abs(eig) < 1e-12) == 2
    np.testing.assert_allclose(np.sort_complex(eig[np.abs(eig) > 1e-12]), expected, rtol=1e-12)


def test_model_names_its_signals_and_the_estimate_lags_by_tau_squared_over_six():
    sys = pl.pursuit_loop(10.0)
    assert sys.ninputs == 2 and sys.noutputs == 4 and sys.nstates == 4
    assert list(sys.input_labels) == list(pl.INPUT_NAMES)
    assert list(sys.output_labels)[0] == "terminal_error_m"
    t = np.linspace(0.0, 200.0, 401)
    out = control.forced_response(sys, t, np.vstack([np.full(401, DA), np.full(401, 0.5 * DA)])).outputs
    np.testing.assert_allclose(out[1], DA * t**2 / 2, rtol=1e-10, atol=1e-12)        # INS error
    assert out[2][-1] == pytest.approx(1.5 * DA * 10.0**2 / 6, rel=1e-8)               # estimated error
    # the correction settles at -(da + f): it cancels f and holds the estimate on the program,
    # which drags the true state along -da t^2/2
    assert out[3][-1] == pytest.approx(-1.5 * DA, rel=1e-6)
    np.testing.assert_allclose(out[0], out[2] - out[1], atol=1e-12)


@pytest.mark.parametrize("tau,da,f", [(2.0, 1e-3, 0.0), (20.0, -3e-4, 6e-4), (60.0, 0.37, -0.1)])
def test_closed_form_satisfies_the_loop_ode_and_rest_initial_conditions(tau, da, f):
    t = np.linspace(0.0, 10 * tau, 2001)
    e, e_dot, e_ddot = pl.closed_form_derivatives(t, tau, da, f)
    scale = abs(da) * (10 * tau) ** 2
    assert np.max(np.abs(pl.ode_residual(t, tau, da, f))) * tau**2 / scale < 1e-12
    assert abs(e[0]) < 1e-15 * scale and abs(e_dot[0]) < 1e-15 * scale / tau
    # analytic derivatives against central differences of the formula itself
    k = 1e-4 * tau
    fd1 = (pl.closed_form_error(t + k, tau, da, f) - pl.closed_form_error(t - k, tau, da, f)) / (2 * k)
    fd2 = (pl.closed_form_error(t + k, tau, da, f) - 2 * e + pl.closed_form_error(t - k, tau, da, f)) / k**2
    np.testing.assert_allclose(fd1, e_dot, atol=1e-7 * scale / tau)
    np.testing.assert_allclose(fd2, e_ddot, atol=1e-3 * abs(da) + 1e-4 * abs(f))


def test_printed_formula_is_the_derived_one_and_needs_no_correction():
    derived = pl.derive_coefficients()
    assert derived["quadratic"] == pytest.approx(-0.5)
    assert derived["linear"] == pytest.approx(0.0, abs=1e-15)
    assert derived["constant"] == pytest.approx(1 / 6)
    assert derived["cosine"] == pytest.approx(-1 / 6)
    assert derived["sine"] == pytest.approx(-math.sqrt(2) / 6)
    assert (derived["decay_rate"], derived["frequency"]) == pytest.approx((2.0, math.sqrt(2)))
    assert pl.formula_corrections() == []
    t = np.linspace(0, 300, 301)
    np.testing.assert_allclose(pl.printed_formula_error(t, 30.0, DA, 2e-3 * pl.disturbance_gain_m_per_m_s2(t, 30.0)),
                               pl.closed_form_error(t, 30.0, DA, 2e-3), rtol=1e-12, atol=1e-12)


def test_corrections_report_a_wrong_printed_term(monkeypatch):
    wrong = dict(pl.PRINTED_COEFFICIENTS, sine=(+1 / (3 * math.sqrt(2)), "+(da/3) tau^2 (1/sqrt2) sin"))
    monkeypatch.setattr(pl, "PRINTED_COEFFICIENTS", wrong)
    (entry,) = pl.formula_corrections()
    assert entry["term"] == "sine" and set(entry) == {"term", "printed", "corrected", "why"}
    assert "e'(0) = 0" in entry["why"]


def test_error_without_disturbance_falls_monotonically_with_tau():
    taus = np.geomspace(0.1, 100 * T, 2000)
    err = np.abs(pl.terminal_error_m(taus, T, DA))
    assert np.all(np.diff(err) < 0)
    # from the open-loop INS drift da T^2/2 (tau -> 0) towards 0 (tau -> infinity, ~ (4T/3tau) da T^2/2)
    assert err[0] == pytest.approx(DA * T**2 / 2, rel=1e-6)
    assert err[-1] == pytest.approx(4 * T / (3 * taus[-1]) * DA * T**2 / 2, rel=0.01)
    # in the admissible range the fall is only (da/6) tau^2: 0.6 m of 180 m at tau = 60 s
    assert float(err[0] - np.abs(pl.terminal_error_m(60.0, T, DA))) == pytest.approx(0.6, rel=1e-3)


def test_worst_case_error_is_linear_in_the_loop_gain():
    taus = np.geomspace(1.0, 3 * T, 50)
    G = pl.disturbance_gain_m_per_m_s2(T, taus)
    assert np.all(G < T**2 / 2) and np.all(np.diff(G) > 0)
    np.testing.assert_allclose(pl.worst_case_terminal_error_m(taus, T, DA, 2 * DA), DA * T**2 / 2 + DA * G)
    np.testing.assert_allclose(np.abs(pl.terminal_error_m(taus, T, DA, -2 * DA)),
                               pl.worst_case_terminal_error_m(taus, T, DA, 2 * DA))


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_rule_large_tau_without_disturbance_or_when_navigation_dominates(sign):
    for f_star, regime in ((0.0, "no_disturbance"), (0.5 * DA, "navigation_dominates")):
        rec = pl.recommend_lead_time(sign * DA, f_star, T, tau_range=(2.0, 60.0))
        assert rec["regime"] == regime
        assert rec["seed_rule"]["lead_time_s"] == 60.0
        assert rec["worst_case_optimum"]["lead_time_s"] == pytest.approx(60.0, rel=1e-6)
        assert rec["rule_agrees_with_worst_case_optimum"]
    # the printed first clause ("f* < da: tau small") says the opposite, and loses
    rec = pl.recommend_lead_time(sign * DA, 0.5 * DA, T, tau_range=(2.0, 60.0))
    assert rec["seed_rule_as_printed"]["lead_time_s"] == 2.0
    assert not rec["printed_rule_agrees_with_worst_case_optimum"]
    assert rec["seed_rule_as_printed"]["terminal_error_m"] > rec["worst_case_optimum"]["terminal_error_m"]


def test_rule_small_tau_when_disturbance_dominates():
    rec = pl.recommend_lead_time(DA, 2 * DA, T, tau_range=(2.0, 60.0))
    assert rec["regime"] == "disturbance_dominates"
    assert rec["seed_rule"]["lead_time_s"] == 2.0
    assert rec["worst_case_optimum"]["lead_time_s"] == pytest.approx(2.0, rel=1e-6)
    assert rec["worst_case_optimum"]["terminal_error_m"] == pytest.approx(DA * T**2 / 2 + DA * 4 / 6, rel=1e-9)
    assert rec["rule_agrees_with_worst_case_optimum"]


def test_a_disturbance_along_the_drift_has_an_interior_signed_optimum():
    # f with the sign of da cancels the INS drift where (da + f) G(tau) = da T^2 / 2
    rec = pl.recommend_lead_time(DA, 2 * DA, T, tau_range=(2.0, 3 * T))
    tau = rec["signed_optimum"]["lead_time_s"]
    assert 2.0 < tau < 3 * T
    assert rec["signed_optimum"]["terminal_error_m"] < 1e-6
    assert float(pl.disturbance_gain_m_per_m_s2(T, tau)) == pytest.approx(T**2 / 6, rel=1e-6)


@pytest.mark.parametrize("bad", [dict(tau_range=(0.0, 10.0)), dict(tau_range=(10.0, 5.0)), dict(T=-1.0)])
def test_rule_rejects_bad_ranges(bad):
    kwargs = dict(delta_a=DA, f_star=0.0, T=T) | bad
    with pytest.raises(ValueError):
        pl.recommend_lead_time(**kwargs)


def test_clamped_horizon_matches_fixed_tau_at_the_minimum_horizon_and_flattens_the_tau_curve():
    assert pl.terminal_error_clamped_m(2.0, T, DA, 0.5 * DA) == pytest.approx(
        float(pl.terminal_error_m(2.0, T, DA, 0.5 * DA)), rel=1e-9)
    clamped = [pl.terminal_error_clamped_m(tau, T, DA, 2 * DA) for tau in (2.0, 20.0, 60.0, 300.0)]
    fixed = pl.terminal_error_m(np.array([2.0, 20.0, 60.0, 300.0]), T, DA, 2 * DA)
    assert np.ptp(clamped) < 0.01 < np.ptp(fixed)


def test_comparison_hook_takes_simulated_points_and_plots_them(tmp_path):
    taus = np.array([5.0, 10.0, 20.0, 40.0])
    sim = pd.DataFrame({"lead_time_s": np.r_[taus, taus],
                        "terminal_error_m": np.r_[180.0 + 0 * taus, 300.0 - taus],
                        "maneuver": [1] * 4 + [4] * 4, "mode": ["uncompensated"] * 8,
                        "duration_s": [600.0] * 4 + [259.0] * 4})
    out = compare_simulated_with_linear(sim, delta_a_m_s2=DA, f_star_m_s2=0.5 * DA)
    np.testing.assert_allclose(out["linear_terminal_error_m"][:4],
                               pl.worst_case_terminal_error_m(taus, 600.0, DA, 0.5 * DA))
    np.testing.assert_allclose(out["linear_terminal_error_m"][4:],
                               pl.worst_case_terminal_error_m(taus, 259.0, DA, 0.5 * DA))
    assert (out["linear_clamped_terminal_error_m"] > 0).all()
    path = plots.plot_simulated_vs_linear(out, tmp_path / "sim_vs_linear.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    with pytest.raises(ValueError, match="lead_time_s"):
        compare_simulated_with_linear(sim.drop(columns="lead_time_s"), delta_a_m_s2=DA)
    with pytest.raises(ValueError, match="delta_a_m_s2"):
        compare_simulated_with_linear(sim)
