"""Bad input: one clear line naming the file or element, exit status 2, no traceback."""
import shutil
import subprocess
import sys
import zipfile

import pytest

from navloop.cli import main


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


def test_bad_cli_argument_types():
    assert_one_line_error(navloop("run", "--maneuver", "four"), "--maneuver")
    assert_one_line_error(navloop("campaign", "--maneuvers", "1-x"), "--maneuvers")


def test_missing_ssp(tmp_path):
    assert_one_line_error(navloop("run", "--maneuver", 1, "--ssp", tmp_path / "none.ssp"), "none.ssp")


def test_help_teaches(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["run", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    assert "terminal error" in out and "--maneuver" in out and "Example" in out


@pytest.mark.parametrize("value", ["0.25", "0", "-1", "nan"])
def test_record_step_must_be_a_multiple_of_the_step(value, capsys):
    assert main(["run", "--maneuver", "4", "--record-step", value]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("navloop: error: --record-step:") and "\n" not in err
