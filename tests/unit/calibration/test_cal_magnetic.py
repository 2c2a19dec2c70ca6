"""Turntable calibration (DIGEST §4, eq. (11)-(13)): formulas, frame, reversal, round trips."""
import math

import numpy as np
import pytest

from navloop.calibration import formats, lab
from navloop.calibration.magnetic import PARAMETERS, calibrate_turntable, field_from_igrf

SEEDLIKE = {"mu_XX": -0.00746, "mu_XY": -0.0037, "mu_XZ": 0.004, "mu_YX": 0.012, "mu_YY": 0.00554,
            "mu_YZ": -0.003}


def _calibrate(p, seed, **kw):
    frame = formats.validate_turntable(lab.run_magnetic(p, seed=seed), "turntable.csv")
    return calibrate_turntable(frame, p["bn_uT"], p["be_uT"], -p["bd_uT"], p["latitude_deg"], **kw)


def test_noise_free_round_trip_is_exact():
    """The lab rotates field and Earth rate onto the module axes; the seed's formulas invert it."""
    p = lab.default_magnetic()
    p.update(SEEDLIKE, angle_random_walk_deg_sqrt_h=0.0, bias_instability_deg_h=0.0, quantum_rad=0.0,
             rate_hz=0.1)
    r = _calibrate(p, seed=0, ci="ols")
    for n in PARAMETERS:
        assert r.estimate[n] == pytest.approx(p[n], abs=1e-9), n


def test_eq11_amplitude_matches_digest_check():
    """DIGEST §4: with dpsi0 = 0, S_X = sqrt(mu_XX^2 + mu_XY^2) sqrt(B_N^2 + B_E^2)."""
    p = lab.default_magnetic()
    p.update(SEEDLIKE, angle_random_walk_deg_sqrt_h=0.0, bias_instability_deg_h=0.0, quantum_rad=0.0,
             rate_hz=0.1)
    r = _calibrate(p, seed=0, ci="ols")
    s_x = math.hypot(p["mu_XX"], p["mu_XY"]) * math.hypot(p["bn_uT"], p["be_uT"])
    assert r.fits[("X", "up")].amplitude_deg_h == pytest.approx(s_x, rel=1e-9)


def test_heading_error_biases_mu():
    """The seed neglects dpsi0: a 0.5-deg heading error leaks -Omega_phi dpsi0 into the sine term of
    both orientations alike, so it cancels from mu_XY = (up - down)/2 but biases mu_XX."""
    p = lab.default_magnetic()
    p.update(SEEDLIKE, angle_random_walk_deg_sqrt_h=0.0, bias_instability_deg_h=0.0, quantum_rad=0.0,
             rate_hz=0.1, heading_error_deg=0.5)
    r = _calibrate(p, seed=0, ci="ols")
    omega_phi = 15.04107 * math.cos(math.radians(p["latitude_deg"]))
    leak = -omega_phi * math.radians(0.5) * p["be_uT"] / (p["bn_uT"] ** 2 + p["be_uT"] ** 2)
    assert r.estimate["mu_XX"] - p["mu_XX"] == pytest.approx(leak, rel=0.15)
    assert r.estimate["mu_XY"] == pytest.approx(p["mu_XY"], abs=1e-6)


def test_igrf_field_sign_convention():
    b_n, b_e, b_up = field_from_igrf(50.0, 36.0, "2024-06-01")
    assert 15 < b_n < 25 and -46 - 10 < b_up < -40     # B_H is positive UP: negative in the north


def _coverage(p, seeds, ci="arma"):
    hits = []
    for seed in seeds:
        r = _calibrate(p, seed, ci=ci)
        hits.append([r.ci[n][0] <= p[n] <= r.ci[n][1] for n in PARAMETERS])
    return np.mean(hits, axis=0)


def test_coverage_fast():
    p = lab.default_magnetic()
    p.update(SEEDLIKE, rate_hz=1.0)
    assert _coverage(p, range(6)).mean() >= 0.7


@pytest.mark.slow
def test_coverage_100_seeds():
    p = lab.default_magnetic()
    p.update(SEEDLIKE, rate_hz=1.0)
    cov = _coverage(p, range(3000, 3100))
    print("magnetic coverage per parameter", dict(zip(PARAMETERS, cov)))
    assert 0.90 <= cov.mean() <= 0.99
