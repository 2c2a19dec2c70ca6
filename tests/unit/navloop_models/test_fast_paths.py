"""The hot-path rewrites of issue 14 give the reference functions' results bit for bit.

Each fast path (inlined or cached) is compared, on random inputs over and beyond the flight
envelope, with the plain composition of the shared functions (or the library) it stands for;
`==` on floats, not a tolerance: the campaign's terminal errors must not move by one bit.
"""
import math
import random

from navloop_models import aircraft, earth, geomagnetic


def _random_points(n, seed):
    rng = random.Random(seed)
    for _ in range(n):
        yield rng.uniform(-1.55, 1.55), rng.uniform(-math.pi, math.pi), rng.uniform(-500.0, 30000.0), rng


def test_ecef_on_floats_equals_pymap3d():
    for lat, lon, h, _ in _random_points(20000, 1):
        assert earth.geodetic_to_ecef(lat, lon, h) == earth.geodetic_to_ecef_reference(lat, lon, h)


def test_navigation_terms_equal_the_four_earth_functions():
    for lat, _lon, h, rng in _random_points(20000, 2):
        vn, ve, vd = rng.uniform(-400, 400), rng.uniform(-400, 400), rng.uniform(-80, 80)
        w_ie, w_en, g, rates = earth.navigation_terms(lat, h, vn, ve, vd)
        assert w_ie == earth.earth_rate_ned(lat)
        assert w_en == earth.transport_rate_ned(lat, h, vn, ve)
        assert g == earth.normal_gravity_m_s2(lat, h)
        assert rates == earth.position_rates(lat, h, vn, ve, vd)


def test_aircraft_derivatives_equal_the_reference_composition():
    model = aircraft.AircraftModel(aircraft.AircraftParameters().trimmed())
    rng = random.Random(3)
    for _ in range(5000):
        x = [rng.uniform(0.5, 1.2), rng.uniform(0.0, 1.0), rng.uniform(-400, 29000),
             rng.uniform(-300, 300), rng.uniform(-300, 300), rng.uniform(-60, 60),
             rng.uniform(0, 6e5), rng.uniform(-0.1, 0.25), rng.uniform(-0.7, 0.7),
             rng.uniform(-0.1, 0.1), rng.uniform(-0.3, 0.3)] + [0.0] * 6
        cmd = (rng.uniform(-1e5, 7e5), rng.uniform(-0.2, 0.3), rng.uniform(-1.0, 1.0))
        assert model.derivatives(x, cmd) == model.derivatives_reference(x, cmd)


def test_aircraft_with_a_full_drag_polar_matches_the_reference():
    # every coefficient non-zero, so the unrolled Horner sum is exercised term by term
    from dataclasses import replace

    from navloop_models import aero

    airframe = aero.AircraftData(drag_coefficients=(0.021, 0.003, 0.04, -0.002, 0.001, -0.0005))
    model = aircraft.AircraftModel(replace(aircraft.AircraftParameters(airframe=airframe).trimmed()))
    rng = random.Random(4)
    for _ in range(2000):
        x = list(model.state)
        x[7] = rng.uniform(-0.1, 0.25)
        assert model.derivatives(x, (1e5, 0.02, 0.1)) == model.derivatives_reference(x, (1e5, 0.02, 0.1))


def test_cached_igrf_equals_ppigrf():
    rng = random.Random(5)
    for i in range(30):
        lat, lon, h = rng.uniform(-1.4, 1.4), rng.uniform(-3.1, 3.1), rng.uniform(-500.0, 30000.0)
        year = 2026.0 if i % 2 else rng.uniform(2000.0, 2029.0)
        assert geomagnetic.field_ned_T(lat, lon, h, year) == geomagnetic.field_ned_T_reference(lat, lon, h, year)


def test_cached_kinematics_follow_the_state():
    model = aircraft.AircraftModel(aircraft.AircraftParameters().trimmed())
    before = model.speed_path_angle_heading()
    model.step(0.1, 3e5, 0.1, 0.5)  # a new state: the cache must not answer for the old one
    after = model.speed_path_angle_heading()
    assert after != before
    assert after == earth.speed_path_angle_heading(*model.velocity_ned_m_s)


def test_guidance_target_error_equals_distance_m():
    from navloop_models import guidance

    law = guidance.PursuitGuidance(guidance.parameters_from_flat(guidance.flat_defaults()))
    bc = law.p.bc
    for lat, lon, h, _ in _random_points(2000, 6):
        assert law.target_error_m(lat, lon, h) == earth.distance_m(lat, lon, h, bc.latitudeT_rad,
                                                                   bc.longitudeT_rad, bc.heightT_m)


