"""What `navloop calibrate` prints says what it did: the fitted model is the one marked fitted,
"wrote N" counts the parameters in the file, the lab's true values reach the plots."""
import json

import pytest

from navloop.calibration import compensator_set
from navloop.cli import main


@pytest.fixture(scope="module")
def chamber(tmp_path_factory):
    folder = tmp_path_factory.mktemp("chamber")
    csv = folder / "chamber.csv"
    assert main(["lab", "thermal", "--out", str(csv), "--rate", "1", "--no-progress"]) == 0
    return csv


def test_lab_writes_the_true_values_beside_the_csv(chamber):
    side = chamber.with_name("chamber.truth.json")
    doc = json.loads(side.read_text())
    assert doc["kind"] == "thermal" and doc["data"] == "chamber.csv"
    assert set(doc["true"]) == {"K00", "K10", "K20", "K30", "K01", "K02", "K03", "K11", "K21", "K31"}


def test_thermal_text_marks_the_fitted_model_and_counts_what_it_wrote(chamber, tmp_path, capsys):
    ssv = tmp_path / "cal.ssv"
    capsys.readouterr()
    assert main(["calibrate", "thermal", str(chamber), "--model", "8", "--ci", "ols", "--out", str(ssv)]) == 0
    text = capsys.readouterr().out
    rows = {line.split()[0]: line for line in text.splitlines() if line.startswith("(")}
    assert set(rows) == {"(4)", "(5)", "(6)", "(7)", "(8)", "(9)"}
    header = next(line for line in text.splitlines() if "terms" in line)
    assert header.split()[-3:] == ["lowest", "BIC", "fitted"]
    fitted = [m for m, line in rows.items() if line.split()[-1] == "yes"]
    lowest = [m for m, line in rows.items() if line.split()[-2] == "yes"]
    assert fitted == ["(8)"] and len(lowest) == 1, text
    assert "Table 2 layout: coefficients of model (8)" in text
    written = compensator_set.read_ssv(ssv)
    assert f"wrote {len(written)} Compensator parameters to {ssv}: the 4 coefficients of model (8) and the other " \
           f"{len(written) - 4} of eq. (4) as 0" in text


def test_thermal_json_flags_fitted_apart_from_lowest_bic(chamber, capsys):
    capsys.readouterr()
    assert main(["calibrate", "thermal", str(chamber), "--model", "7", "--ci", "ols", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert [r["model"] for r in out["selection"] if r["fitted"]] == ["(7)"]
    assert sum(r["selected"] for r in out["selection"]) == 1


def test_report_marks_truth_from_the_sidecar_or_truth_option(chamber, tmp_path, capsys):
    capsys.readouterr()
    assert main(["calibrate", "thermal", str(chamber), "--no-select", "--ci", "ols", "--json",
                 "--report", str(tmp_path / "rep")]) == 0
    assert json.loads(capsys.readouterr().out)["truth_marked"] is True
    other = tmp_path / "other.csv"
    other.write_bytes(chamber.read_bytes())          # no sidecar beside this copy
    assert main(["calibrate", "thermal", str(other), "--no-select", "--ci", "ols", "--json",
                 "--report", str(tmp_path / "rep2")]) == 0
    assert json.loads(capsys.readouterr().out)["truth_marked"] is False
    assert main(["calibrate", "thermal", str(other), "--no-select", "--ci", "ols", "--json",
                 "--report", str(tmp_path / "rep3"), "--truth", str(chamber.with_name("chamber.truth.json"))]) == 0
    assert json.loads(capsys.readouterr().out)["truth_marked"] is True


def test_truth_of_another_kind_is_one_line_exit_2(chamber, tmp_path, capsys):
    bad = tmp_path / "t.json"
    bad.write_text(json.dumps({"kind": "accel", "true": {"zero_offset_m_s2": 0.0}}))
    capsys.readouterr()
    assert main(["calibrate", "thermal", str(chamber), "--no-select", "--ci", "ols", "--report", str(tmp_path / "r"),
                 "--truth", str(bad)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("navloop: error: ") and "accel" in err and "\n" not in err
