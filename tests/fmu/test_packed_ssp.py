"""The SSP sources: valid SSP 1.0, libcosim's dialect, connectors that exist in the FMUs."""

from repo_paths import REPO_ROOT

SSP_DIR = REPO_ROOT / "ssp"
SSDS = sorted(SSP_DIR.glob("*.ssd"))



def test_fmpy_reads_the_packed_ssp(built_ssp):
    from fmpy.ssp.ssd import read_ssd as fmpy_read_ssd

    ssd = fmpy_read_ssd(str(built_ssp))
    assert ssd.version == "1.0" and len(ssd.system.elements) == 5
