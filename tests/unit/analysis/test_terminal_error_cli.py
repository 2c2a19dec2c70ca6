"""`navloop terminal-error`: the JSON it prints, the plots it writes, and its exit statuses."""
import json

import pytest

from navloop.cli import main


def test_json_has_the_check_the_corrections_and_the_recommendation(tmp_path, capsys):
    assert main(["terminal-error", "--json", "--out", str(tmp_path), "--f-star", "2e-3"]) == 0
    result = json.loads(capsys.readouterr().out)
    check = result["formula_check"]
    assert isinstance(check["cases"], int) and check["cases"] > 0
    assert 0 <= check["max_rel_error"] <= 1e-9 and check["max_abs_error"] >= 0
    assert result["formula_corrections"] == []
    rec = result["recommendation"]
    assert rec["regime"] == "disturbance_dominates"
    assert rec["seed_rule"]["lead_time_s"] == 2.0
    assert rec["worst_case_optimum"]["lead_time_s"] == pytest.approx(2.0)
    assert set(result["cases"]) == {"no_disturbance", "f_star_half_delta_a", "f_star_twice_delta_a"}
    assert result["cases"]["f_star_half_delta_a"]["seed_rule"]["lead_time_s"] == 60.0
    for name in ("error_vs_lead_time.png", "time_responses.png"):
        assert (tmp_path / name).stat().st_size > 1000
    assert sorted(result["plots"]) == sorted(str(tmp_path / n) for n in ("error_vs_lead_time.png", "time_responses.png"))


@pytest.mark.parametrize("argv,flag", [
    (["--tau-min", "-1"], "--tau-min"),
    (["--tau-min", "10", "--tau-max", "5"], "--tau-max"),
    (["--duration", "0"], "--duration"),
    (["--delta-a", "0"], "--delta-a"),
    (["--f-star", "nan"], "--f-star"),
])
def test_bad_argument_is_one_line_and_exit_2(tmp_path, capsys, argv, flag):
    assert main(["terminal-error", "--out", str(tmp_path), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"navloop: error: {flag}:") and "\n" not in err
    assert not list(tmp_path.iterdir())  # nothing written


def test_non_numeric_argument_exits_2(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["terminal-error", "--delta-a", "lots"])
    assert exc.value.code == 2


def test_help_explains_the_loop(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["terminal-error", "--help"])
    assert exc.value.code == 0
    text = capsys.readouterr().out
    assert "(-2 +- i sqrt2)/tau" in text and "--json" in text and "1e-9" in text
