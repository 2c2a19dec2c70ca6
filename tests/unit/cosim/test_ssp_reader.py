"""The SSP sources: valid SSP 1.0, libcosim's dialect, connectors that exist in the FMUs."""

import pytest

from cli_helpers import write_zip as _zip
from navloop.cosim.ssp import NS, SspPackage, parse_xml, read_ssd, safe_extract
from navloop.errors import InputError

from repo_paths import REPO_ROOT

SSP_DIR = REPO_ROOT / "ssp"
SSDS = sorted(SSP_DIR.glob("*.ssd"))



def test_zip_slip_is_refused(tmp_path):
    bad = _zip(tmp_path / "evil.ssp", {"SystemStructure.ssd": b"<x/>", "../../escape.txt": b"owned"})
    with pytest.raises(InputError, match="zip-slip"):
        safe_extract(bad, tmp_path / "out")
    assert not (tmp_path / "escape.txt").exists()


def test_xxe_is_refused(tmp_path):
    secret = tmp_path / "secret.txt"
    secret.write_text("TOP SECRET")
    xxe = (f'<?xml version="1.0"?><!DOCTYPE x [<!ENTITY e SYSTEM "file://{secret}">]>'
           f'<ssd:SystemStructureDescription xmlns:ssd="{NS["ssd"]}" version="1.0" name="&e;"/>').encode()
    with pytest.raises(InputError, match="unsafe XML"):
        parse_xml(xxe, "evil.ssd", "SystemStructureDescription.xsd")


def test_malformed_ssd_names_the_file(tmp_path):
    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "SystemStructure.ssd").write_text("<ssd:SystemStructureDescription")
    with pytest.raises(InputError, match="SystemStructure.ssd.*malformed XML"):
        read_ssd(SspPackage(pkg))
