"""navloop.study.tracks: a recorded run in local metres, the INS error as the distance estimate-truth."""
import math

import numpy as np
import pandas as pd
import pytest

from navloop.study.maneuvers import maneuver
from navloop.study.tracks import read_track, target_ned_m, track_frame, write_track

R_EARTH_M = 6.37e6


def _frame(m, with_ins: bool):
    bc = m.boundary_conditions()
    t = np.arange(0.0, 11.0)
    north_m = 100.0 * t                                # flying north at 100 m/s
    lat = bc.latitude0_rad + north_m / R_EARTH_M       # small offsets: a sphere is close enough
    frame = pd.DataFrame({"Aircraft.latitude_rad": lat, "Aircraft.longitude_rad": bc.longitude0_rad + 0 * t,
                          "Aircraft.height_m": bc.height0_m + 0 * t,
                          "PursuitGuidance.program_north_m": north_m, "PursuitGuidance.program_east_m": 0 * t,
                          "PursuitGuidance.program_down_m": 0 * t}, index=pd.Index(t, name="time_s"))
    if with_ins:  # the INS 3 m east and 4 m high of the truth: a 5 m error
        frame["StrapdownINS.latitude_rad"] = lat
        frame["StrapdownINS.longitude_rad"] = bc.longitude0_rad + 3.0 / (R_EARTH_M * math.cos(bc.latitude0_rad))
        frame["StrapdownINS.height_m"] = bc.height0_m + 4.0
    return frame


def test_track_is_metres_from_the_start_with_the_ins_error():
    m = maneuver(1)
    tr = track_frame(_frame(m, True), m)
    assert tr["north_m"].to_numpy() == pytest.approx(100.0 * tr.index.to_numpy(), rel=5e-3, abs=1e-6)
    assert tr["east_m"].abs().max() < 1e-6
    assert tr["ins_error_m"].to_numpy() == pytest.approx(5.0, rel=5e-3)
    assert tr["ins_height_error_m"].to_numpy() == pytest.approx(4.0, abs=1e-9)


def test_truth_navigation_track_has_no_ins_error(tmp_path):
    m = maneuver(1)
    tr = track_frame(_frame(m, False), m)
    assert tr["ins_error_m"].isna().all()
    write_track(tr, tmp_path / "t.csv")
    back = read_track(tmp_path / "t.csv")
    assert back["north_m"].to_numpy() == pytest.approx(tr["north_m"].to_numpy(), abs=1e-3)


def test_target_of_a_northbound_cruise_is_north():
    n, e, d = target_ned_m(maneuver(1))
    assert n > 1e5 and abs(e) < 1e-3 * n


def test_lab_csv_in_chunks_is_the_one_shot_csv(tmp_path, monkeypatch):
    from navloop.cli import lab

    monkeypatch.setattr(lab, "CSV_CHUNK_ROWS", 7)
    rng = np.random.default_rng(0)
    f = pd.DataFrame({"time_s": np.arange(50) * 0.1, "temperature_C": rng.random(50), "rate_deg_h": rng.random(50)})
    lab._write_csv(f, str(tmp_path / "a.csv"), "%.10g", True)
    f.to_csv(tmp_path / "b.csv", index=False, float_format="%.10g")
    assert (tmp_path / "a.csv").read_bytes() == (tmp_path / "b.csv").read_bytes()


def test_thumbnails_drawn_in_parallel_are_the_serial_ones_and_a_bad_track_costs_only_its_own(tmp_path, capsys):
    from navloop.study.campaign import track_path
    from navloop.study.campaign_report import write_thumbnails
    from navloop.study.runs import RunSpec

    pytest.importorskip("matplotlib")
    specs, keys = [], []
    for number in (1, 4, 7):
        m = maneuver(number)
        for mode in ("uncompensated", "both"):
            key = f"k{number}{mode}"
            write_track(track_frame(_frame(m, True), m), track_path(tmp_path, key))
            specs.append(RunSpec(number, mode=mode))
            keys.append(key)
    track_path(tmp_path, "k7both").write_text("not,a\ntrack\n")
    serial = write_thumbnails(specs, keys, tmp_path, tmp_path / "serial")
    assert capsys.readouterr().err.count("no thumbnail for maneuver 7") == 1
    parallel = write_thumbnails(specs, keys, tmp_path, tmp_path / "parallel", workers=2)
    assert capsys.readouterr().err.count("no thumbnail for maneuver 7") == 1
    assert [n for n, _ in serial] == [n for n, _ in parallel] == [1, 4]
    for (_, a), (_, b) in zip(serial, parallel):
        assert a.read_bytes() == b.read_bytes() and a.parent != b.parent


@pytest.mark.parametrize("workers", [1, 2])
def test_the_chart_drawn_with_the_thumbnails_is_drawn_or_its_failure_raised(tmp_path, workers):
    """With workers, the chart is one more job beside the thumbnails' (here one maneuver's)."""
    from navloop.study.campaign import track_path
    from navloop.study.campaign_report import write_thumbnails
    from navloop.study.runs import RunSpec

    pytest.importorskip("matplotlib")
    m = maneuver(4)
    write_track(track_frame(_frame(m, True), m), track_path(tmp_path, "k4"))
    specs, keys = [RunSpec(4, mode="both")], ["k4"]
    made = tmp_path / "chart.txt"
    thumbs = write_thumbnails(specs, keys, tmp_path, tmp_path / "th", workers=workers,
                              chart=(made.write_text, ("drawn",)))
    assert made.read_text() == "drawn" and [n for n, _ in thumbs] == [4]
    with pytest.raises(ValueError, match="invalid literal"):
        write_thumbnails(specs, keys, tmp_path, tmp_path / "th", workers=workers, chart=(int, ("not a number",)))
