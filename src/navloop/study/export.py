"""One NavLoop run as a self-contained SSP for hosts that read only component-level defaults.

libcosim (and most SSP importers) apply the first ParameterBinding of each component and
ignore system-level parameter sets, so `build/NavLoop.ssp` runs there with its component
defaults only (maneuver 1, mode both).  `export_run` writes an archive in which each
component's default set holds exactly what `navloop.study.runs` would apply for a given
RunSpec -- the component-level bindings, then the maneuver, mode, calibration, seed, tau and
`--set` overrides, later winning -- and whose DefaultExperiment stops at the run's duration.
The chosen system variant becomes `SystemStructure.ssd`.  Nothing else changes: same FMUs,
same connections, same OSP step-size annotation.
"""
from __future__ import annotations

import re
import tempfile
from pathlib import Path

from navloop.cosim.archive import write_deterministic_zip
from navloop.cosim.fmu import check_binary_loads, interface_problems, unpack_fmu
from navloop.cosim.ssp import SspPackage, read_ssd, write_ssv
from navloop.errors import InputError
from navloop.study.runs import RunSpec, isolated_context, parameter_sets, parameter_value, preflight

__all__ = ["export_run", "merged_component_parameters", "swap_component"]

#: every component-level set gets this one name (ecos applies sets by name: `--parameterSet NavLoop`)
COMPONENT_SET_NAME = "NavLoop"


def merged_component_parameters(package: SspPackage, structure, spec: RunSpec) -> tuple[dict[str, dict], float]:
    """{component: {variable: value}} as the master would bind them, and the run's duration.

    Parameters
    ----------
    package : navloop.cosim.ssp.SspPackage
        The opened SSP.
    structure : navloop.cosim.ssp.SystemStructure
        The system (variant) the run uses.
    spec : navloop.study.runs.RunSpec
        The run.

    Returns
    -------
    (dict, float)
        {component: {variable: value}}, and the duration, s.
    """
    merged: dict[str, dict] = {c.name: {p.name: p.value for _, p in c.parameters} for c in structure.components}
    sets = parameter_sets(package, spec)
    for _origin, p in sets:
        comp, _, var = p.name.partition(".")
        if comp in merged:
            merged[comp][var] = p.value
    return merged, float(parameter_value(sets, "PursuitGuidance.duration_s"))


def export_run(spec: RunSpec, ssp: Path | str, target: Path | str) -> dict:
    """Write `target` (.ssp) for `spec`; returns what was written.

    Parameters
    ----------
    spec : navloop.study.runs.RunSpec
        The run.
    ssp : path-like
        The SSP it runs on.
    target : path-like
        The archive to write (``.ssp``).

    Returns
    -------
    dict
        ssp (the target), run (the spec's label), duration_s, components (the resources written).

    Raises
    ------
    navloop.errors.InputError
        A target not ending in .ssp, a system without one DefaultExperiment stopTime, or a
        binding the FMU does not accept.
    """
    target = Path(target)
    if target.suffix.lower() != ".ssp":
        raise InputError(str(target), "the exported archive must end in .ssp")
    preflight(spec, ssp)  # the checks `run` applies (names, types, ranges), before anything is written
    with SspPackage(ssp) as package:
        structure = read_ssd(package, None if spec.variant == "full" else spec.variant)
        merged, duration_s = merged_component_parameters(package, structure, spec)
        root = package.root
        entries = {p.relative_to(root).as_posix(): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
                   and p.suffix != ".ssd"}
        ssd = structure.file.read_text(encoding="utf-8")
        ssd, n = re.subn(r'(<ssd:DefaultExperiment\b[^>]*\bstopTime=")[^"]*(")', rf"\g<1>{duration_s!r}\g<2>", ssd)
        if n != 1:
            raise InputError(f"{package.path}: {structure.file.name}", "needs one ssd:DefaultExperiment with a stopTime")
        entries["SystemStructure.ssd"] = ssd.encode("utf-8")
        written = {}
        with tempfile.TemporaryDirectory(prefix="navloop_export_") as tmp:
            for comp in structure.components:
                source = comp.parameters[0][0] if comp.parameters else "inline"
                if source == "inline" or not source.startswith("resources/"):
                    raise InputError(f"{package.path}: {structure.file.name}: Component {comp.name!r}",
                                     "needs a component-level ParameterBinding file under resources/ "
                                     "to carry its defaults")
                path = write_ssv(Path(tmp) / f"{comp.name}.ssv", merged[comp.name], name=COMPONENT_SET_NAME)
                entries[source] = path.read_bytes()
                written[comp.name] = {"source": source, "parameters": len(merged[comp.name])}
    write_deterministic_zip(target, entries)
    return {"ssp": str(target), "run": spec.label, "duration_s": duration_s, "components": written}


def swap_component(ssp: Path | str, component: str, fmu: Path | str, target: Path | str) -> dict:
    """Write `target` (.ssp): `ssp` with `component` served by `fmu` (a vendor FMU).

    The FMU must offer every connector the SSD declares for the component, with the same
    causality, and every parameter the component-level sets bind; it lands at
    `resources/<file name>` and only the component's `source` changes, in every system variant
    that contains the component.

    Parameters
    ----------
    ssp : path-like
        The SSP.
    component : str
        The component to serve by `fmu`.
    fmu : path-like
        The replacement FMU.
    target : path-like
        The archive to write (``.ssp``).

    Returns
    -------
    dict
        ssp (the target), component, fmu (its resource path), model_identifier and what else
        the swap checked.

    Raises
    ------
    navloop.errors.InputError
        A target not ending in .ssp, a missing FMU, an FMU whose interface lacks what the SSD
        needs (every problem in one message), or no such component.
    """
    fmu, target = Path(fmu), Path(target)
    if target.suffix.lower() != ".ssp":
        raise InputError(str(target), "the new archive must end in .ssp")
    if not fmu.is_file():
        raise InputError(str(fmu), "no such FMU")
    with SspPackage(ssp) as package, tempfile.TemporaryDirectory(prefix="navloop_swap_") as tmp:
        md = unpack_fmu(fmu, Path(tmp), str(fmu), package.budget)
        check_binary_loads(Path(tmp), md, str(fmu), isolated_context())
        offered = {v.name: v for v in md.modelVariables}
        variants = [None] + [v for v in package.variants() if v != "full"]
        entries = {p.relative_to(package.root).as_posix(): p.read_bytes()
                   for p in sorted(package.root.rglob("*")) if p.is_file()}
        resource = f"resources/{fmu.name}"
        found = False
        for variant in variants:
            structure = read_ssd(package, variant)
            comp = next((c for c in structure.components if c.name == component), None)
            if comp is None:
                continue
            found = True
            where = f"{fmu.name} for {structure.file.name}: Component {component!r}"
            problems = interface_problems(comp, offered, fmu.name, parameters=True)
            if problems:  # every mismatch at once
                raise InputError(where, "; ".join(problems))
            text = structure.file.read_text(encoding="utf-8")
            old = f'name="{component}" source="{comp.source}"'
            if text.count(old) != 1:
                raise InputError(f"{package.path}: {structure.file.name}",
                                 f"cannot find Component {component!r} with source {comp.source!r}")
            entries[structure.file.name] = text.replace(old, f'name="{component}" source="{resource}"').encode()
        if not found:
            raise InputError(f"{package.path}", f"has no component {component!r}")
        entries[resource] = fmu.read_bytes()
    write_deterministic_zip(target, entries)
    return {"ssp": str(target), "component": component, "fmu": resource, "model_identifier":
            md.coSimulation.modelIdentifier}
