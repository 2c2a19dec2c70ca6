"""StrapdownINS fed with ideal increments from the Aircraft truth model reproduces the truth.

Acceptance: the largest position error of each maneuver stays within 2.5 times the value
measured on 2026-12-13 (fmus/StrapdownINS/README.md, "Accuracy"; ideal increments at one pair
per 0.1 s step, baro height from the Aircraft): e.g. 0.042 m (10, the longest, 753 s), 0.058 m
(4), 0.063 m (11); the worst of all twelve is maneuver 5 ("snake") with 0.066 m.  The residual is
the one-sample-per-interval algorithm's own truncation error: it falls at least as dt^2.
(With first-order actuator lags the body rates jumped at every communication point and the
worst error was 0.97 m; the Aircraft's second-order actuator responses removed that.)
"""
import math

import pytest

import ins_flight

ARCSEC = math.radians(1.0 / 3600.0)
#: largest position error per maneuver, m, measured 2026-12-13 (README table, 2 significant digits)
MEASURED_M = {1: 0.0013, 2: 0.0011, 3: 0.0014, 4: 0.058, 5: 0.066, 6: 0.0010, 7: 0.0005, 8: 0.0004,
              9: 0.0040, 10: 0.042, 11: 0.063, 12: 0.028}
#: bounds are this multiple of the measured value (the project's 2-3x rule)
FACTOR = 2.5


def _check(n: int):
    flight = ins_flight.fly(n)
    run = ins_flight.ideal_run(n)
    worst = max(run.position_error_m)
    assert worst < FACTOR * MEASURED_M[n], f"maneuver {n}: INS position error {worst:.4f} m"
    v_err = max(math.dist(a, b) for a, b in zip(run.velocity_ned, flight.velocity_ned))
    assert v_err < 0.01, f"maneuver {n}: velocity error {v_err:.2e} m/s (measured below 5 mm/s)"
    for est, true in zip(run.ypr[-1], flight.ypr[-1]):
        assert abs(math.remainder(est - true, 2 * math.pi)) < 1.0 * ARCSEC  # measured below 0.5"
    return worst


#: maneuvers the unit tier checks (`make test` runs both tiers: each maneuver is checked once)
FAST_MANEUVERS = (10, 4)


@pytest.mark.parametrize("n", FAST_MANEUVERS)
def test_ideal_increments_reproduce_truth(n):
    _check(n)


@pytest.mark.slow
@pytest.mark.parametrize("n", [n for n in range(1, 13) if n not in FAST_MANEUVERS])
def test_every_other_maneuver_reproduces_truth(n):
    """The ten maneuvers the unit tier does not check (together: all twelve of Table 3)."""
    _check(n)


def test_error_is_the_algorithms_dt_squared_term():
    """Halving the step cuts the error at least fourfold: it is the integration algorithm's
    truncation error, not noise or a model mismatch between truth and INS (which would not
    shrink with the step)."""
    coarse = max(ins_flight.ideal_run(4, 0.1).position_error_m)      # the run _check(4) reads too
    fine = max(ins_flight.ideal_run(4, 0.05).position_error_m)
    assert coarse / fine > 3.5
