"""Constructive-parameter identification (seed ch. 4) from trim points of the Aircraft model."""
import json
import math

import numpy as np
import pytest

from navloop.analysis.identification import identify_constructive_parameters, trim_points
from navloop.cli import main
from navloop_models import aero
from navloop_models import aircraft as A


def test_trim_points_are_steady_flight_of_the_aircraft_model():
    points = trim_points(aero.AircraftData(), [160.0, 240.0], [3000.0, 11000.0])
    for _, row in points.iterrows():
        p = A.AircraftParameters(height0_m=row.height_m, speed0_m_s=row.speed_m_s, thrust0_N=row.thrust_N,
                                 alpha0_rad=row.alpha_rad, bank0_rad=0.0)
        ac = A.AircraftModel(p)
        d = ac.derivatives(ac.state, (row.thrust_N, row.alpha_rad, 0.0))
        # along-track and vertical accelerations vanish up to the rotating-Earth terms (< 0.05 m/s^2)
        assert abs(d[3]) < 0.05 and abs(d[5]) < 0.05


def test_recovers_the_seed_values_within_1_percent():
    truth = aero.AircraftData()
    points = trim_points(truth, np.arange(150.0, 250.1, 20.0), [3000.0, 7000.0, 11000.0])
    est = identify_constructive_parameters(points)
    assert est.wetted_area_m2 == pytest.approx(386.5, rel=0.01)
    assert math.degrees(est.engine_setting_angle_rad) == pytest.approx(2.5, rel=0.01)
    assert math.degrees(est.zero_lift_aoa_rad) == pytest.approx(-2.5, rel=0.01)


def test_noisy_points_give_honest_standard_errors():
    rng = np.random.default_rng(4)
    truth = aero.AircraftData()
    points = trim_points(truth, np.arange(150.0, 250.1, 10.0), [3000.0, 7000.0, 11000.0])
    points["thrust_N"] *= 1 + 0.005 * rng.standard_normal(len(points))
    est = identify_constructive_parameters(points)
    assert abs(est.wetted_area_m2 - 386.5) < 4 * est.standard_errors["wetted_area_m2"]
    assert abs(est.zero_lift_aoa_rad - truth.zero_lift_aoa_rad) < 4 * est.standard_errors["zero_lift_aoa_rad"]


def test_cli_json_and_bad_csv(tmp_path, capsys):
    assert main(["identify-aero", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["wetted_area_m2"]["estimate"] == pytest.approx(386.5, rel=1e-6)
    bad = tmp_path / "trim.csv"
    bad.write_text("speed_m_s,height_m,mass_kg,thrust_N,alpha_rad\n200,5000,117000,90000,0.01\n210,5000,117000,x,0.01\n")
    assert main(["identify-aero", str(bad)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "trim.csv: row 3" in err[0] and "thrust_N" in err[0]
