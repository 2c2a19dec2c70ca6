"""navloop build compiles each FMU's kernel (Aircraft, IMUErrors, Compensator) reproducibly into the FMU's resources, and
without a C compiler leaves it out in one line (the FMU then runs its Python physics)."""
import shutil

import pytest

from navloop.authoring import build_kernel


def test_the_aircraft_kernel_is_reproducible_and_an_fmu_without_one_gets_none(tmp_path):
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    a = build_kernel.compile_kernel(tmp_path / "a.so").read_bytes()
    assert a == build_kernel.compile_kernel(tmp_path / "b.so").read_bytes()
    entries: dict[str, bytes] = {}
    assert build_kernel.install_kernel("Aircraft", entries) is None
    assert list(entries) == ["resources/libnavloop_aircraft_kernel.so"] and entries[
        "resources/libnavloop_aircraft_kernel.so"] == a
    other: dict[str, bytes] = {}
    assert build_kernel.install_kernel("NoKernel", other) is None and other == {}


@pytest.mark.parametrize("name, file_name", [("IMUErrors", "libnavloop_imu_errors_kernel.so"),
                                             ("Compensator", "libnavloop_compensator_kernel.so")])
def test_the_sensor_kernels_are_reproducible_and_installed(tmp_path, name, file_name):
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    source, installed_as = build_kernel.KERNELS[name]
    a = build_kernel.compile_kernel(tmp_path / "a.so", source).read_bytes()
    assert a == build_kernel.compile_kernel(tmp_path / "b.so", source).read_bytes()
    entries: dict[str, bytes] = {}
    assert build_kernel.install_kernel(name, entries) is None
    assert entries == {f"resources/{file_name}": a} and installed_as == file_name


def test_no_compiler_means_no_kernel_in_one_line(monkeypatch):
    monkeypatch.setattr(shutil, "which", lambda name: None)
    build_kernel.kernel_binary.cache_clear()
    try:
        entries = {"resources/slavemodule.txt": b"x"}
        assert build_kernel.install_kernel("Aircraft", entries) == "no C compiler (gcc or cc) on PATH"
        assert list(entries) == ["resources/slavemodule.txt"]
    finally:
        build_kernel.kernel_binary.cache_clear()


def test_a_compile_error_is_one_line(tmp_path):
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    bad = tmp_path / "broken.c"
    bad.write_text("int f(void) { return }\n")
    with pytest.raises(build_kernel.KernelUnavailable, match=r"^broken\.c: .*error") as exc:
        build_kernel.compile_kernel(tmp_path / "x.so", bad)
    assert "\n" not in str(exc.value)


def test_the_guidance_kernel_is_reproducible_and_goes_into_its_fmu(tmp_path):
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    source, file_name = build_kernel.KERNELS["PursuitGuidance"]
    assert source.name == "navloop_guidance_kernel.c" and file_name == "libnavloop_guidance_kernel.so"
    a = build_kernel.compile_kernel(tmp_path / "a.so", source).read_bytes()
    assert a == build_kernel.compile_kernel(tmp_path / "b.so", source).read_bytes()
    assert a != build_kernel.kernel_binary()  # not the Aircraft's
    entries: dict[str, bytes] = {}
    assert build_kernel.install_kernel("PursuitGuidance", entries) is None
    assert entries == {"resources/libnavloop_guidance_kernel.so": a}


def test_the_strapdown_ins_has_its_own_kernel_reproducibly(tmp_path):
    if shutil.which("gcc") is None and shutil.which("cc") is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    source, file_name = build_kernel.KERNELS["StrapdownINS"]
    assert source.name == "navloop_ins_kernel.c" and file_name == "libnavloop_ins_kernel.so"
    a = build_kernel.compile_kernel(tmp_path / "a.so", source).read_bytes()
    assert a == build_kernel.compile_kernel(tmp_path / "b.so", source).read_bytes()
    assert a != build_kernel.kernel_binary(build_kernel.KERNEL_SOURCE)  # not the Aircraft's
    entries: dict[str, bytes] = {}
    assert build_kernel.install_kernel("StrapdownINS", entries) is None
    assert entries == {f"resources/{file_name}": a}
