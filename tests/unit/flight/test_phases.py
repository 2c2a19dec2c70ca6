"""Flight phases from the reference: straight, turn (ground-track rate), climb (climb rate)."""
import numpy as np
from test_record_format import synthetic_record

from navloop.flight import record as fr
from navloop.flight.record import record_from_frame
from navloop.flight.signatures import CLIMB_RATE_M_S, TURN_RATE_DEG_S, flight_phases, phase_report


def _flight(gnss: bool = False):
    """120 s at 10 Hz: straight 0-30 s, a 3 deg/s turn 30-60 s, straight 60-80 s, a 5 m/s
    climb 80-110 s, straight to 120 s (only the reference velocity matters here)."""
    f = synthetic_record(n=1201)
    t = f[fr.TIME].to_numpy()
    rate = np.where((t > 30) & (t <= 60), np.radians(3.0), 0.0)
    track = np.cumsum(rate) * 0.1
    f["ref_vn_m_s"], f["ref_ve_m_s"] = 150.0 * np.cos(track), 150.0 * np.sin(track)
    f["ref_vd_m_s"] = np.where((t > 80) & (t <= 110), -5.0, 0.0)
    if gnss:
        fix = np.isclose(t % 1.0, 0.0) | np.isclose(t % 1.0, 1.0)
        f.loc[~fix, list(fr.REFERENCE_POSITION + fr.REFERENCE_VELOCITY)] = np.nan
    return record_from_frame(f), t


def test_phases_follow_the_reference_rates():
    assert TURN_RATE_DEG_S < 3.0 and CLIMB_RATE_M_S < 5.0
    rec, t = _flight()
    phases = flight_phases(rec)
    expected = np.where((t > 30) & (t <= 60), "turn", np.where((t > 80) & (t <= 110), "climb", "straight"))
    interior = np.ones(len(t), bool)
    for edge in (30, 60, 80, 110):  # central differences blur each edge by one row
        interior &= np.abs(t - edge) > 0.15
    assert (phases[interior] == expected[interior]).all()


def test_phases_from_a_1_hz_reference_hold_between_fixes():
    rec, t = _flight(gnss=True)
    phases = flight_phases(rec)
    expected = np.where((t > 30) & (t <= 60), "turn", np.where((t > 80) & (t <= 110), "climb", "straight"))
    assert (phases == expected).mean() > 0.97  # 1 s of hold at each of the four edges at most


def test_phase_report_segments():
    rec, t = _flight()
    phases = flight_phases(rec)
    frame = rec.frame.assign(error_north_m=0.01 * t, error_east_m=0.0)
    report = phase_report(frame, phases)
    assert [r["phase"] for r in report] == ["straight", "turn", "straight", "climb", "straight"]
    assert abs(report[1]["duration_s"] - 30.0) < 0.3
    assert abs(report[1]["horizontal_error_growth_m"] - 0.3) < 0.005
