"""The shared physics (navloop_models) against independent implementations."""
import math

import numpy as np
import pytest

from navloop_models import atmosphere, earth
from navloop_models import rotations as rot


def test_normal_gravity_matches_pyins():
    """pyins uses Somigliana with the linear correction (1 - 2h/a); we use TR8350.2 eq. (4-3),
    whose linear term is larger by the factor (1 + f + m - 2 f sin^2 lat) plus a 3h^2/a^2 term.
    On the ellipsoid the two agree exactly; above it they differ by exactly that much."""
    pyins_earth = pytest.importorskip("pyins.earth")
    for lat_deg in (0.0, 30.0, 50.0, 59.0, 89.0):
        lat = math.radians(lat_deg)
        g0 = earth.normal_gravity_m_s2(lat, 0.0)
        assert g0 == pytest.approx(float(np.ravel(pyins_earth.gravity(lat_deg, 0.0))[0]), rel=1e-7)
        for h in (2500.0, 11000.0):
            ours = earth.normal_gravity_m_s2(lat, h)
            theirs = float(np.ravel(pyins_earth.gravity(lat_deg, h))[0])
            s2 = math.sin(lat) ** 2
            expected = -g0 * 2 * h / earth.A_M * (earth.F + earth.M_GRAV - 2 * earth.F * s2) \
                + g0 * 3 * h ** 2 / earth.A_M ** 2
            assert ours - theirs == pytest.approx(expected, rel=1e-3, abs=1e-9), (lat_deg, h)


def test_gravity_at_equator_and_pole_is_wgs84():
    assert earth.normal_gravity_m_s2(0.0, 0.0) == pytest.approx(9.7803253359, abs=1e-10)
    assert earth.normal_gravity_m_s2(math.pi / 2, 0.0) == pytest.approx(9.8321849378, abs=1e-9)


def test_radii_and_position_rates_match_pymap3d_geometry():
    import pymap3d

    lat, lon, h = math.radians(50.0), math.radians(36.0), 11000.0
    r_n, r_e = earth.radii_of_curvature(lat)
    # a 1 m/s northward velocity for 1 s moves 1 m along the meridian
    dlat, dlon, _ = earth.position_rates(lat, h, 1.0, 1.0, 0.0)
    n, e, _ = pymap3d.geodetic2ned(lat + dlat, lon + dlon, h, lat, lon, h, deg=False)
    assert n == pytest.approx(1.0, rel=1e-6) and e == pytest.approx(1.0, rel=1e-6)
    assert r_e >= r_n


def test_ecef_dcm_is_orthonormal_and_points_down():
    c = np.array(earth.dcm_ecef_to_ned(0.8, 0.6))
    assert np.allclose(c @ c.T, np.eye(3), atol=1e-15)
    x = np.array(earth.geodetic_to_ecef(0.8, 0.6, 0.0))
    down = c @ (-x / np.linalg.norm(x))
    assert down[2] > 0.99


@pytest.mark.parametrize("seed", range(5))
def test_quaternion_dcm_rotvec_round_trips(seed):
    rng = np.random.default_rng(seed)
    yaw, pitch, roll = rng.uniform(-3, 3), rng.uniform(-1.5, 1.5), rng.uniform(-3, 3)
    c = rot.dcm_from_euler_zyx(yaw, pitch, roll)
    q = rot.quat_from_dcm(c)
    assert np.allclose(rot.dcm_from_quat(q), c, atol=1e-12)
    assert np.allclose(rot.euler_zyx_from_dcm(c), (yaw, pitch, roll), atol=1e-10)
    phi = tuple(rng.normal(size=3) * 0.5)
    assert np.allclose(rot.rotvec_from_quat(rot.quat_from_rotvec(phi)), phi, atol=1e-12)


def test_isa_table_matches_ambiance_off_grid():
    from ambiance import Atmosphere

    for h in (0.0, 1234.5, 10999.0, 11001.3, 17777.7):
        a = Atmosphere(h)
        assert atmosphere.density_kg_m3(h) == pytest.approx(float(a.density[0]), rel=2e-6)
        assert atmosphere.pressure_Pa(h) == pytest.approx(float(a.pressure[0]), rel=2e-6)
        assert atmosphere.pressure_altitude_m(float(a.pressure[0])) == pytest.approx(h, abs=0.01)
