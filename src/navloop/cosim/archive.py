"""Archive writing shared by FMU, SSP and export builds: zip files whose bytes depend on
their content only (fixed entry order, dates and permissions), and the HTML page an FMU or
SSP carries as `documentation/index.html`.
"""
from __future__ import annotations

import html
import io
import zipfile
from pathlib import Path

__all__ = ["FIXED_ZIP_DATE", "readme_html", "write_deterministic_zip"]

#: the date of every zip entry (the earliest a zip can hold): same content, same bytes
FIXED_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


def readme_html(name: str, readme: Path, extra_html: str = "") -> bytes:
    """`readme` (Markdown shown as preformatted text) as an HTML page titled `name`, after
    `extra_html` (trusted HTML written by the build, e.g. the FMU's runtime section).

    Parameters
    ----------
    name : str
        Page title (the FMU or package name).
    readme : Path
        Markdown file; a one-line placeholder is used if it does not exist.
    extra_html : str, optional
        Trusted HTML placed before the text.

    Returns
    -------
    bytes
        The page, UTF-8.
    """
    text = readme.read_text(encoding="utf-8") if readme.exists() else f"{name}: no README"
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(name)}</title></head>"
            f"<body>{extra_html}<pre>{html.escape(text)}</pre></body></html>").encode()


def write_deterministic_zip(target: Path, entries: dict[str, bytes]) -> None:
    """Write `entries` ({archive name: bytes}) to `target` as a deflated zip, names sorted.

    Parameters
    ----------
    target : Path
        Archive to write (overwritten).
    entries : dict of str to bytes
        {archive name: content}; every member gets the fixed date ``FIXED_ZIP_DATE`` and mode 0644,
        so equal entries give byte-identical archives.
    """
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zout:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=FIXED_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zout.writestr(info, entries[name])
    target.write_bytes(buf.getvalue())
