"""One NavLoop run: a maneuver of seed Table 3 in a compensation mode, through the SSP.

Parameter precedence (later wins, as SSP's "higher levels win"): FMU start values <
the SSD's component-level bindings (`resources/components/*.ssv`) < the maneuver set
(`resources/parameters/maneuver_NN.ssv`) < the mode set (`resources/modes/<mode>.ssv`) <
a calibration set (`--calibration FILE`, else `resources/calibration/estimates.ssv`) < explicit overrides (`--tau`, `--seed`, `--set`).
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

from navloop.cosim.master import ComponentError, CoSimulation
from navloop.cosim.process import hard_exit_at_shutdown
from navloop.cosim.process import isolated_context as _forkserver_context
from navloop.cosim.ssp import Parameter, SspPackage, read_ssd, read_ssv
from navloop.errors import InputError

__all__ = ["DEFAULT_CALIBRATION", "DEFAULT_SSP", "DEFAULT_STEP_S", "MODES", "RECORD_AIRCRAFT", "RECORD_GUIDANCE",
           "RunOutcome", "RunSpec", "TRUE_STATE", "VARIANTS", "isolated_context", "parameter_sets",
           "parameter_value", "run", "run_here", "validate_spec"]

#: the Compensator estimates used when no --calibration is given (navloop.study.modes)
DEFAULT_CALIBRATION = "resources/calibration/estimates.ssv"

#: where `navloop build` puts the SSP, relative to the working directory
DEFAULT_SSP = Path("build") / "NavLoop.ssp"
#: default communication step, s (fixed by the step-halving convergence test)
DEFAULT_STEP_S = 0.1
MODES = ("ideal", "uncompensated", "gyro", "accel", "both")
VARIANTS = ("full", "truth-navigation")

TRUE_STATE = ("latitude_rad", "longitude_rad", "height_m", "speed_m_s", "flight_path_angle_rad", "heading_rad")
RECORD_AIRCRAFT = TRUE_STATE + ("thrust_N", "alpha_rad", "bank_rad")
RECORD_GUIDANCE = ("program_north_m", "program_east_m", "program_down_m", "thrust_cmd_N", "alpha_cmd_rad",
                   "bank_cmd_rad")


@dataclass(frozen=True)
class RunSpec:
    maneuver: int
    mode: str | None = "both"
    variant: str = "full"
    step_s: float = DEFAULT_STEP_S
    lead_time_s: float | None = None
    seed: int | None = None
    calibration: str | None = None
    overrides: tuple[tuple[str, float], ...] = ()
    algorithm: str = "gauss-seidel"

    @property
    def key(self) -> str:
        """A file-name-safe identity of the run (campaign bookkeeping)."""
        parts = [f"m{self.maneuver:02d}", self.variant, self.mode or "truth", f"h{self.step_s:g}"]
        if self.lead_time_s is not None:
            parts.append(f"tau{self.lead_time_s:g}")
        if self.seed is not None:
            parts.append(f"seed{self.seed}")
        if self.calibration:
            parts.append("cal-" + Path(self.calibration).stem)
        if self.algorithm != "gauss-seidel":
            parts.append(self.algorithm)
        for name, value in self.overrides:
            parts.append(f"{name}={value:g}")
        return "_".join(parts).replace("/", "-")


@dataclass
class RunOutcome:
    maneuver: int
    mode: str | None
    variant: str
    terminal_error_m: float | None
    duration_s: float
    step_s: float
    lead_time_s: float | None = None
    seed: int | None = None
    wall_time_s: float = 0.0
    status: str = "ok"
    error: dict | None = None
    final_state: dict = field(default_factory=dict)
    isolated: bool = False    # ran in a process of its own (see `run`)

    def as_json(self) -> dict:
        d = asdict(self)
        if d["error"] is None:
            d.pop("error")
        return d


def validate_spec(spec: RunSpec) -> None:
    from navloop.study.maneuvers import maneuver

    maneuver(spec.maneuver)
    if spec.variant not in VARIANTS:
        raise InputError("--variant", f"unknown variant {spec.variant!r} (choose from {', '.join(VARIANTS)})")
    if spec.variant == "full" and spec.mode not in MODES:
        raise InputError("--mode", f"unknown mode {spec.mode!r} (choose from {', '.join(MODES)})")
    if not (spec.step_s > 0 and math.isfinite(spec.step_s)) or spec.step_s > 10.0:
        raise InputError("--step", f"{spec.step_s!r} s: the communication step must be in (0, 10] s")
    if spec.lead_time_s is not None and not (0.0 < spec.lead_time_s < 1e4):
        raise InputError("--tau", f"{spec.lead_time_s!r} s: the lead time must be positive")


def parameter_sets(package: SspPackage, spec: RunSpec) -> list[tuple[str, Parameter]]:
    """The system-level parameter sets of a run, lowest precedence first."""
    sets: list[tuple[str, Parameter]] = []

    def add_file(rel: str) -> None:
        path = package.resource(rel)
        if not path.is_file():
            raise InputError(f"{package.path}", f"parameter set {rel!r} is missing")
        sets.extend((f"{package.path}: {rel}", p) for p in read_ssv(path, f"{package.path}: {rel}"))

    add_file(f"resources/parameters/maneuver_{spec.maneuver:02d}.ssv")
    if spec.variant == "full" and spec.mode:
        add_file(f"resources/modes/{spec.mode}.ssv")
    if spec.calibration:
        cal = Path(spec.calibration)
        sets.extend((str(cal), p) for p in read_ssv(cal))
    elif spec.variant == "full" and package.resource(DEFAULT_CALIBRATION).is_file():
        add_file(DEFAULT_CALIBRATION)
    if spec.seed is not None:
        sets.append(("--seed", Parameter("IMUErrors.seed", "Integer", int(spec.seed))))
    if spec.lead_time_s is not None:
        sets.append(("--tau", Parameter("PursuitGuidance.lead_time_s", "Real", float(spec.lead_time_s))))
    for name, value in spec.overrides:
        sets.append(("--set", Parameter(name, "Real", float(value))))
    return sets


def parameter_value(sets: list[tuple[str, Parameter]], name: str, default=None):
    """The value the last of `sets` that names `name` gives it, else `default`."""
    value = default
    for _, p in sets:
        if p.name == name:
            value = p.value
    return value


def isolated_context():
    """A multiprocessing context whose children start from a clean, single-threaded server
    process with NavLoop's modules preloaded ("forkserver"): fast to start, safe to fork."""
    return _forkserver_context(["navloop.study.runs", "navloop.cosim.warm", "navloop.study.maneuvers",
                                "navloop_models", "fmpy", "pandas"])


