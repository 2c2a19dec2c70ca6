"""Build the FMUs (pythonfmu) and pack the SSP archive.

Every folder `fmus/<Name>/` holds one FMU's sources in the same shape: a thin adapter
`navloop_*_fmu.py` (the pythonfmu script, with a `VARIABLES` interface table), the
plain-Python physics core(s) `navloop_*.py`, and `README.md`.  `build_fmu` bundles the
adapter, the cores and the shared package `navloop_shared` (byte-identical in every FMU)
and then post-processes what pythonfmu wrote, fixing what it cannot do itself
(fmi-ssp-pitfalls.md):

* `unit`, `min` and `max` attributes and `UnitDefinitions` from the VARIABLES table;
* `ModelStructure/InitialUnknowns` listing every output (fmpy validate expects it);
* `needsExecutionTool="false"`;
* a deterministic GUID (a hash of the FMU's content) and no generation time stamp, and
  zip entries in a fixed order with fixed dates: the same sources give the same bytes;
* `documentation/index.html` from the README;
* NavLoop's FMI runtime (navloop/build_runtime.py) as the Linux binary, in place of
  pythonfmu's, which crashes C hosts at exit.
"""
from __future__ import annotations

import hashlib
import html
import importlib.util
import io
import shutil
import sys
import tempfile
import uuid
import zipfile
from dataclasses import dataclass
from pathlib import Path
from xml.etree import ElementTree as ET

from navloop import REPO_ROOT

#: the five subsystems in loop order (seed fig. 6)
FMU_NAMES = ("Aircraft", "IMUErrors", "Compensator", "StrapdownINS", "PursuitGuidance")

#: SI exponents (kg, m, s, A, K, rad) and factor/offset of every unit the FMUs use
UNITS: dict[str, dict[str, float]] = {
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/(s.T)": {"rad": 1, "s": 1, "kg": -1, "A": 1},
    "m": {"m": 1},
    "m2": {"m": 2},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "N": {"kg": 1, "m": 1, "s": -2},
    "Pa": {"kg": 1, "m": -1, "s": -2},
    "T": {"kg": 1, "s": -2, "A": -1},
    "K": {"K": 1},
    "degC": {"K": 1, "offset": 273.15},
    "K/s": {"K": 1, "s": -1},
    "a": {"s": 1, "factor": 31557600.0},
    "1/s": {"s": -1},
    "1/s2": {"s": -2},
    "1/s3": {"s": -3},
}
_FIXED_ZIP_DATE = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class FmuSource:
    name: str
    folder: Path

    @property
    def adapter(self) -> Path:
        scripts = sorted(self.folder.glob("navloop_*_fmu.py"))
        if len(scripts) != 1:
            raise FileNotFoundError(f"{self.folder}: expected one navloop_*_fmu.py adapter, found {len(scripts)}")
        return scripts[0]

    @property
    def cores(self) -> list[Path]:
        return sorted(p for p in self.folder.glob("navloop_*.py") if p != self.adapter)

    def variables(self):
        """The adapter's VARIABLES table (imports the adapter module)."""
        return load_adapter(self.adapter).VARIABLES


def load_adapter(path: Path):
    """Import an adapter script by path, with its folder importable (as pythonfmu does)."""
    folder = str(path.parent)
    if folder not in sys.path:
        sys.path.insert(0, folder)
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def fmu_sources(root: Path = REPO_ROOT, names: tuple[str, ...] = FMU_NAMES) -> list[FmuSource]:
    """The FMU source folders that exist and hold an adapter, in loop order."""
    return [FmuSource(n, root / "fmus" / n) for n in names
            if (root / "fmus" / n).is_dir() and any((root / "fmus" / n).glob("navloop_*_fmu.py"))]


def _unit_definitions(used: set[str]) -> ET.Element:
    defs = ET.Element("UnitDefinitions")
    for name in sorted(used):
        unit = ET.SubElement(defs, "Unit", name=name)
        if name not in UNITS:
            continue  # e.g. noise densities in s^-1/2: FMI 2.0 base units need integer exponents
        spec = dict(UNITS[name])
        attrs = {k: (str(int(v)) if k not in ("factor", "offset") else repr(v)) for k, v in spec.items()}
        ET.SubElement(unit, "BaseUnit", attrs)
    return defs


def patch_model_description(xml_bytes: bytes, variables, content_digest: str) -> bytes:
    """Units, InitialUnknowns, options and a deterministic GUID (see module docstring)."""
    root = ET.fromstring(xml_bytes)
    by_name = {v.name: v for v in variables}
    used: set[str] = set()
    for sv in root.iter("ScalarVariable"):
        var = by_name.get(sv.get("name"))
        real = sv.find("Real")
        if var is None or real is None:
            continue
        for bound in ("min", "max"):
            if getattr(var, bound) is not None:
                real.set(bound, repr(float(getattr(var, bound))))
        if var.unit in ("", "1"):
            continue
        real.set("unit", var.unit)
        used.add(var.unit)
    if used:  # FMI 2.0 order: CoSimulation, UnitDefinitions, TypeDefinitions, LogCategories, ...
        cs_index = [child.tag for child in root].index("CoSimulation")
        root.insert(cs_index + 1, _unit_definitions(used))
    for cs in root.iter("CoSimulation"):
        cs.set("needsExecutionTool", "false")
        cs.set("canHandleVariableCommunicationStepSize", "true")
    structure = root.find("ModelStructure")
    for old in structure.findall("InitialUnknowns"):
        structure.remove(old)
    outputs = structure.find("Outputs")
    if outputs is not None and len(outputs):
        initial = ET.SubElement(structure, "InitialUnknowns")
        for unknown in outputs:
            ET.SubElement(initial, "Unknown", index=unknown.get("index"))
    root.attrib.pop("generationDateAndTime", None)
    root.set("guid", "{%s}" % uuid.uuid5(uuid.NAMESPACE_URL, "navloop:" + content_digest))
    ET.indent(root)
    return ET.tostring(root, encoding="utf-8", xml_declaration=True)


