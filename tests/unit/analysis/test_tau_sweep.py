"""Lead-time sweep (issue 4, item 4): the pieces on synthetic data (fast), and a small sweep through
the built FMUs (slow) checked against the linear loop where it should hold."""
import math

import numpy as np
import pandas as pd
import pytest

from navloop.analysis import pursuit_linear as pl
from navloop.analysis import tau_sweep as ts


# ------------------------------------------------------------------------------- fast
def test_fit_recovers_a_constant_acceleration_and_flags_a_jerk():
    t = np.arange(0.0, 601.0)
    da = np.array([-0.0115, 0.0025, -2e-4])
    fit = ts.fit_delta_a(t, np.outer(0.5 * t**2, da))
    assert fit["delta_a"] == pytest.approx(da, rel=1e-12)
    assert fit["delta_a_norm"] == pytest.approx(np.linalg.norm(da), rel=1e-12)
    assert fit["residual_rel"] < 1e-12
    jerk = np.array([1e-5, 0.0, 0.0])
    fit3 = ts.fit_delta_a(t, np.outer(0.5 * t**2, da) + np.outer(t**3 / 6.0, jerk))
    assert fit3["residual_rel"] > 1e-3  # a t^2 fit cannot follow t^3
    assert fit3["cubic_residual_rel"] < 1e-9
    assert fit3["cubic_jerk"] == pytest.approx(jerk, abs=1e-12)


@pytest.mark.parametrize("tau", [5.0, 20.0, 80.0])
def test_history_driven_loop_equals_the_closed_forms_for_a_constant_acceleration(tau):
    t = np.arange(0.0, 601.0)
    da = 1.2e-2
    dr = 0.5 * da * t**2
    fixed = ts.linear_response_to_history(t, dr, tau, 600.0, clamped=False)[0]
    clamped = ts.linear_response_to_history(t, dr, tau, 600.0, clamped=True)[0]
    assert fixed == pytest.approx(float(pl.terminal_error_m(tau, 600.0, da)), rel=1e-9)
    assert clamped == pytest.approx(pl.terminal_error_clamped_m(tau, 600.0, da), rel=1e-9)
    tt, e = ts.linear_response_to_history(t, dr, tau, 600.0, clamped=False, full=True)
    assert np.allclose(e[:, 0], pl.closed_form_error(tt, tau, da), rtol=1e-8, atol=1e-6)


def test_implied_disturbance_recovers_the_f_of_a_linear_response():
    t = np.arange(0.0, 601.0)
    tau, da, f = 20.0, 1e-3, 4e-3
    e = pl.closed_form_error(t, tau, da, f)[:, None] * np.ones(3)
    dr = (0.5 * da * t**2)[:, None] * np.ones(3)
    got = ts.implied_disturbance(t, dr, e, tau, 600.0)
    assert got["rms"] == pytest.approx(math.sqrt(3) * f, rel=1e-3)
    assert np.isnan(ts.implied_disturbance(t, dr, e, 595.0, 600.0)["rms"])


def test_sweep_records_are_json_ready():
    frame = pd.DataFrame({"maneuver": [np.int64(1)], "lead_time_s": [np.float64(5.0)], "x": [math.nan],
                          "mode": ["both"]})
    assert ts.sweep_records(frame) == [{"maneuver": 1, "lead_time_s": 5.0, "x": None, "mode": "both"}]


def test_sweep_rejects_bad_plans():
    with pytest.raises(ValueError):
        ts.sweep_lead_time([4], ["sideways"], [5.0])
    with pytest.raises(ValueError):
        ts.sweep_lead_time([4], ["both"], [-1.0])


# ------------------------------------------------------------------------------- slow


@pytest.mark.parametrize("argv,flag", [
    (["--sweep-taus", "5,x"], "--sweep-taus"),
    (["--sweep-taus", "0"], "--sweep-taus"),
    (["--sweep-maneuvers", "99"], "--sweep-maneuvers"),
    (["--sweep-modes", "sideways"], "--sweep-modes"),
    (["--workers", "0"], "--workers"),
])
def test_bad_sweep_argument_exits_2_before_running(tmp_path, capsys, argv, flag):
    from navloop.cli import main

    assert main(["terminal-error", "--sweep", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"navloop: error: {flag}:") and "\n" not in err
    assert not list(tmp_path.iterdir())