def run(spec: RunSpec, ssp: Path | str = DEFAULT_SSP, record_interval_s: float = 1.0, progress=None,
        keep_frame: bool = True, isolate: bool = True, extra_record: tuple[str, ...] = ()):
    """Run one maneuver; returns (RunOutcome, recorded DataFrame or None).

    The frame holds the Aircraft's true state, the guidance program and commands, the INS
    estimate, and any "Component.variable" of `extra_record`, every `record_interval_s`.

    A failing component does not raise: the outcome has status "failed" and an `error`
    naming the component, the variable or FMI function, and the time.

    With `isolate` (the default) the co-simulation runs in a fresh child process: pythonfmu
    binaries run Python inside the host interpreter, and a long-lived process that loads
    and frees them run after run has been seen to crash later in garbage collection
    (a reference-counting fault in the binaries, not in NavLoop).  The caller's process
    never loads an FMU.  `progress` is then a bool (a progress bar on stderr) rather than
    a callback.  A daemonic process (a Dask worker) cannot have children and runs in place.
    """
    import multiprocessing

    if isolate and not multiprocessing.current_process().daemon:  # a daemon (a Dask worker) cannot fork
        from concurrent.futures import ProcessPoolExecutor

        with ProcessPoolExecutor(1, mp_context=isolated_context(), max_tasks_per_child=1,
                                 initializer=hard_exit_at_shutdown) as pool:
            outcome, frame = pool.submit(run_here, spec, str(ssp), record_interval_s, bool(progress),
                                         keep_frame, tuple(extra_record)).result()
        outcome.isolated = True
        return outcome, frame
    return run_here(spec, ssp, record_interval_s, progress, keep_frame, tuple(extra_record))