def _readme_html(name: str, readme: Path) -> bytes:
    text = readme.read_text(encoding="utf-8") if readme.exists() else f"{name}: no README"
    return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(name)}</title></head>"
            f"<body><pre>{html.escape(text)}</pre></body></html>").encode()


def build_fmu(src: FmuSource, out_dir: Path) -> Path:
    """Build `out_dir/<Name>.fmu` from `src` and return its path."""
    from pythonfmu.builder import FmuBuilder

    from navloop.build_runtime import install_runtime

    out_dir.mkdir(parents=True, exist_ok=True)
    shared = REPO_ROOT / "navloop_shared"
    with tempfile.TemporaryDirectory(prefix="navloop_build_") as tmp:
        tmp = Path(tmp)
        # copies without __pycache__, so the bundle holds sources only
        shared_copy = tmp / "navloop_shared"
        shutil.copytree(shared, shared_copy, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
        raw = FmuBuilder.build_FMU(src.adapter, dest=tmp / "raw", project_files=[*src.cores, shared_copy],
                                   needsExecutionTool=False)
        with zipfile.ZipFile(raw) as zin:
            entries = {i.filename: zin.read(i.filename) for i in zin.infolist() if not i.is_dir()}
    md = entries.pop("modelDescription.xml")
    install_runtime(entries)  # keeps pythonfmu's binary if it cannot compile (build_all says why)
    entries["documentation/index.html"] = _readme_html(src.name, src.folder / "README.md")
    digest = hashlib.sha256()
    for name in sorted(entries):
        digest.update(name.encode() + b"\0" + entries[name])
    # the raw description carries pythonfmu's uuid1 and a time stamp: hash it without them
    md_root = ET.fromstring(md)
    md_root.attrib.pop("guid", None)
    md_root.attrib.pop("generationDateAndTime", None)
    digest.update(ET.tostring(md_root))
    entries["modelDescription.xml"] = patch_model_description(md, src.variables(), digest.hexdigest())
    target = out_dir / f"{src.name}.fmu"
    write_deterministic_zip(target, entries)
    return target


def write_deterministic_zip(target: Path, entries: dict[str, bytes]) -> None:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zout:
        for name in sorted(entries):
            info = zipfile.ZipInfo(name, date_time=_FIXED_ZIP_DATE)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            zout.writestr(info, entries[name])
    target.write_bytes(buf.getvalue())


def pack_ssp(fmu_paths: list[Path], target: Path, ssp_dir: Path = REPO_ROOT / "ssp") -> Path:
    """Pack `ssp/` (SSDs at the root, parameter sets) and the FMUs under resources/."""
    entries: dict[str, bytes] = {}
    for ssd in sorted(ssp_dir.glob("*.ssd")):
        entries[ssd.name] = ssd.read_bytes()
    for ssv in sorted(ssp_dir.rglob("*.ssv")):
        entries["resources/" + ssv.relative_to(ssp_dir).as_posix()] = ssv.read_bytes()
    for fmu in fmu_paths:
        entries[f"resources/{fmu.name}"] = fmu.read_bytes()
    readme = ssp_dir / "README.md"
    if readme.exists():
        entries["documentation/index.html"] = _readme_html("NavLoop SSP", readme)
    target.parent.mkdir(parents=True, exist_ok=True)
    write_deterministic_zip(target, entries)
    return target


def build_all(out_dir: Path = REPO_ROOT / "build", names: tuple[str, ...] = FMU_NAMES, progress=None) -> dict:
    """Build every FMU into `out_dir/fmus/` and pack `out_dir/NavLoop.ssp`."""
    fmus = []
    for src in fmu_sources(names=names):
        fmus.append(build_fmu(src, out_dir / "fmus"))
        if progress:
            progress(src.name)
    ssp = pack_ssp(fmus, out_dir / "NavLoop.ssp")
    out = {"fmus": [str(p) for p in fmus], "ssp": str(ssp)}
    from navloop.build_runtime import runtime_skipped

    if (skipped := runtime_skipped()) is not None:
        out["runtime_skipped"] = skipped
    if "Compensator" in names:  # the C stand-in for a vendor FMU (vendor/CCompensator)
        from navloop.build_c import build_c_compensator
        from navloop.errors import InputError

        try:
            out["vendor"] = [str(build_c_compensator(out_dir / "fmus" / "Compensator.fmu", out_dir / "vendor"))]
        except InputError as exc:
            out["vendor_skipped"] = str(exc)
    return out


def interface_markdown(variables) -> str:
    """The README interface table of an FMU from its VARIABLES rows."""
    rows = ["| name | causality | unit | meaning | seed eq. |", "|---|---|---|---|---|"]
    for v in variables:
        rows.append(f"| `{v.name}` | {v.causality} | {v.unit} | {v.description} | "
                    f"{('(' + v.seed_eq + ')') if v.seed_eq else ''} |")
    return "\n".join(rows) + "\n"


def refresh_readme_tables(names: tuple[str, ...] = FMU_NAMES) -> None:
    """Rewrite the '## Interface' section of each FMU README from its VARIABLES."""
    for src in fmu_sources(names=names):
        readme = src.folder / "README.md"
        text = readme.read_text(encoding="utf-8")
        head = text.split("## Interface")[0].rstrip() + "\n\n## Interface\n\n"
        readme.write_text(head + interface_markdown(src.variables()), encoding="utf-8")
