"""Reference input/output data of each built FMU alone (the Reference-FMUs habit):
`fmus/<Name>/reference/<Name>_in.csv` (time and every input) and `<Name>_ref.csv` (time and every
output, as `fmpy.simulate_fmu` computes them from those inputs).

Regenerate, after a deliberate change of an FMU's behaviour, with

    .venv/bin/navloop build && .venv/bin/python tests/fmu/reference.py

What it does: the closed loop of `build/NavLoop.ssp` runs with the SSP's component-level
defaults only (maneuver 1, mode both: `ssp/components/*.ssv`) for DURATION_S, recording every
connected output; each FMU's inputs are its sources' recorded outputs.  Then each FMU alone is
simulated by `fmpy.simulate_fmu` with its start values from `ssp/components/<Name>.ssv` and those
inputs, at the loop's communication step.  `tests/fmu/test_reference_data.py` repeats the second
part and compares at RTOL/ATOL.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
NAMES = ("Aircraft", "IMUErrors", "Compensator", "StrapdownINS", "PursuitGuidance")
DURATION_S = 20.0
STEP_S = 0.1
#: comparison tolerance of the reproduced outputs (same machine: bit-identical; other machines'
#: libm may differ in the last bits of transcendental functions)
RTOL, ATOL = 1e-7, 1e-12


def reference_dir(name: str) -> Path:
    return REPO / "fmus" / name / "reference"


def start_values(name: str) -> dict:
    """The component-level defaults the SSP binds for `name` (ssp/components/<name>.ssv)."""
    from navloop.cosim.ssp import read_ssv

    return {p.name: p.value for p in read_ssv(REPO / "ssp" / "components" / f"{name}.ssv")}


def read_csv(path: Path) -> np.ndarray:
    return np.genfromtxt(path, delimiter=",", names=True, deletechars="", dtype=float)


def simulate_alone(fmu: Path, name: str) -> np.ndarray:
    """`fmpy.simulate_fmu` of one FMU with its reference inputs; a structured array (time + outputs)."""
    import fmpy

    inputs = read_csv(reference_dir(name) / f"{name}_in.csv")
    md = fmpy.read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    return fmpy.simulate_fmu(str(fmu), start_time=0.0, stop_time=DURATION_S, step_size=STEP_S,
                             output_interval=STEP_S, start_values=start_values(name), input=inputs,
                             output=outputs, validate=False)


def _loop_inputs(ssp: Path) -> dict[str, np.ndarray]:
    """Every FMU's inputs over DURATION_S of the closed loop (component defaults only)."""
    from navloop.cosim.master import CoSimulation
    from navloop.cosim.ssp import SspPackage, read_ssd

    with SspPackage(ssp) as package:
        structure = read_ssd(package)
        record = sorted({f"{c.start_element}.{c.start_connector}" for c in structure.connections})
        with CoSimulation(package, structure, []) as sim:
            frame = sim.run(DURATION_S, STEP_S, record, record_interval_s=STEP_S).frame
    out = {}
    for name in NAMES:
        conns = [c for c in structure.connections if c.end_element == name]
        cols = [("time", frame.index.to_numpy())]
        cols += [(c.end_connector, frame[f"{c.start_element}.{c.start_connector}"].to_numpy() * c.factor + c.offset)
                 for c in conns]
        out[name] = np.rec.fromarrays([v for _, v in cols], names=[n for n, _ in cols])
    return out


def _write(path: Path, data: np.ndarray) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, np.column_stack([data[n] for n in data.dtype.names]), delimiter=",",
               header=",".join(data.dtype.names), comments="", fmt="%.17g")


def _generate(build: Path) -> None:
    for name, inputs in _loop_inputs(build / "NavLoop.ssp").items():
        _write(reference_dir(name) / f"{name}_in.csv", inputs)
    for name in NAMES:
        ref = simulate_alone(build / "fmus" / f"{name}.fmu", name)
        _write(reference_dir(name) / f"{name}_ref.csv", ref)
        print(f"wrote {reference_dir(name)}/{name}_in.csv, {name}_ref.csv ({len(ref)} rows)")


if __name__ == "__main__":
    sys.path.insert(0, str(REPO / "tests"))
    from navloop.cosim.process import exit_process

    _generate(REPO / "build")
    exit_process(0)  # FMU binaries are loaded: leave without finalisation (navloop.cosim.process)
