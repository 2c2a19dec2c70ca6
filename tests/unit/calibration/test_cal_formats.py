"""Bad laboratory files give one line naming the file, the row and the problem, exit status 2."""
import numpy as np
import pandas as pd

from navloop.cli import main


def _run(capsys, argv):
    code = main(argv)
    captured = capsys.readouterr()
    return code, captured.err.strip().splitlines(), captured.out


def _tilt(series=2, angles=8):
    rows = []
    for s in range(1, series + 1):
        rows += [(s, "up", 90, 900), (s, "up", 90, 901), (s, "down", -90, -900), (s, "down", -90, -901)]
        for a in range(angles):
            rows += [(s, "horizontal", a, int(round(817 * np.sin(np.radians(a))))),
                     (s, "vertical", a, int(round(817 * np.cos(np.radians(a)))))]
    return pd.DataFrame(rows, columns=["series", "position", "angle_deg", "counts"])


def _assert_one_line(code, err, *fragments):
    assert code == 2
    assert len(err) == 1, err
    assert err[0].startswith("navloop: error: ")
    assert "Traceback" not in err[0]
    for f in fragments:
        assert f in err[0], (f, err[0])


def test_missing_column(tmp_path, capsys):
    path = tmp_path / "lab.csv"
    _tilt().drop(columns=["counts"]).to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "lab.csv: row 1", "missing column counts")


def test_nan_names_row(tmp_path, capsys):
    df = _tilt()
    df["counts"] = df["counts"].astype(object)
    df.loc[15, "counts"] = ""
    path = tmp_path / "lab.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "lab.csv: row 17", "empty")


def test_text_in_numeric_column(tmp_path, capsys):
    df = _tilt().astype({"angle_deg": object})
    df.loc[4, "angle_deg"] = "ten"
    path = tmp_path / "lab.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "lab.csv: row 6", "'ten'", "not a number")


def test_unknown_position(tmp_path, capsys):
    df = _tilt()
    df.loc[7, "position"] = "sideways"
    path = tmp_path / "lab.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "row 9", "sideways")


def test_too_few_angles(tmp_path, capsys):
    path = tmp_path / "lab.csv"
    _tilt(angles=1).to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "lab.csv: rows", "series 1",
                     "distinct tilt angle")


def test_missing_up_down(tmp_path, capsys):
    df = _tilt()
    df = df[~((df.series == 2) & (df.position == "down"))]
    path = tmp_path / "lab.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "series 2", "'down'")


def test_single_series(tmp_path, capsys):
    path = tmp_path / "lab.csv"
    _tilt(series=1).to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(path)])[:2], "lab.csv: rows", "only 1 series")


def _thermal(n=4000):
    t = np.arange(1, n + 1, dtype=float)
    return pd.DataFrame({"time_s": t, "temperature_C": 20 + 10 * np.sin(t / 600), "rate_deg_h": 11.5 + 0 * t})


def test_non_monotonic_time(tmp_path, capsys):
    df = _thermal()
    df.loc[99, "time_s"] = df.loc[97, "time_s"]
    path = tmp_path / "chamber.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "thermal", str(path)])[:2], "chamber.csv: row 101",
                     "time must increase")


def test_thermal_nan_text(tmp_path, capsys):
    df = _thermal().astype({"rate_deg_h": object})
    df.loc[10, "rate_deg_h"] = "NaN"
    path = tmp_path / "chamber.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "thermal", str(path)])[:2], "chamber.csv: row 12", "rate_deg_h")


def test_thermal_too_short(tmp_path, capsys):
    path = tmp_path / "chamber.csv"
    _thermal(n=600).to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "thermal", str(path)])[:2], "chamber.csv: rows 2-601",
                     "usable 60-s windows")


def test_bad_model_spec(tmp_path, capsys):
    path = tmp_path / "chamber.csv"
    _thermal().to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "thermal", str(path), "--model", "1 + tau^5"])[:2],
                     "--model", "tau^5")


def _turntable(headings=(0, 90, 180, 270)):
    rows = []
    for axis in "XY":
        for o in ("up", "down"):
            for h in headings:
                rows += [(axis, o, h, 0.1 * np.cos(np.radians(h)) + 0.01 * k) for k in range(5)]
    return pd.DataFrame(rows, columns=["axis", "orientation", "heading_deg", "rate_deg_h"])


def test_too_few_headings(tmp_path, capsys):
    path = tmp_path / "turntable.csv"
    _turntable(headings=(0, 120, 240)).to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "magnetic", str(path), "--bn", "20", "--be", "1", "--bh", "-45"])[:2],
                     "turntable.csv: rows", "axis X", "3 distinct heading")


def test_missing_orientation(tmp_path, capsys):
    df = _turntable()
    df = df[~((df.axis == "Y") & (df.orientation == "down"))]
    path = tmp_path / "turntable.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "magnetic", str(path), "--bn", "20", "--be", "1", "--bh", "-45"])[:2],
                     "turntable.csv: rows", "axis Y has no 'down'")


def test_bad_axis_label(tmp_path, capsys):
    df = _turntable()
    df.loc[3, "axis"] = "Q"
    path = tmp_path / "turntable.csv"
    df.to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "magnetic", str(path), "--bn", "20", "--be", "1", "--bh", "-45"])[:2],
                     "turntable.csv: row 5", "'Q'")


def test_missing_file(tmp_path, capsys):
    _assert_one_line(*_run(capsys, ["calibrate", "accel", str(tmp_path / "nope.csv")])[:2], "nope.csv", "no such file")


def test_partial_field(tmp_path, capsys):
    path = tmp_path / "turntable.csv"
    _turntable().to_csv(path, index=False)
    _assert_one_line(*_run(capsys, ["calibrate", "magnetic", str(path), "--bn", "20"])[:2], "all three")


def test_lab_unknown_set(tmp_path, capsys):
    _assert_one_line(*_run(capsys, ["lab", "accel", "--out", str(tmp_path / "x.csv"), "--set", "nonsense=1"])[:2],
                     "--set nonsense", "unknown accel lab parameter")
