"""The SSP sources: valid SSP 1.0, libcosim's dialect, connectors that exist in the FMUs."""
import zipfile
from pathlib import Path

from repo_paths import REPO_ROOT

SSP_DIR = REPO_ROOT / "ssp"
SSDS = sorted(SSP_DIR.glob("*.ssd"))


def _zip(path: Path, members: dict[str, bytes]) -> Path:
    with zipfile.ZipFile(path, "w") as z:
        for name, data in members.items():
            z.writestr(name, data)
    return path


def test_fmpy_reads_the_packed_ssp(built_ssp):
    from fmpy.ssp.ssd import read_ssd as fmpy_read_ssd

    ssd = fmpy_read_ssd(str(built_ssp))
    assert ssd.version == "1.0" and len(ssd.system.elements) == 5
