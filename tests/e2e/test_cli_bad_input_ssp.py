"""Bad input: one clear line naming the file or element, exit status 2, no traceback."""
import zipfile

from cli_helpers import assert_one_line_error, copy_ssp, navloop, rewrite_member


def test_unknown_maneuver(built_ssp):
    assert_one_line_error(navloop("run", "--maneuver", 13, "--variant", "truth-navigation"), "--maneuver", "13")


def test_missing_fmu(built_ssp, tmp_path):
    ssp = copy_ssp(built_ssp, tmp_path)
    rewrite_member(ssp, "resources/Aircraft.fmu", None)
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "resources/Aircraft.fmu", "missing")


def test_corrupt_fmu(built_ssp, tmp_path):
    ssp = copy_ssp(built_ssp, tmp_path)
    rewrite_member(ssp, "resources/PursuitGuidance.fmu", b"this is not a zip")
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "PursuitGuidance.fmu", "zip")


def test_malformed_ssd(built_ssp, tmp_path):
    ssp = copy_ssp(built_ssp, tmp_path)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("truth-navigation.ssd").decode()
    rewrite_member(ssp, "truth-navigation.ssd", text.replace('kind="input"', 'kind="sideways"', 1).encode())
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "truth-navigation.ssd", "not valid SSP 1.0")


def test_malformed_ssv(built_ssp, tmp_path):
    ssp = copy_ssp(built_ssp, tmp_path)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("resources/parameters/maneuver_01.ssv").decode()
    rewrite_member(ssp, "resources/parameters/maneuver_01.ssv", text.replace('value="', 'value="x', 1).encode())
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "maneuver_01.ssv", "ssv:Parameter[1]/ssv:Real", "x0.87")


def test_parameter_out_of_range(built_ssp):
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", built_ssp,
                                  "--set", "Aircraft.mass_kg=-5"), "Aircraft.mass_kg", "out of range")


def test_unknown_parameter(built_ssp):
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", built_ssp,
                                  "--set", "Aircraft.wingspan=3"), "Aircraft.wingspan", "no such variable")


def test_export_bad_input(built_ssp, tmp_path):
    assert_one_line_error(navloop("export", tmp_path / "m4.zip", "--maneuver", 4, "--ssp", built_ssp),
                          "m4.zip", "must end in .ssp")
    assert_one_line_error(navloop("export", tmp_path / "m4.ssp", "--maneuver", 4, "--algorithm", "jacobi",
                                  "--ssp", built_ssp), "--algorithm", "the host chooses")
    assert_one_line_error(navloop("export", tmp_path / "m.ssp", "--maneuver", 14, "--ssp", built_ssp), "--maneuver")
