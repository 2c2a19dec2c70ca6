"""Lead-time sweep (issue 4, item 4): the pieces on synthetic data (fast), and a small sweep through
the built FMUs (slow) checked against the linear loop where it should hold."""

import numpy as np
import pandas as pd
import pytest

from navloop.analysis import tau_sweep as ts
from navloop.analysis.tau_sweep_plots import write_sweep

# ------------------------------------------------------------------------------- fast


@pytest.mark.slow
def test_small_sweep_through_the_fmus_agrees_with_the_clamped_linear_loop(built_ssp, tmp_path):
    """Maneuver 4 (180 deg turn, T = 259 s, the shortest), uncompensated and both, tau = 5 and 80 s.

    Expectations and why (measured values in docs/terminal-error.md section 8):
    * the linear loop driven by the recorded INS error with the horizon clamped as the guidance
      clamps it predicts |e(T)| within 2 %: e(T) = e^(T) - dr(T) exactly, the clamped loop
      brings its e^(T) to ~0, and the co-simulation's e^(T) is the nonlinear loop's residual,
      measured <= 0.7 m against |dr(T)| >= 39 m (<= 1.8 % ... 0.2 %); 2 % leaves no room for a
      sign error or a wrong frame, which give tens of percent;
    * the constant-da prediction is within a factor 1.3: its whole error is the INS error not
      being a t^2 (measured 0.87 and 1.15), so simulated / linear must equal
      |dr(T)| / (|da| T^2/2) to 2 %;
    * the clamp: at tau = 80 s the fixed-tau loop says the guidance would see |da| G(tau)
      (9.7 m uncompensated) and the terminal error would fall by it; the co-simulation's
      estimated miss is < 1 m and |e(T)| is closer to the clamped prediction than to the fixed one.
    """
    taus = [5.0, 80.0]
    sweep = ts.sweep_lead_time([4], ["uncompensated", "both"], taus, built_ssp, workers=2)
    assert not list(tmp_path.iterdir())  # computing writes nothing
    written = write_sweep(sweep, tmp_path)
    frame = sweep.frame
    assert sorted(sweep.histories) == [(4, "both"), (4, "uncompensated")]
    assert len(frame) == 4
    assert list(zip(frame["mode"], frame["lead_time_s"])) == [("both", 5.0), ("both", 80.0),
                                                              ("uncompensated", 5.0), ("uncompensated", 80.0)]
    assert (frame["status"] == "ok").all()
    for col in ts.SWEEP_COLUMNS[5:]:
        assert np.isfinite(frame[col].to_numpy(dtype=float)).all(), col
    assert (frame["duration_s"] == 259.0).all()

    unc = frame[frame["mode"] == "uncompensated"]
    both = frame[frame["mode"] == "both"]
    # compensation shrinks the fitted INS acceleration error (2.6x on this turn with the default
    # virtual-lab estimates, whose factory misalignment residual matters most in turns)
    assert (unc["delta_a_m_s2"].to_numpy() > 2.0 * both["delta_a_m_s2"].to_numpy()).all()
    assert (frame["delta_a_m_s2"] > 1e-5).all() and (frame["delta_a_m_s2"] < 1.0).all()

    rel = (frame["terminal_error_m"] - frame["history_clamped_terminal_error_m"]).abs() / frame["terminal_error_m"]
    assert (rel < 0.02).all(), rel.tolist()
    assert (frame["estimated_terminal_error_m"] < 1.0).all()

    ratio = frame["terminal_error_m"] / frame["linear_clamped_terminal_error_m"]
    assert ((ratio > 1 / 1.3) & (ratio < 1.3)).all(), ratio.tolist()
    shape = frame["ins_terminal_error_m"] / (frame["delta_a_m_s2"] * 0.5 * frame["duration_s"] ** 2)
    assert (ratio / shape).to_numpy() == pytest.approx(np.ones(4), rel=0.02)

    at80 = unc[unc["lead_time_s"] == 80.0].iloc[0]
    assert at80["linear_estimated_terminal_error_m"] > 5.0 > 1.0 > at80["estimated_terminal_error_m"]
    assert (abs(at80["terminal_error_m"] - at80["history_clamped_terminal_error_m"])
            < abs(at80["terminal_error_m"] - at80["history_fixed_terminal_error_m"]) / 5.0)

    assert written == [tmp_path / n for n in ("tau_sweep.csv", "tau_sweep.png", "tau_sweep_ins_error.png")]
    table = pd.read_csv(tmp_path / "tau_sweep.csv")
    assert len(table) == 4
    for name in ("tau_sweep.png", "tau_sweep_ins_error.png"):
        assert (tmp_path / name).stat().st_size > 1000
