"""A vendor FMU swapped in through the SSP: the C Compensator (vendor/CCompensator)."""
import zipfile

import pytest

from navloop.cli import main
from navloop.study.runs import RunSpec, run

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def c_fmu(built_ssp):
    from navloop.authoring.build_c import build_c_compensator

    path = built_ssp.parent / "vendor" / "CCompensator.fmu"
    if not path.exists():
        build_c_compensator(built_ssp.parent / "fmus" / "Compensator.fmu", path.parent)
    return path


def test_c_fmu_is_valid(c_fmu):
    from fmpy.validation import validate_fmu

    assert validate_fmu(str(c_fmu)) == []
    with zipfile.ZipFile(c_fmu) as z:
        assert "binaries/linux64/CCompensator.so" in z.namelist() and "sources/compensator.c" in z.namelist()


def test_swapped_in_c_compensator_gives_the_same_run(built_ssp, c_fmu, tmp_path):
    swapped = tmp_path / "swapped.ssp"
    assert main(["swap", str(swapped), "--component", "Compensator", "--fmu", str(c_fmu), "--ssp", str(built_ssp)]) == 0
    for spec in (RunSpec(4, mode="both"), RunSpec(11, mode="gyro", seed=2)):
        python, _ = run(spec, built_ssp, keep_frame=False)
        c, _ = run(spec, swapped, keep_frame=False)
        assert c.status == python.status == "ok"
        assert c.terminal_error_m == python.terminal_error_m     # operation for operation: bit-identical


def test_swap_refuses_an_fmu_that_does_not_fit(built_ssp, c_fmu, tmp_path, capsys):
    assert main(["swap", str(tmp_path / "x.ssp"), "--component", "Aircraft", "--fmu", str(c_fmu),
                 "--ssp", str(built_ssp)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    # one line listing every mismatch (navloop.cosim.fmu.interface_problems), not just the first
    assert len(err) == 1 and "Connector 'thrust_cmd_N': the FMU CCompensator.fmu has no such variable" in err[0]
    assert "parameter 'bank0_rad'" in err[0] and err[0].count(";") >= 2
    hostile = tmp_path / "hostile.fmu"
    with zipfile.ZipFile(c_fmu) as zin, zipfile.ZipFile(hostile, "w") as zout:
        for name in zin.namelist():
            data = zin.read(name)
            if name == "modelDescription.xml":
                data = data.replace(b"?>", b'?><!DOCTYPE x [<!ENTITY e SYSTEM "file:///etc/passwd">]>', 1)
            zout.writestr(name, data)
    assert main(["swap", str(tmp_path / "y.ssp"), "--component", "Compensator", "--fmu", str(hostile),
                 "--ssp", str(built_ssp)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "refused unsafe XML" in err[0]


def test_libcosim_runs_the_ssp_with_the_c_compensator(built_ssp, c_fmu, tmp_path):
    """The swapped SSP in a third-party host: libcosim loads the C FMU next to the Python ones
    and lands where our Jacobi master does with it (0.37 m after 600 s, as with the Python FMU)."""
    pytest.importorskip("libcosimpy")
    from test_libcosim import libcosim_minus_ours

    swapped = tmp_path / "swapped.ssp"
    assert main(["swap", str(swapped), "--component", "Compensator", "--fmu", str(c_fmu), "--ssp", str(built_ssp)]) == 0
    ours, _ = run(RunSpec(1, mode="both", algorithm="jacobi"), swapped, keep_frame=False)
    horizontal_m, vertical_m = libcosim_minus_ours(swapped, ours)
    assert horizontal_m < 2.0 and vertical_m < 0.1
