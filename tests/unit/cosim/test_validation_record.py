"""XSD validation once per document: `parse_xml` records what it validated (by the SHA-256 of
the bytes and the schema), a campaign's parent passes that record to its runs, and anything not
in the record is validated as before."""
import hashlib

import pytest

from navloop.cosim import ssp
from navloop.errors import InputError

from repo_paths import REPO_ROOT

SSV_XSD = "SystemStructureParameterValues.xsd"
VALID = (REPO_ROOT / "ssp" / "calibration" / "estimates.ssv").read_bytes()
# the same set with an element the XSD does not allow
INVALID = VALID.replace(b"</ssv:Parameters>", b"<ssv:Bogus/></ssv:Parameters>", 1)


@pytest.fixture(autouse=True)
def _empty_record(monkeypatch):
    monkeypatch.setattr(ssp, "_validated", set())


def _counting_validator(monkeypatch):
    calls = []
    real = ssp.load_schema

    def counting(name):
        calls.append(name)
        return real(name)
    monkeypatch.setattr(ssp, "load_schema", counting)
    return calls


def test_the_fixture_documents_are_what_they_claim():
    assert INVALID != VALID
    ssp.parse_xml(VALID, "estimates.ssv", SSV_XSD)
    with pytest.raises(InputError, match="not valid SSP 1.0"):
        ssp.parse_xml(INVALID, "bogus.ssv", SSV_XSD)


def test_a_valid_document_is_validated_once_and_parsed_every_time(monkeypatch):
    calls = _counting_validator(monkeypatch)
    first = ssp.parse_xml(VALID, "estimates.ssv", SSV_XSD)
    second = ssp.parse_xml(VALID, "estimates.ssv", SSV_XSD)
    assert calls == [SSV_XSD]
    assert second is not first and ssp.ET.tostring(second) == ssp.ET.tostring(first)
    assert (SSV_XSD, hashlib.sha256(VALID).hexdigest()) in ssp.validated_documents()


def test_an_invalid_document_is_never_recorded(monkeypatch):
    calls = _counting_validator(monkeypatch)
    for _ in range(2):
        with pytest.raises(InputError, match="not valid SSP 1.0"):
            ssp.parse_xml(INVALID, "bogus.ssv", SSV_XSD)
    assert calls == [SSV_XSD, SSV_XSD]
    assert ssp.validated_documents() == frozenset()


def test_the_record_is_per_schema(monkeypatch):
    ssp.parse_xml(VALID, "estimates.ssv", SSV_XSD)
    with pytest.raises(InputError, match="not valid SSP 1.0"):  # a parameter set is no SSD
        ssp.parse_xml(VALID, "estimates.ssv", "SystemStructureDescription.xsd")


def test_a_trusted_record_skips_exactly_those_bytes(monkeypatch):
    ssp.trust_validated([(SSV_XSD, hashlib.sha256(VALID).hexdigest())])
    calls = _counting_validator(monkeypatch)
    ssp.parse_xml(VALID, "estimates.ssv", SSV_XSD)
    assert calls == []
    with pytest.raises(InputError, match="not valid SSP 1.0"):  # other bytes: validated, refused
        ssp.parse_xml(INVALID, "bogus.ssv", SSV_XSD)
    assert calls == [SSV_XSD]


def test_unsafe_xml_is_refused_even_when_its_digest_is_trusted():
    xxe = (b'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e "boom">]>'
           b'<ssv:ParameterSet xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues" '
           b'version="1.0" name="&e;"/>')
    ssp.trust_validated([(SSV_XSD, hashlib.sha256(xxe).hexdigest())])
    with pytest.raises(InputError, match="unsafe XML"):
        ssp.parse_xml(xxe, "evil.ssv", SSV_XSD)


def test_a_campaigns_record_covers_what_its_runs_read(tmp_path):
    """`validated_inputs` validates the SSD and every parameter set of the specs, including a
    user's --calibration file; a changed calibration file is then not in the record."""
    from navloop.study.campaign import validated_inputs
    from navloop.study.runs import DEFAULT_SSP, RunSpec

    ssp_path = REPO_ROOT / DEFAULT_SSP
    if not ssp_path.is_file():
        pytest.skip("no built SSP (make build)")
    cal = tmp_path / "cal.ssv"
    cal.write_bytes(VALID)
    record = validated_inputs([RunSpec(3, "gyro", calibration=str(cal)), RunSpec(7, "both")], ssp_path)
    assert (SSV_XSD, hashlib.sha256(VALID).hexdigest()) in record
    schemas = {schema for schema, _ in record}
    assert schemas == {SSV_XSD, "SystemStructureDescription.xsd"}
    with ssp.SspPackage(ssp_path) as package:
        ssd = package.ssd_path(None).read_bytes()
        maneuver = package.resource("resources/parameters/maneuver_07.ssv").read_bytes()
        mode = package.resource("resources/modes/gyro.ssv").read_bytes()
    for schema, data in (("SystemStructureDescription.xsd", ssd), (SSV_XSD, maneuver), (SSV_XSD, mode)):
        assert (schema, hashlib.sha256(data).hexdigest()) in record
    assert (SSV_XSD, hashlib.sha256(INVALID).hexdigest()) not in record
