"""Fixtures for hosting the built FMUs outside NavLoop's master: the C host (tests/interop/c_host.c,
compiled here with the system compiler against fmpy's FMI 2.0 headers), the FMUs unpacked, and
the environment a C host needs for a Python FMU (libpython preloaded, the packages on PYTHONPATH).

NAVLOOP_C_HOST_BINARY=<path of an FMU binary> puts that binary into every unpacked FMU instead of
the built one: with pythonfmu 0.7.0's (…/site-packages/pythonfmu/resources/binaries/linux64/
libpythonfmu-export.so) the exit-code tests fail, which is what issue 13 reported."""
from __future__ import annotations

import os
import shutil
import subprocess
import sysconfig
import zipfile
from pathlib import Path

import pytest

from navloop.authoring.build import FMU_NAMES

HERE = Path(__file__).parent


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> Path:
    import fmpy

    compiler = shutil.which("gcc") or shutil.which("cc")
    if compiler is None:
        pytest.skip("no C compiler (gcc or cc) on PATH")
    exe = tmp_path_factory.mktemp("c_host") / "c_host"
    subprocess.run([compiler, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror",
                    f"-I{Path(fmpy.__file__).parent / 'c-code'}", str(HERE / "c_host.c"), "-o", str(exe), "-ldl"],
                   check=True, capture_output=True, text=True)
    return exe


@pytest.fixture(scope="session")
def c_host_env() -> dict[str, str]:
    """The environment of a C host running Python FMUs: LD_PRELOAD=<libpython3.11.so>,
    PYTHONPATH=<this interpreter's site-packages> (README, "Using the FMUs elsewhere")."""
    libpython = Path(sysconfig.get_config_var("LIBDIR")) / sysconfig.get_config_var("LDLIBRARY")
    if not libpython.is_file() or not sysconfig.get_config_var("Py_ENABLE_SHARED"):
        pytest.skip(f"this Python has no shared libpython ({libpython})")
    env = dict(os.environ)
    env["LD_PRELOAD"] = str(libpython)
    env["PYTHONPATH"] = sysconfig.get_paths()["purelib"]
    return env


@pytest.fixture(scope="session")
def unpacked_fmus(built_fmus, tmp_path_factory) -> dict[str, Path]:
    """{name: folder} of the five built FMUs, unpacked (with NAVLOOP_C_HOST_BINARY swapped in)."""
    root = tmp_path_factory.mktemp("unpacked")
    swap = os.environ.get("NAVLOOP_C_HOST_BINARY")
    out = {}
    for name in FMU_NAMES:
        folder = root / name
        with zipfile.ZipFile(built_fmus[name]) as z:
            z.extractall(folder)
        if swap:
            shutil.copyfile(swap, folder / "binaries" / "linux64" / f"{name}.so")
        out[name] = folder
    return out
