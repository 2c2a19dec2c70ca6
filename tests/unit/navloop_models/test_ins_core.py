"""Unit specifications of the StrapdownINS core (src/navloop_models/strapdown_ins.py)."""
import math

import numpy as np
from scipy import signal

from navloop_models import earth
from navloop_models import strapdown_ins as ins
from navloop_models.rotations import dcm_from_euler_zyx, mat_t_vec

LAT, LON, H = math.radians(50.0), math.radians(36.0), 300.0
YAW, PITCH, ROLL = math.radians(30.0), math.radians(2.0), math.radians(-1.0)
DT = 0.1


def _at_rest(**overrides) -> ins.StrapdownINS:
    values = dict(latitude0_rad=LAT, longitude0_rad=LON, height0_m=H, speed0_m_s=0.0, yaw0_rad=YAW,
                  pitch0_rad=PITCH, roll0_rad=ROLL)
    values.update(overrides)
    return ins.StrapdownINS(ins.INSParameters(**values))


def _rest_increments():
    """Increments of an IMU at rest on the Earth: Earth rate and minus gravity, in body axes."""
    c_nb = dcm_from_euler_zyx(YAW, PITCH, ROLL)
    dtheta = tuple(DT * w for w in mat_t_vec(c_nb, earth.earth_rate_ned(LAT)))
    dv = tuple(DT * f for f in mat_t_vec(c_nb, (0.0, 0.0, -earth.normal_gravity_m_s2(LAT, H))))
    return dtheta, dv


def test_initial_attitude_is_the_declared_euler_angles():
    yaw, pitch, roll = _at_rest().attitude_euler_rad()
    assert math.isclose(yaw, YAW, abs_tol=1e-12) and math.isclose(pitch, PITCH, abs_tol=1e-12)
    assert math.isclose(roll, ROLL, abs_tol=1e-12)


def test_initial_velocity_from_speed_flight_path_angle_and_heading():
    nav = _at_rest(speed0_m_s=200.0, flight_path_angle0_rad=math.radians(3.0), heading0_rad=math.radians(-143.0))
    assert math.isclose(nav.speed_m_s, 200.0)
    assert math.isclose(nav.flight_path_angle_rad, math.radians(3.0))
    assert math.isclose(nav.heading_rad, math.radians(-143.0))


def test_at_rest_on_the_earth_it_stays_put():
    """An hour with the baro loop; 10 minutes with the free inertial vertical channel, whose
    instability (time constant sqrt(R / 2g) ~ 570 s) amplifies the algorithm's O(zeta^2)
    residual, ~1e-10 m/s^2, to millimetres within an hour."""
    dtheta, dv = _rest_increments()
    free = dict(vertical_gain_k1_1_s=0.0, vertical_gain_k2_1_s2=0.0, vertical_gain_k3_1_s3=0.0)
    for gains, steps in (({}, 36000), (free, 6000)):
        nav = _at_rest(**gains)
        for _ in range(steps):
            nav.step(DT, dtheta, dv, H)
        r_n, r_e = earth.radii_of_curvature(LAT)
        assert abs(nav.latitude_rad - LAT) * r_n < 1e-3
        assert abs(nav.longitude_rad - LON) * r_e * math.cos(LAT) < 1e-3
        assert abs(nav.height_m - H) < 1e-3
        assert max(abs(v) for v in nav.velocity_ned_m_s) < 1e-6
        for est, true in zip(nav.attitude_euler_rad(), (YAW, PITCH, ROLL)):
            assert abs(est - true) < 1e-10


def test_vertical_loop_gains_place_a_triple_pole_at_minus_one_over_tau():
    tau = 30.0
    k1, k2, k3 = ins.vertical_loop_gains(tau)
    poles = np.roots([1.0, k1, k2 - 2.0 * ins.SCHULER_OMEGA2_1_S2, k3])
    assert np.allclose(poles, -1.0 / tau, atol=1e-4 / tau)  # a triple root is ill-conditioned: ~1e-5 relative


def test_vertical_channel_follows_a_baro_offset_with_the_designed_dynamics():
    """A 10 m baro offset at rest: the INS height follows the closed-loop step response
    (k1 s^2 + k2 s + k3) / (s^3 + k1 s^2 + (k2 - dg/dh) s + k3) of the third-order loop,
    dg/dh the gravity gradient the INS's normal gravity actually has at this point."""
    offset = 10.0
    dtheta, dv = _rest_increments()
    nav = _at_rest()
    p = nav.p
    t_end = 12.0 * ins.VERTICAL_TIME_CONSTANT_S
    heights = []
    for _ in range(int(round(t_end / DT))):
        nav.step(DT, dtheta, dv, H + offset)
        heights.append(nav.height_m - H)
    gradient = -(earth.normal_gravity_m_s2(LAT, H + 1.0) - earth.normal_gravity_m_s2(LAT, H - 1.0)) / 2.0
    loop = signal.lti([p.vertical_gain_k1_1_s, p.vertical_gain_k2_1_s2, p.vertical_gain_k3_1_s3],
                      [1.0, p.vertical_gain_k1_1_s, p.vertical_gain_k2_1_s2 - gradient, p.vertical_gain_k3_1_s3])
    _, expected = signal.step(loop, T=DT * np.arange(len(heights) + 1))  # from t = 0
    expected = expected[1:]
    assert np.max(np.abs(np.array(heights) - offset * expected)) < 0.01 * offset  # discrete vs continuous loop
    assert abs(heights[-1] - offset) < 1e-3 * offset
    assert abs(nav.velocity_ned_m_s[2]) < 1e-3  # the t^2 exp(-t/tau) tail of a triple pole
    # designed: triple pole at -1/tau, so the height error offset - h is
    # offset * (1 - 2 t/tau + t^2 / (2 tau^2)) exp(-t/tau)  (overshoot of 18 % at t = tau)
    tau = ins.VERTICAL_TIME_CONSTANT_S
    t = DT * np.arange(1, len(heights) + 1)
    designed = offset * (1.0 - 2.0 * t / tau + 0.5 * (t / tau) ** 2) * np.exp(-t / tau)
    assert np.max(np.abs((offset - np.array(heights)) - designed)) < 0.01 * offset


def test_a_shortened_last_step_keeps_the_rest_solution():
    dtheta, dv = _rest_increments()
    nav = _at_rest()
    for _ in range(100):
        nav.step(DT, dtheta, dv, H)
    nav.step(0.03, tuple(0.3 * x for x in dtheta), tuple(0.3 * x for x in dv), H)
    assert max(abs(v) for v in nav.velocity_ned_m_s) < 1e-9
    assert abs(nav.height_m - H) < 1e-6
