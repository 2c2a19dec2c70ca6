"""A campaign's runs load their FMUs from one shared unpacked set (navloop.cosim.fmu_set,
issue 14): a run that does gives the fresh run's results bit for bit, and a set made from
other archives is not used."""
import functools
import math

import pytest

from navloop.cosim.isolation import run_one
from navloop.study.campaign import shared_fmus
from navloop.study.runs import RunSpec, isolated_context, run, run_in_child

SHORT = (("PursuitGuidance.duration_s", 40.0),)


def _run_counting_unpacks(spec, ssp, unpacked, beacon=None):
    """run_in_child, counting the FMUs and archives this process unpacked itself."""
    from navloop.cosim import loading
    from navloop.cosim import ssp as ssp_module

    calls = []

    def counting(real):
        def call(*args, **kwargs):
            calls.append(args[0])
            return real(*args, **kwargs)
        return call

    loading.unpack_fmu = counting(loading.unpack_fmu)
    ssp_module.safe_extract = counting(ssp_module.safe_extract)
    outcome, frame = run_in_child(spec, ssp, 1.0, False, True, beacon=beacon, unpacked=unpacked)
    return outcome, frame, len(calls)


@pytest.mark.slow
def test_a_run_from_the_shared_set_equals_a_fresh_run(built_ssp):
    spec = RunSpec(4, mode="both", seed=3, overrides=SHORT)
    fresh, fresh_frame = run(spec, built_ssp)
    fmus = shared_fmus([spec], built_ssp)
    assert fmus is not None and len(fmus.entries) == 5 and len(fmus.packages) == 1
    try:
        shared, shared_frame, unpacked_here = run_one(
            functools.partial(_run_counting_unpacks, spec, str(built_ssp), fmus), (), 300.0, isolated_context())
    finally:
        fmus.cleanup()
    assert unpacked_here == 0  # every FMU, and the SSP's own files, came from the shared set
    assert shared.status == fresh.status == "ok"
    assert math.isfinite(shared.terminal_error_m)
    assert shared.terminal_error_m == fresh.terminal_error_m
    assert shared.final_state == fresh.final_state
    assert shared_frame.equals(fresh_frame)
    assert not fmus.directory.exists()


def test_a_set_of_other_archives_is_not_used(built_fmus, built_ssp, tmp_path):
    from navloop.cosim.fmu_set import UnpackedFmus
    from navloop.cosim.ssp import SspPackage

    fmus = UnpackedFmus()
    try:
        fmus.add_archive(built_ssp)
        with SspPackage(built_ssp, unpacked=fmus) as package:
            assert package.root == fmus.package_root(built_ssp) and package.path == built_ssp
        other_ssp = tmp_path / "NavLoop.ssp"
        other_ssp.write_bytes(built_ssp.read_bytes() + b"\0")
        assert fmus.package_root(other_ssp) is None
        with SspPackage(other_ssp, unpacked=fmus) as package:
            assert package.root != fmus.package_root(built_ssp)
        assert fmus.package_root(built_ssp).is_dir()  # a package's close leaves the shared folder
        fmus.add(built_fmus["Aircraft"], "Aircraft.fmu")
        assert fmus.lookup(built_fmus["Aircraft"]) is not None
        other = tmp_path / "Aircraft.fmu"
        other.write_bytes(built_fmus["Aircraft"].read_bytes() + b"\0")  # one byte more: another archive
        assert fmus.lookup(other) is None
        assert fmus.lookup(built_fmus["Compensator"]) is None
    finally:
        fmus.cleanup()