def _progress_bar(spec: RunSpec, duration_s: float):
    """A tqdm bar over simulated time and the callback that feeds it (every 5 s simulated)."""
    from tqdm import tqdm

    bar = tqdm(total=duration_s, desc=f"maneuver {spec.maneuver}", unit="s", dynamic_ncols=True,
               bar_format="{desc}: {percentage:3.0f}%|{bar}| {n:.0f}/{total:.0f} s simulated [{elapsed}<{remaining}]")
    last = [0.0]

    def update(t: float) -> None:
        if t - last[0] >= 5.0 or t >= duration_s:
            bar.update(t - last[0])
            last[0] = t
    return bar, update


def run_here(spec: RunSpec, ssp: Path | str = DEFAULT_SSP, record_interval_s: float = 1.0, progress=None,
             keep_frame: bool = True, extra_record: tuple[str, ...] = ()):
    """`run` in this process (see there)."""
    from navloop.study.maneuvers import maneuver
    from navloop_models import earth

    validate_spec(spec)
    man = maneuver(spec.maneuver)
    ssp = Path(ssp)
    if not ssp.exists():
        raise InputError(str(ssp), "no such SSP; build it with `navloop build`")
    wall0 = time.perf_counter()
    with SspPackage(ssp) as package:
        structure = read_ssd(package, None if spec.variant == "full" else spec.variant)
        sets = parameter_sets(package, spec)
        duration_s = float(parameter_value(sets, "PursuitGuidance.duration_s"))
        names = {c.name for c in structure.components}
        record = [f"Aircraft.{v}" for v in RECORD_AIRCRAFT] + [f"PursuitGuidance.{v}" for v in RECORD_GUIDANCE]
        if "StrapdownINS" in names:
            record += [f"StrapdownINS.{v}" for v in TRUE_STATE]
        record += [v for v in extra_record if v not in record]
        outcome = RunOutcome(spec.maneuver, spec.mode if spec.variant == "full" else None, spec.variant, None,
                             duration_s, spec.step_s, seed=spec.seed)
        frame = None
        bar = None
        if progress is True:
            bar, progress = _progress_bar(spec, duration_s)
        elif not progress:
            progress = None
        try:
            with CoSimulation(package, structure, sets, algorithm=spec.algorithm) as sim:
                outcome.lead_time_s = float(sim.parameter_value("PursuitGuidance", "lead_time_s"))
                if "IMUErrors" in names:
                    outcome.seed = int(sim.parameter_value("IMUErrors", "seed"))
                result = sim.run(duration_s, spec.step_s, record, record_interval_s=record_interval_s,
                                 progress=progress)
        except ComponentError as exc:
            outcome.status, outcome.error = "failed", exc.as_dict()
            frame = getattr(exc, "partial", None) if keep_frame else None
        else:
            f = result.final
            bc = man.boundary_conditions()
            outcome.terminal_error_m = earth.distance_m(
                f["Aircraft.latitude_rad"], f["Aircraft.longitude_rad"], f["Aircraft.height_m"],
                bc.latitudeT_rad, bc.longitudeT_rad, bc.heightT_m)
            outcome.final_state = f
            frame = result.frame if keep_frame else None
        finally:
            if bar is not None:
                bar.close()
    outcome.wall_time_s = time.perf_counter() - wall0
    return outcome, frame