def test_program_curve_written_out_equals_the_component_loops():
    from navloop_models import guidance

    rng = random.Random(5)
    for k in range(300):
        d = math.radians
        bc = guidance.BoundaryConditions(d(rng.uniform(40, 60)), d(rng.uniform(20, 50)), rng.uniform(500, 12000),
                                         rng.uniform(150, 260), d(rng.uniform(-5, 5)), d(rng.uniform(-180, 180)),
                                         d(rng.uniform(40, 60)), d(rng.uniform(20, 50)), rng.uniform(500, 12000),
                                         rng.uniform(150, 260), d(rng.uniform(-5, 5)), d(rng.uniform(-180, 180)))
        prog = guidance.ProgramTrajectory(bc, rng.uniform(100.0, 1500.0) if k % 2 else 0.0)
        T = prog.duration_s
        for _ in range(50):
            s = rng.uniform(-0.1, 1.0)
            assert prog._hermite(s, T) == prog._hermite_reference(s, T)
            t = rng.uniform(-10.0, 1.3 * T)
            pos, vel, acc = prog.state(t)
            assert prog.position(t) == pos and prog.position_velocity(t) == (pos, vel)
            if t > T:
                assert pos == tuple(prog.rT[i] + prog.vT[i] * (t - T) for i in range(3)) and vel == prog.vT


def test_gyro_drift_written_out_equals_the_sum_of_products():
    from dataclasses import replace

    from navloop_models import imu_errors

    rng = random.Random(6)
    for _ in range(300):
        params = replace(imu_errors.ImuErrorParameters(),
                         gyro_thermal_coefficients_rad_s=tuple(tuple(rng.choice([0.0, -0.0, rng.gauss(0, 1e-5)])
                                                                     for _ in range(10)) for _ in range(3)),
                         gyro_magnetic_sensitivity_rad_s_per_T=tuple(tuple(rng.gauss(0, 1e-2) for _ in range(3))
                                                                     for _ in range(3)))
        model = imu_errors.ImuErrorModel(params)
        for _ in range(30):
            args = (rng.uniform(-60, 80), rng.choice([0.0, -0.0, rng.uniform(-0.05, 0.05)]),
                    tuple(rng.choice([0.0, -0.0, rng.uniform(-6e-5, 6e-5)]) for _ in range(3)))
            got = model.gyro_deterministic_drift_rad_s(*args)
            expected = model._gyro_deterministic_drift_reference(*args)
            assert [repr(v) for v in got] == [repr(v) for v in expected]  # signs of zeros too


def test_guidance_quadrature_nodes_computed_once_equal_numpys():
    from navloop_models import guidance

    assert guidance._GL_01 == tuple(guidance._gauss_legendre_01(guidance._GL_N))


def test_program_duration_with_the_nodes_computed_once_equals_recomputing_them(monkeypatch):
    """The curve-length iteration (`_mean_speed_duration`) gives the same duration bit for bit
    as with numpy's nodes computed afresh on every length evaluation (the code it replaces)."""
    from navloop.study.maneuvers import maneuver
    from navloop_models import guidance

    def length_recomputing(self, T):
        total = 0.0
        for s, w in guidance._gauss_legendre_01(guidance._GL_N):
            _, vel, _ = self._hermite(s, T)
            total += w * math.sqrt(vel[0] ** 2 + vel[1] ** 2 + vel[2] ** 2) * T
        return total

    for number in range(1, 13):
        bc = maneuver(number).boundary_conditions()
        fast = guidance.ProgramTrajectory(bc)
        with monkeypatch.context() as m:
            m.setattr(guidance.ProgramTrajectory, "_length", length_recomputing)
            reference = guidance.ProgramTrajectory(bc)
        assert fast.duration_s == reference.duration_s
        for T in (1.0, 37.3, fast.duration_s, 2.5 * fast.duration_s):
            assert fast._length(T) == length_recomputing(fast, T)


def test_legendre_functions_equal_ppigrfs():
    """geomagnetic._legendre is ppigrf.get_legendre at one colatitude, to the last bit (poles,
    the equator, tiny and 500 random colatitudes; every (n, m) of the IGRF table)."""
    import numpy as np
    from ppigrf import ppigrf as pp

    from navloop_models.aircraft import AircraftParameters

    keys = geomagnetic._coefficients_at(pp.shc_fn, AircraftParameters().magnetic_date_year)[0]
    rng = random.Random(1914)
    specials = [0.0, 180.0, 90.0, 5e-324, 1e-300, 179.99999999, 1e-8, 45.0, -0.0, -10.0, 200.0]
    for theta_deg in specials + [rng.uniform(0.0, 180.0) for _ in range(500)]:
        theta = np.array([[theta_deg]])
        ref_p, ref_dp = pp.get_legendre(theta, keys)
        p, dp = geomagnetic._legendre(theta, keys)
        assert p.shape == ref_p.shape and p.dtype == ref_p.dtype
        assert p.tobytes() == ref_p.tobytes() and dp.tobytes() == ref_dp.tobytes(), theta_deg
