"""The PursuitGuidance core: program trajectory, control law (16), pursuit acceleration."""
import math

import numpy as np
import pytest

from navloop.study.maneuvers import all_maneuvers
from navloop_models import aero, atmosphere
from navloop_models import guidance as G


@pytest.mark.parametrize("m", all_maneuvers(), ids=lambda m: f"m{m.number}")
def test_program_meets_boundary_conditions_14_15(m):
    bc = m.boundary_conditions()
    prog = G.ProgramTrajectory(bc)
    T = prog.duration_s
    assert T == int(T) and 100 < T < 1500
    r0, v0, _ = prog.state(0.0)
    rT, vT, _ = prog.state(T)
    assert np.allclose(r0, (0, 0, 0), atol=1e-6)
    assert np.allclose(rT, prog.position_in_frame(bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m), atol=1e-6)
    assert np.allclose(v0, prog.vector_in_frame(bc.latitude0_rad, bc.longitude0_rad,
                                                G.velocity_ned(bc.speed0_m_s, bc.flight_path_angle0_rad,
                                                               bc.heading0_rad)), atol=1e-9)
    assert np.linalg.norm(vT) == pytest.approx(bc.speedT_m_s, rel=1e-12)


def test_duration_gives_the_mean_speed():
    bc = all_maneuvers()[3].boundary_conditions()
    prog = G.ProgramTrajectory(bc)
    mean_speed = prog._length(prog.duration_s) / prog.duration_s
    # T is rounded up to a whole second
    assert mean_speed == pytest.approx(0.5 * (bc.speed0_m_s + bc.speedT_m_s), rel=2.0 / prog.duration_s)


@pytest.mark.parametrize("f_along,f_normal,speed,h", [(0.0, 9.8, 241.7, 11000.0), (0.5, 12.0, 150.0, 3000.0),
                                                       (-0.3, 8.0, 200.0, 8000.0)])
def test_control_law_16_inverts_the_force_model(f_along, f_normal, speed, h):
    data = aero.AircraftData()
    rho = atmosphere.density_kg_m3(h)
    thrust, alpha = aero.control_law_16(data, f_along, f_normal, speed, rho)
    got = aero.specific_force_wind(data, thrust, alpha, speed, rho)
    assert got == pytest.approx((f_along, f_normal), abs=1e-9)
    # seed eq. (16) in its explicit form holds at the solution
    drag, lift = aero.aero_forces_N(data, alpha, speed, rho)
    m = data.mass_kg
    assert thrust == pytest.approx(math.hypot(m * f_along + drag, m * f_normal - lift), rel=1e-9)
    assert alpha == pytest.approx(math.atan((m * f_normal - lift) / (m * f_along + drag)) - data.engine_setting_angle_rad,
                                  abs=1e-9)


def test_pursuit_on_the_program_commands_the_program_acceleration():
    """On the program, the current cubic to the leading point is the program itself only if
    the program is cubic over the horizon; our program is one cubic, so a = r*''(t)."""
    bc = all_maneuvers()[4].boundary_conditions()
    law = G.PursuitGuidance(G.GuidanceParameters(bc=bc, lead_time_s=20.0))
    prog = law.program
    t = 100.0
    r, v, a = prog.state(t)
    tau = 20.0
    r_l, v_l, _ = prog.state(t + tau)
    a_cmd = [6 * (r_l[i] - r[i]) / tau ** 2 - (4 * v[i] + 2 * v_l[i]) / tau for i in range(3)]
    assert np.allclose(a_cmd, a, atol=1e-9)


def test_flat_parameters_round_trip():
    flat = G.flat_defaults()
    p = G.parameters_from_flat(flat)
    assert p.bc == G.default_boundary_conditions() and p.lead_time_s == 20.0
