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


# ------------------------------------------------------- the sweep's frame from its runs' rows
def _finished_row(maneuver, mode, tau, da, duration_s=600.0):
    """A row as `sweep_one` + `reduce_run` return it, for an INS error dr = da t^2/2 exactly and a
    truth that follows the program (e = 0)."""
    t = np.arange(0.0, duration_s + 1.0)
    dr = np.outer(0.5 * t**2, da)
    e = np.zeros_like(dr)
    f = ts.implied_disturbance(t, dr, e, tau, duration_s)
    return {"maneuver": maneuver, "mode": mode, "lead_time_s": tau, "status": "ok", "duration_s": duration_s,
            "terminal_error_m": 1.0, "implied_disturbance_rms_m_s2": f["rms"],
            "_t": t, "_dr": dr, "_e": e, "_estimated_miss": dr[-1]}


def test_sweep_frame_computes_the_predictions_and_keeps_failed_runs():
    da = np.array([3e-3, -4e-3, 0.0])       # |da| = 5e-3 m/s^2
    rows = [_finished_row(4, "uncompensated", 80.0, da), _finished_row(4, "uncompensated", 5.0, da),
            {"maneuver": 1, "mode": "both", "lead_time_s": 5.0, "status": "crashed", "duration_s": math.nan,
             "terminal_error_m": math.nan, "error": "the run's process died of SIGSEGV (signal 11)"}]
    sweep = ts.sweep_frame(rows)
    frame = sweep.frame
    assert list(zip(frame["maneuver"], frame["lead_time_s"])) == [(1, 5.0), (4, 5.0), (4, 80.0)]
    assert set(ts.SWEEP_COLUMNS) <= set(frame.columns)
    failed, ok = frame.iloc[0], frame.iloc[1:]
    assert failed["status"] == "crashed" and "SIGSEGV" in failed["error"]
    assert np.isnan(failed[["delta_a_m_s2", "linear_clamped_terminal_error_m", "history_clamped_terminal_error_m"]]
                    .to_numpy(dtype=float)).all()
    assert ok["delta_a_m_s2"].to_numpy() == pytest.approx([5e-3, 5e-3], rel=1e-12)
    assert ok["ins_terminal_error_m"].to_numpy() == pytest.approx([0.5 * 5e-3 * 600.0**2] * 2, rel=1e-12)
    for _, row in ok.iterrows():
        tau = row["lead_time_s"]
        # a constant da: the loop driven by the recorded history is the closed form (linear in da)
        assert row["linear_clamped_terminal_error_m"] == pytest.approx(
            abs(pl.terminal_error_clamped_m(tau, 600.0, 5e-3)), rel=1e-12)
        assert row["history_clamped_terminal_error_m"] == pytest.approx(row["linear_clamped_terminal_error_m"],
                                                                        rel=1e-8)
        assert row["history_fixed_terminal_error_m"] == pytest.approx(
            abs(float(pl.terminal_error_m(tau, 600.0, 5e-3))), rel=1e-8)
    assert sorted(sweep.histories) == [(4, "uncompensated")]
    assert sweep.histories[(4, "uncompensated")]["dr"].shape == (601, 3)
    assert sweep.records()[0]["delta_a_m_s2"] is None


def test_write_sweep_writes_the_table_and_figures(tmp_path):
    from navloop.analysis.tau_sweep_plots import write_sweep

    da = np.array([3e-3, -4e-3, 1e-4])
    sweep = ts.sweep_frame([_finished_row(4, "both", tau, da) for tau in (5.0, 20.0)])
    paths = write_sweep(sweep, tmp_path / "out")
    assert [p.name for p in paths] == ["tau_sweep.csv", "tau_sweep.png", "tau_sweep_ins_error.png"]
    table = pd.read_csv(paths[0])
    assert table["delta_a_m_s2"].to_numpy() == pytest.approx(sweep.frame["delta_a_m_s2"].to_numpy(), rel=1e-12)
    assert all(p.stat().st_size > 1000 for p in paths[1:])


def _never_called(*args):
    raise AssertionError("reduce must not run for a run that did not finish")


def test_run_sweep_keeps_a_row_for_a_run_that_raises(tmp_path):
    """The runs go through the campaign's process-per-run machinery: a run whose SSP is missing
    raises in its process and comes back as that run's failed row, in job order."""
    from navloop.study.tau_sweep import run_sweep

    missing = str(tmp_path / "NoSuch.ssp")
    rows = run_sweep([(4, "both", 5.0, missing, 0.1), (1, "ideal", 20.0, missing, 0.1)], _never_called,
                     workers=2, progress=False)
    assert [(r["maneuver"], r["mode"], r["lead_time_s"], r["status"]) for r in rows] == [
        (4, "both", 5.0, "failed"), (1, "ideal", 20.0, "failed")]
    assert all("no such SSP" in r["error"] and math.isnan(r["terminal_error_m"]) for r in rows)
