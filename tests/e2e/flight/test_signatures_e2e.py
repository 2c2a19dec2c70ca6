"""Where the model stops explaining a flight, and what an effect looks like in it, through the
built FMUs (issue 10 item 3, first part).

* Signatures: on pyins' straight and level flight north (tests/flight_record/pyins_records.py),
  the signature of a sensor effect computed through the FMUs (Compensator estimate moved by
  +-delta, replayed, differenced) against the linearised INS error model (Titterton & Weston
  §12.3, w_s^2 = g/(R + h)): accelerometer x bias b -> north b (1 - cos w_s t)/w_s^2;
  accelerometer y bias -> east, the same; gyro y bias e (pitch axis) -> north
  -(R + h) e (t - sin(w_s t)/w_s).  Per unit of the parameter; the formulas neglect the Earth-rate
  couplings.  Measured relative deviations at the end (600 s): accel x 0.036 %, accel y 0.023 %,
  gyro y 0.25 %; bounds 3x.  Nonlinearity over +-delta (the second difference relative to the
  first): measured at most 2.9e-8 on the main channel (these effects are linear in the INS up to
  rounding); bound 1e-7.
* Noise envelope: records with white noise and Gauss-Markov biases added by the tests' own code
  (noisy_records.py) at the same noise parameters the envelope's noise-only IMUErrors is given
  (--set), replayed with --calibration none.  Noise only: the horizontal error stays inside the
  3-sigma envelope (measured max |error| / 3 sigma 0.38-0.60 over 5 seeds; a 2-D Gaussian error
  leaves 3 sigma with probability e^-9 per sample, and the 10-seed envelope's own scatter, ~22 %,
  leaves it at ~e^-5.5): in all 5.  With a 0.3 mg accelerometer bias the noise model does not
  have: outside the envelope in all 5 (measured ratio 2.5-3.2).  Per flight phase (here straight
  and climb: the sine motion turns at < 1 deg/s): the noise-only flight is inside the envelope in
  every phase (0 % of rows beyond), the biased one outside in every phase (measured 98.7-100 %;
  bound > 90 %) - the bias's t^2 growth outruns the noise's from the first seconds on.
"""
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from navloop.flight.record import record_from_frame
from navloop.flight.replay import replay_many
from navloop.flight.signatures import error_signatures, flight_phases, noise_envelope, phase_report
from navloop_models import earth

pytest.importorskip("pyins")
sys.path.insert(0, str(Path(__file__).parent))
from noisy_records import add_noise  # noqa: E402
from pyins_records import LLA0, pyins_motion, to_record  # noqa: E402

pytestmark = pytest.mark.slow

NOISE = dict(gyro_arw_rad_sqrt_s=2.9e-6, gyro_bias_rad_s=2.4e-7, gyro_tau_s=300.0,
             accel_vrw_m_s_sqrt_s=5e-4, accel_bias_m_s2=2e-4, accel_tau_s=300.0)
NOISE_SET = (("IMUErrors.gyro_angle_random_walk_rad_sqrt_s", NOISE["gyro_arw_rad_sqrt_s"]),
             ("IMUErrors.gyro_bias_instability_rad_s", NOISE["gyro_bias_rad_s"]),
             ("IMUErrors.gyro_bias_correlation_time_s", NOISE["gyro_tau_s"]),
             ("IMUErrors.accel_velocity_random_walk_m_s_sqrt_s", NOISE["accel_vrw_m_s_sqrt_s"]),
             ("IMUErrors.accel_bias_instability_m_s2", NOISE["accel_bias_m_s2"]),
             ("IMUErrors.accel_bias_correlation_time_s", NOISE["accel_tau_s"]))


