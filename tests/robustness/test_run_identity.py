"""Run identity is a content hash (issue 12, item 1): a cache that knows what it caches."""
import shutil

import pytest

from navloop.cosim.ssp import read_ssv, write_ssv
from navloop.study.campaign import run_campaign
from navloop.study.identity import code_version, identity_fields, run_identity
from navloop.study.runs import RunSpec

SHORT = (("PursuitGuidance.duration_s", 20.0),)


@pytest.fixture
def fake_ssp(tmp_path):
    p = tmp_path / "a.ssp"
    p.write_bytes(b"PK not really an archive, only its bytes matter for the key")
    return p


def _cal(path, value):
    return write_ssv(path, {"Compensator.accel_x_zero_offset_m_s2": value}, name="cal")


def test_edited_calibration_file_changes_the_key(tmp_path, fake_ssp):
    cal = _cal(tmp_path / "est.ssv", 0.01)
    spec = RunSpec(4, calibration=str(cal))
    before = run_identity(spec, fake_ssp)
    _cal(cal, 0.02)
    assert run_identity(spec, fake_ssp) != before


def test_same_name_calibration_in_another_folder_differs(tmp_path, fake_ssp):
    (tmp_path / "x").mkdir()
    (tmp_path / "y").mkdir()
    a, b = _cal(tmp_path / "x" / "est.ssv", 0.01), _cal(tmp_path / "y" / "est.ssv", 0.03)
    assert run_identity(RunSpec(4, calibration=str(a)), fake_ssp) != run_identity(RunSpec(4, calibration=str(b)),
                                                                                   fake_ssp)
    # same content in another folder: same run, same key
    c = tmp_path / "y" / "copy.ssv"
    shutil.copy(a, c)
    assert run_identity(RunSpec(4, calibration=str(a)), fake_ssp) == run_identity(RunSpec(4, calibration=str(c)),
                                                                                   fake_ssp)


def test_different_ssp_differs(tmp_path, fake_ssp):
    other = tmp_path / "b.ssp"
    other.write_bytes(fake_ssp.read_bytes() + b"\0")
    assert run_identity(RunSpec(4), fake_ssp) != run_identity(RunSpec(4), other)


def test_overrides_at_full_precision(fake_ssp):
    a = RunSpec(4, overrides=(("PursuitGuidance.longitudeT_rad", 0.63355452),))
    b = RunSpec(4, overrides=(("PursuitGuidance.longitudeT_rad", 0.63355498),))
    assert run_identity(a, fake_ssp) != run_identity(b, fake_ssp)
    assert run_identity(RunSpec(4, step_s=0.1), fake_ssp) != run_identity(RunSpec(4, step_s=0.1000001), fake_ssp)
    assert run_identity(RunSpec(4, lead_time_s=20.0), fake_ssp) != run_identity(RunSpec(4, lead_time_s=20.0000001),
                                                                                 fake_ssp)


def test_every_field_counts(fake_ssp):
    base = RunSpec(4)
    variants = [RunSpec(5), RunSpec(4, mode="gyro"), RunSpec(4, variant="truth-navigation", mode=None),
                RunSpec(4, seed=1), RunSpec(4, seed=2), RunSpec(4, algorithm="jacobi"), RunSpec(4, lead_time_s=20.0)]
    keys = {run_identity(s, fake_ssp) for s in [base, *variants]}
    assert len(keys) == 1 + len(variants)
    assert identity_fields(base, fake_ssp)["code_version"] == code_version()
    assert code_version().startswith("0.")


def test_seven_overrides_give_a_short_file_name(fake_ssp):
    spec = RunSpec(4, overrides=tuple((f"PursuitGuidance.x{i}_with_a_long_name_rad", 0.1 + i / 7) for i in range(7)))
    assert len(run_identity(spec, fake_ssp)) == 64
    assert len(spec.label) > 255  # the old name-based key would not fit in a file name


@pytest.mark.slow
def test_campaign_reruns_after_the_calibration_file_changes(built_ssp, tmp_path):
    cal = tmp_path / "est.ssv"
    shutil.copy(built_ssp.parent.parent / "ssp" / "calibration" / "estimates.ssv", cal)
    spec = RunSpec(4, mode="accel", calibration=str(cal), overrides=SHORT)
    first = run_campaign([spec], built_ssp, tmp_path / "out", workers=1, progress=False)
    again = run_campaign([spec], built_ssp, tmp_path / "out", workers=1, progress=False)
    assert again.reused == 1 and again[0]["terminal_error_m"] == first[0]["terminal_error_m"]
    values = {p.name: p.value for p in read_ssv(cal)}
    values["Compensator.accel_x_zero_offset_m_s2"] = values.get("Compensator.accel_x_zero_offset_m_s2", 0.0) + 0.05
    write_ssv(cal, values, name="edited")
    edited = run_campaign([spec], built_ssp, tmp_path / "out", workers=1, progress=False)
    assert edited.reused == 0
    assert edited[0]["terminal_error_m"] != first[0]["terminal_error_m"]
    assert edited[0]["spec"]["calibration"] == str(cal) and edited[0]["identity"]["calibration_sha256"]


def test_the_code_version_covers_what_a_run_executes_and_only_that(tmp_path):
    """Edits of the layers a run cannot import (calibration, analysis, flight, cli, authoring)
    keep the cache; edits of the study or cosim code (Python, the master's C loop, data), of
    navloop's own modules or of navloop_models change the code version."""
    from navloop.study.identity import source_digest

    files = {"navloop/__init__.py": "", "navloop/errors.py": "e", "navloop/cosim/loop.py": "l",
             "navloop/cosim/navloop_master_kernel.c": "c", "navloop/study/runs.py": "r",
             "navloop/study/data/seed_tables.json": "{}", "navloop/calibration/discover.py": "d",
             "navloop/analysis/a.py": "a", "navloop/flight/f.py": "f", "navloop/cli/main.py": "m",
             "navloop/authoring/sources/runtime/x.c": "x", "navloop_models/__init__.py": "",
             "navloop_models/guidance.py": "g"}
    for rel, text in files.items():
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / rel).write_text(text)
    roots = {"navloop": tmp_path / "navloop", "navloop_models": tmp_path / "navloop_models"}
    base = source_digest(roots)
    for rel in files:
        (tmp_path / rel).write_text(files[rel] + "# edited")
        changed = source_digest(roots) != base
        (tmp_path / rel).write_text(files[rel])
        runs_it = not rel.startswith(("navloop/calibration/", "navloop/analysis/", "navloop/flight/",
                                      "navloop/cli/", "navloop/authoring/"))
        assert changed == runs_it, rel
    (tmp_path / "navloop/cosim/__pycache__").mkdir()
    (tmp_path / "navloop/cosim/__pycache__/loop.cpython-311.pyc").write_bytes(b"\0")
    assert source_digest(roots) == base  # bytecode is not source
