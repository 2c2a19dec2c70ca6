"""StrapdownINS fed with ideal increments from the Aircraft truth model reproduces the truth.

Acceptance: position error below 1 m through the longest maneuver (10, 753 s) and through
turning ones (4, 11), ideal increments at one pair per 0.1 s step, baro height from the
Aircraft.  Measured (fmus/StrapdownINS/README.md, "Accuracy"): 0.042 m (10), 0.058 m (4),
0.063 m (11); the worst of all twelve is maneuver 5 ("snake") with 0.066 m.  The residual is
the one-sample-per-interval algorithm's own truncation error: it falls at least as dt^2.
(With first-order actuator lags the body rates jumped at every communication point and the
worst error was 0.97 m; the Aircraft's second-order actuator responses removed that.)
"""
import math

import pytest

import ins_flight

ARCSEC = math.radians(1.0 / 3600.0)


def _check(n: int, limit_m: float = 1.0):
    flight = ins_flight.fly(n)
    run = ins_flight.run_ins(flight)
    worst = max(run.position_error_m)
    assert worst < limit_m, f"maneuver {n}: INS position error {worst:.3f} m"
    v_err = max(math.dist(a, b) for a, b in zip(run.velocity_ned, flight.velocity_ned))
    assert v_err < 0.01, f"maneuver {n}: velocity error {v_err:.2e} m/s"
    for est, true in zip(run.ypr[-1], flight.ypr[-1]):
        assert abs(math.remainder(est - true, 2 * math.pi)) < 1.0 * ARCSEC
    return worst


@pytest.mark.parametrize("n", [10, 4])
def test_ideal_increments_reproduce_truth_within_1m(n):
    _check(n)


@pytest.mark.slow
@pytest.mark.parametrize("n", range(1, 13))
def test_every_maneuver_within_1m(n):
    _check(n)


def test_error_is_the_algorithms_dt_squared_term():
    """Halving the step cuts the error at least fourfold: it is the integration algorithm's
    truncation error, not noise or a model mismatch between truth and INS (which would not
    shrink with the step)."""
    coarse = max(ins_flight.run_ins(ins_flight.fly(4, 0.1)).position_error_m)
    fine = max(ins_flight.run_ins(ins_flight.fly(4, 0.05)).position_error_m)
    assert coarse / fine > 3.5
