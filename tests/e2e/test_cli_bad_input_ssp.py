"""Bad input: one clear line naming the file or element, exit status 2, no traceback."""
import shutil
import subprocess
import sys
import zipfile


def navloop(*args):
    return subprocess.run([sys.executable, "-m", "navloop.cli", *map(str, args)], capture_output=True, text=True,
                          timeout=300)


def assert_one_line_error(proc, *needles):
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1, proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def _copy_ssp(built_ssp, tmp_path):
    target = tmp_path / "NavLoop.ssp"
    shutil.copy(built_ssp, target)
    return target


def _rewrite(ssp, member, data):
    with zipfile.ZipFile(ssp) as z:
        entries = {n: z.read(n) for n in z.namelist()}
    if data is None:
        entries.pop(member)
    else:
        entries[member] = data
    with zipfile.ZipFile(ssp, "w") as z:
        for n, d in entries.items():
            z.writestr(n, d)


def test_unknown_maneuver(built_ssp):
    assert_one_line_error(navloop("run", "--maneuver", 13, "--variant", "truth-navigation"), "--maneuver", "13")


def test_missing_fmu(built_ssp, tmp_path):
    ssp = _copy_ssp(built_ssp, tmp_path)
    _rewrite(ssp, "resources/Aircraft.fmu", None)
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "resources/Aircraft.fmu", "missing")


def test_corrupt_fmu(built_ssp, tmp_path):
    ssp = _copy_ssp(built_ssp, tmp_path)
    _rewrite(ssp, "resources/PursuitGuidance.fmu", b"this is not a zip")
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "PursuitGuidance.fmu", "zip")


def test_malformed_ssd(built_ssp, tmp_path):
    ssp = _copy_ssp(built_ssp, tmp_path)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("truth-navigation.ssd").decode()
    _rewrite(ssp, "truth-navigation.ssd", text.replace('kind="input"', 'kind="sideways"', 1).encode())
    assert_one_line_error(navloop("run", "--maneuver", 1, "--variant", "truth-navigation", "--ssp", ssp),
                          "truth-navigation.ssd", "not valid SSP 1.0")


def test_malformed_ssv(built_ssp, tmp_path):
    ssp = _copy_ssp(built_ssp, tmp_path)
    with zipfile.ZipFile(ssp) as z:
        text = z.read("resources/parameters/maneuver_01.ssv").decode()
    _rewrite(ssp, "resources/parameters/maneuver_01.ssv", text.replace('value="', 'value="x', 1).encode())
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