def test_signatures_through_the_fmus_follow_the_linear_error_model(built_ssp):
    trajectory, imu = pyins_motion(velocity_mean_m_s=(150.0, 0.0, 0.0), amplitude_m_s=(0.0, 0.0, 0.0))
    rec = record_from_frame(to_record(trajectory, imu))
    sigs = error_signatures(rec, {"accel_x_zero_offset_m_s2": None, "accel_y_zero_offset_m_s2": None,
                                  "gyro_y_K00_rad_s": None}, "none", ssp=built_ssp)
    t = sigs["accel_x_zero_offset_m_s2"].per_unit["time_s"].to_numpy()
    lat, h = math.radians(LLA0[0]), LLA0[2]
    r_n, r_e = earth.radii_of_curvature(lat)
    radius = math.sqrt(r_n * r_e) + h
    w = math.sqrt(earth.normal_gravity_m_s2(lat, h) / radius)
    schuler_bias = (1.0 - np.cos(w * t)) / w ** 2
    schuler_gyro = -radius * (t - np.sin(w * t) / w)
    cases = [("accel_x_zero_offset_m_s2", "error_north_m", schuler_bias, 1.1e-3),
             ("accel_y_zero_offset_m_s2", "error_east_m", schuler_bias, 7e-4),
             ("gyro_y_K00_rad_s", "error_north_m", schuler_gyro, 7.5e-3)]
    deviation = {}
    for name, channel, model, bound in cases:
        s = sigs[name].per_unit[channel].to_numpy()
        deviation[name] = abs(s[-1] / model[-1] - 1.0)
        assert deviation[name] < bound, (name, deviation[name])
        assert sigs[name].nonlinearity[channel] < 1e-7
    print(deviation, {n: sigs[n].nonlinearity[c] for n, c, _, _ in cases})


def test_noise_envelope_tells_noise_from_a_missing_effect(built_ssp):
    trajectory, imu = pyins_motion(duration_s=300.0)  # turns, climbs and speed changes
    ideal = to_record(trajectory, imu)
    envelope = noise_envelope(record_from_frame(ideal), range(1, 11), "none", NOISE_SET, ssp=built_ssp)
    t = envelope["time_s"].to_numpy()
    late = t > 10.0  # the first second's envelope is a few mm
    three_sigma = 3.0 * envelope["sigma_horizontal_m"].to_numpy()
    records, biased = [], []
    for seed in range(1, 6):
        noisy = add_noise(ideal, 0.1, seed, **NOISE)
        records.append(record_from_frame(noisy))
        missing = noisy.copy()
        missing.loc[1:, "dv_x_m_s"] += 0.3e-3 * 9.80665 * 0.1  # 0.3 mg the noise model does not have
        biased.append(record_from_frame(missing))
    ratios_noise, ratios_bias = [], []
    for rec_noise, rec_bias in zip(records, biased):
        for rec, sink in ((rec_noise, ratios_noise), (rec_bias, ratios_bias)):
            frame = replay_many(rec, [()], "none", ssp=built_ssp)[0].frame
            h = np.hypot(frame["error_north_m"], frame["error_east_m"]).to_numpy()
            sink.append(float((h[late] / three_sigma[late]).max()))
    print(ratios_noise, ratios_bias)
    assert all(r < 1.0 for r in ratios_noise), ratios_noise
    assert all(r > 1.0 for r in ratios_bias), ratios_bias
    # per phase: the noise-only flight never leaves the envelope, the biased one does in every phase
    phases = flight_phases(records[0])
    for rec in (records[0], biased[0]):
        frame = replay_many(rec, [()], "none", ssp=built_ssp)[0].frame
        report = phase_report(frame, phases, envelope)
        assert {r["phase"] for r in report} == {"straight", "climb"}  # pyins' sine motion turns < 1 deg/s
        fractions = [r["fraction_beyond_k_sigma"] for r in report]
        if rec is records[0]:
            assert max(fractions) == 0.0, fractions
        else:
            assert min(fractions) > 0.9, fractions


def test_noise_only_imu_with_zero_noise_changes_nothing(built_ssp):
    """The envelope's noise-only IMUErrors adds exactly its noise: with the noise set to zero the
    replay through IMUErrors -> Compensator -> StrapdownINS equals the plain replay bit for bit
    (on the maneuver-like pyins record, with the default calibration applied)."""
    trajectory, imu = pyins_motion(duration_s=60.0)
    rec = record_from_frame(to_record(trajectory, imu))
    zero = tuple((name, 0.0) for name, _ in NOISE_SET if not name.endswith("correlation_time_s"))
    plain = replay_many(rec, [()], None, ssp=built_ssp)[0].estimate.to_numpy()
    through = replay_many(rec, [()], None, zero, ssp=built_ssp, imu_noise=True)[0].estimate.to_numpy()
    assert np.array_equal(plain, through)
