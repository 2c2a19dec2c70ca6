"""What an FMU or an SSP offers, read through the hardened readers (no simulation).

`describe_fmu`: the interface table of an FMI 2.0 Co-Simulation FMU (unpacked by
`safe_extract`, modelDescription.xml parsed with defusedxml first, then fmpy's validating
reader: `navloop.cosim.master.unpack_fmu`).  `describe_ssp`: per system variant, the
components, connections and component-level parameter bindings; and every parameter set
(.ssv) of the archive with its name, size and where it is bound (XSD-validated readers of
`navloop.cosim.ssp`).
"""
from __future__ import annotations

import tempfile
from pathlib import Path

from navloop.cosim.ssp import SspPackage, parse_xml, read_ssd, read_ssv
from navloop.errors import InputError

__all__ = ["describe_fmu", "describe_ssp"]


def describe_fmu(path: Path | str) -> dict:
    """The interface table of an FMI 2.0 Co-Simulation FMU, unpacked into a temporary folder.

    Parameters
    ----------
    path : Path or str
        The ``.fmu`` file.

    Returns
    -------
    dict
        ``fmu``, ``model_name``, ``fmi_version``, ``guid``, ``description``, ``generation_tool``,
        ``model_identifier``, ``needs_execution_tool``, ``default_experiment`` (start, stop, step in
        s, or None) and ``variables`` (one dict per ScalarVariable: name, causality, variability,
        type, unit, start, description).

    Raises
    ------
    InputError
        No such file, or `unpack_fmu` refuses it.
    """
    from navloop.cosim.fmu import unpack_fmu

    path = Path(path)
    if not path.is_file():
        raise InputError(str(path), "no such FMU")
    with tempfile.TemporaryDirectory(prefix="navloop_describe_") as tmp:
        md = unpack_fmu(path, Path(tmp), str(path))
    exp = md.defaultExperiment
    return {
        "fmu": str(path), "model_name": md.modelName, "fmi_version": md.fmiVersion, "guid": md.guid,
        "description": md.description, "generation_tool": md.generationTool,
        "model_identifier": md.coSimulation.modelIdentifier,
        "needs_execution_tool": bool(md.coSimulation.needsExecutionTool),
        "default_experiment": None if exp is None else {
            "start_time_s": _num(exp.startTime), "stop_time_s": _num(exp.stopTime), "step_s": _num(exp.stepSize)},
        "variables": [{"name": v.name, "causality": v.causality, "variability": v.variability, "type": v.type,
                       "unit": v.unit or "", "start": v.start, "description": v.description or ""}
                      for v in md.modelVariables],
    }


def _num(text):
    return None if text is None else float(text)


def _key(source: str) -> str:
    """A resource path as in an archive or a source directory (`resources/x` may stand at `x`)."""
    return source[len("resources/"):] if source.startswith("resources/") else source


def _set_name(path: Path, where: str) -> str:
    return parse_xml(path.read_bytes(), where, "SystemStructureParameterValues.xsd").get("name") or ""


def describe_ssp(path: Path | str) -> dict:
    """Per system variant of an SSP its components, connections and bindings, and every parameter set.

    Parameters
    ----------
    path : Path or str
        An ``.ssp`` archive or an SSP directory.

    Returns
    -------
    dict
        ``ssp``; ``systems`` (per variant: ssd, system name, components with input/output counts
        and parameter bindings, connections, start/stop/step in s); ``parameter_sets`` (per
        ``.ssv``: file, name, parameter count, and the components that bind it).

    Raises
    ------
    InputError
        What `SspPackage`, `read_ssd` or `read_ssv` refuses.
    """
    with SspPackage(path) as package:
        bound: dict[str, list[str]] = {}
        systems = []
        for variant in package.variants():
            s = read_ssd(package, variant)
            components = []
            for c in s.components:
                sources = list(dict.fromkeys(origin for origin, _ in c.parameters))
                for src in sources:
                    bound.setdefault(_key(src), []).append(f"{s.file.name}: {c.name}")
                components.append({"name": c.name, "source": c.source,
                                   "inputs": sum(k.kind == "input" for k in c.connectors),
                                   "outputs": sum(k.kind == "output" for k in c.connectors),
                                   "parameter_bindings": [{"source": src, "count": sum(o == src for o, _ in c.parameters)}
                                                          for src in sources]})
            systems.append({"variant": variant, "ssd": s.file.name, "system": s.name, "components": components,
                            "connections": [{"from": f"{k.start_element}.{k.start_connector}",
                                             "to": f"{k.end_element}.{k.end_connector}"} for k in s.connections],
                            "start_time_s": s.start_time_s, "stop_time_s": s.stop_time_s, "step_s": s.step_size_s})
        sets = []
        for ssv in sorted(package.root.rglob("*.ssv")):
            rel = ssv.relative_to(package.root).as_posix()
            where = f"{package.path}: {rel}"
            sets.append({"file": rel, "name": _set_name(ssv, where), "count": len(read_ssv(ssv, where)),
                         "bound_by": bound.get(_key(rel), []) or ["(system-level: not bound by any SSD)"]})
        return {"ssp": str(package.path), "systems": systems, "parameter_sets": sets}
