"""Virtual laboratory: the seed's three calibration experiments run on the IMUErrors model.

Each ``run_*`` takes the true parameters (defaults: :func:`default_*`, drawn from the IMUErrors
model's own defaults ``imu_errors.ImuErrorParameters()`` for one axis, so that a
calibration of the virtual lab calibrates the IMU the campaign flies) and returns the raw
CSV table of :mod:`navloop.calibration.formats` as a DataFrame.  The sensor physics is the
IMUErrors model's: ``accelerometer_counts`` (seed eq. (2)), ``thermal_drift_rad_s`` and
``thermal_terms`` (eq. (4), evaluated on whole numpy arrays -- they are plain arithmetic),
``magnetic_drift_rad_s`` (DIGEST §4), ``SensorThermalModel`` (segment start temperatures), the
Gauss-Markov bias instability and the integrating quantizer of ``ImuErrorModel.step``
reproduced in vectorised form.

* Tilt table (DIGEST §2): per series up and down (60 s each), then 60 table angles in 1-deg
  steps in the horizontal and in the vertical position, 30 s each, 50 Hz.
* Thermal chamber (DIGEST §3): sensitive axis up, chamber stepped between 10 and 30 degC for
  12 h, 200 Hz; the recorded rate includes the Earth rate on the vertical (K00 is in the
  seed's Table 2 convention, Earth rate included).
* Turntable (DIGEST §4): the module's X and Y gyros horizontal, 12 headings, upright and
  then reversed (turned over about X), Earth rate and the site's field resolved on each axis.

Module frame of the turntable.  Eq. (13) holds for heading psi measured clockwise from north
to the tested axis only if Y lies to the *left* of X and Z points up in the upright
orientation (X-forward, Y-left, Z-up).  The IMUErrors body frame is forward-right-down, so
mu(body) = D mu(module) D with D = diag(1, -1, -1) (see :mod:`compensator_set`).
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy.signal import lfilter

from navloop.errors import InputError
from navloop_models.earth import OMEGA_IE_RAD_S
from navloop_models.sensor_parameters import AXES, TERM_NAMES
from navloop_models.units import DEG_H_TO_RAD_S, STANDARD_GRAVITY_M_S2

__all__ = ["apply_overrides", "default_accel", "DEFAULT_CHAMBER_LEVELS_C", "default_magnetic", "default_thermal",
           "DEFAULTS", "module_axes_ned", "OMEGA_IE_DEG_H", "omega_ref_deg_h", "run_accel", "run_magnetic",
           "run_thermal", "RUNNERS", "true_parameters"]

OMEGA_IE_DEG_H = OMEGA_IE_RAD_S / DEG_H_TO_RAD_S
DEFAULT_CHAMBER_LEVELS_C = (20.0, 10.0, 30.0, 20.0, 25.0, 15.0, 30.0, 10.0, 25.0, 20.0, 15.0, 30.0)


def _imu():
    from navloop_models import imu_errors
    return imu_errors


def omega_ref_deg_h(latitude_deg: float) -> float:
    """Earth rate on an upward sensitive axis at ``latitude_deg`` (Omega_ref of seed eq. (10)).

    Parameters
    ----------
    latitude_deg : float
        Latitude, deg.

    Returns
    -------
    float
        deg/h.
    """
    return OMEGA_IE_DEG_H * math.sin(math.radians(latitude_deg))


def _axis_index(axis: str) -> int:
    a = str(axis).lower()
    if a not in AXES:
        raise InputError("--axis", f"'{axis}' is not one of x, y, z")
    return AXES.index(a)


def _gauss_markov(rng, n: int, dt: float, sigma: float, tau_c: float) -> np.ndarray:
    """First-order Gauss-Markov samples, exact discretisation, stationary start."""
    if sigma <= 0 or n == 0:
        return np.zeros(n)
    phi = math.exp(-dt / tau_c)
    q = sigma * math.sqrt(1.0 - phi * phi)
    x0 = sigma * rng.standard_normal()
    out, _ = lfilter([q], [1.0, -phi], rng.standard_normal(n), zi=[phi * x0])
    return out


def _integrating_quantizer(increments: np.ndarray, quantum: float) -> np.ndarray:
    """Vectorised ``quantize_with_residual``: outputs are differences of floor(cumsum/q)*q."""
    if quantum <= 0:
        return increments
    q_cum = np.floor(np.cumsum(increments) / quantum) * quantum
    return np.diff(q_cum, prepend=0.0)


def apply_overrides(defaults: dict, overrides: dict, kind: str) -> dict:
    """``--set NAME=VALUE`` on a parameter dict; unknown names and bad values are InputErrors.

    Parameters
    ----------
    defaults : dict
        The experiment's parameters.
    overrides : dict
        NAME -> VALUE (text or number).
    kind : str
        The experiment ("accel", "thermal", "magnetic"), for the message.

    Returns
    -------
    dict
        A copy with the overrides applied (numbers).

    Raises
    ------
    navloop.errors.InputError
        An unknown name, or a value that is not a finite number.
    """
    out = dict(defaults)
    for key, value in overrides.items():
        if key not in out:
            raise InputError(f"--set {key}", f"unknown {kind} lab parameter; known: {', '.join(sorted(out))}")
        default = out[key]
        try:
            if isinstance(default, (tuple, list)):
                out[key] = tuple(float(v) for v in str(value).split(",") if v.strip())
            elif isinstance(default, bool):
                out[key] = str(value).lower() in ("1", "true", "yes")
            elif isinstance(default, int):
                out[key] = int(float(value))
            else:
                out[key] = float(value)
        except (ValueError, OverflowError):
            raise InputError(f"--set {key}", f"'{value}' is not a number") from None
        new = out[key]
        numbers = new if isinstance(new, tuple) else (new,)
        if not all(math.isfinite(v) for v in numbers if not isinstance(v, bool)):
            raise InputError(f"--set {key}", f"'{value}' is not a finite number")
    check_experiment(out, kind)
    return out


#: most rows an experiment may produce (8.6 M for the seed's 12-h chamber at 200 Hz)
MAX_ROWS = 50_000_000
#: most samples per second the virtual instruments take
MAX_RATE_HZ = 10_000.0


def expected_rows(p: dict, kind: str) -> float:
    """Rows the experiment will write (before running it)."""
    if kind == "accel":
        per_series = 2 * p["updown_dwell_s"] + 2 * p["angles"] * p["dwell_s"]
        return p["series"] * per_series * p["rate_hz"]
    if kind == "thermal":
        return len(p["levels_C"]) * p["dwell_s"] * p["rate_hz"]
    return 4 * p["headings"] * p["dwell_s"] * p["rate_hz"]


def check_experiment(p: dict, kind: str) -> None:
    """Experiment settings that make sense (InputError naming the --set key otherwise)."""
    rate = p.get("rate_hz")
    if rate is not None and not (math.isfinite(rate) and 0.0 < rate <= MAX_RATE_HZ):
        raise InputError("--set rate_hz" if "rate_hz" in p else "--rate",
                         f"{rate!r} Hz: the sample rate must be in (0, {MAX_RATE_HZ:g}] Hz")
    for key in ("series", "angles", "headings"):
        if key in p and not 1 <= p[key] <= 10_000:
            raise InputError(f"--set {key}", f"{p[key]!r}: must be a whole number in 1..10000")
    for key in ("dwell_s", "updown_dwell_s"):
        if key in p and not 0.0 < p[key] <= 1e6:
            raise InputError(f"--set {key}", f"{p[key]!r} s: must be in (0, 1e6] s")
    for key in ("levels_C",):
        if key in p and any(not -100.0 <= v <= 200.0 for v in p[key]):
            raise InputError(f"--set {key}", f"{p[key]!r}: chamber temperatures must be in -100..200 degC")
    if "latitude_deg" in p and not -90.0 <= p["latitude_deg"] <= 90.0:
        raise InputError("--set latitude_deg", f"{p['latitude_deg']!r}: must be in -90..90")
    rows = expected_rows(p, kind)
    if not rows <= MAX_ROWS:
        raise InputError("--set/--rate", f"the experiment would write {rows:.3g} rows: more than {MAX_ROWS:.3g} "
                                         "(a lower rate or shorter dwells)")


# -- tilt table -------------------------------------------------------------------------------

def default_accel(axis: str = "x") -> dict:
    """The tilt-table experiment on one accelerometer with the IMUErrors default errors.

    Parameters
    ----------
    axis : {"x", "y", "z"}
        The accelerometer.

    Returns
    -------
    dict
        The true errors (zero offset, scale-factor error, table-angle error) and the experiment's
        settings (series, positions, angles, dwell, rate, noise), SI unless named otherwise.
    """
    p = _imu().ImuErrorParameters()
    i = _axis_index(axis)
    e = p.accel_scale_factor_error[i]
    return {
        "zero_offset_m_s2": p.accel_zero_offset_m_s2[i],
        # eq. (2) divides by (k_H + d_k); the IMU multiplies by (1 + e): d_k/k_H = 1/(1+e) - 1
        "scale_factor_error_rel": 1.0 / (1.0 + e) - 1.0,
        "table_angle_error_deg": 0.3,
        "nominal_scale_m_s2_per_count": 0.012,      # ADXL203 1 V/g into a 12-bit 5-V ADC
        "noise_m_s2": 0.01,                          # per 50-Hz sample, about 0.8 count: dithers
        "bias_instability_m_s2": p.accel_bias_instability_m_s2,
        "bias_correlation_time_s": p.accel_bias_correlation_time_s,
        "level_error_sd_deg": 0.0,                   # re-levelling scatter between series
        "g_m_s2": STANDARD_GRAVITY_M_S2,
        "series": 5, "angles": 60, "angle_step_deg": 1.0, "first_angle_deg": 0.0,
        "dwell_s": 30.0, "updown_dwell_s": 60.0, "rate_hz": 50.0,
    }


def _accelerometer_counts(f, zero_offset_m_s2, k_h, d_k, xi) -> np.ndarray:
    """`navloop_models.imu_errors.accelerometer_counts` (seed eq. (2)) on arrays: the same
    float operations in the same order, floored, so the same counts (a per-sample Python call
    was a third of a 5-Hz tilt-table run)."""
    return np.floor((f + zero_offset_m_s2 + xi) / (k_h + d_k)).astype(np.int64)


def run_accel(params: dict, seed: int = 0, progress=None) -> pd.DataFrame:
    """Tilt-table experiment of DIGEST §2; one row per raw sample.

    Parameters
    ----------
    params : dict
        The experiment (`default_accel`, with `apply_overrides`).
    seed : int
        Noise seed: the same seed gives the same data.
    progress : callable, optional
        Called with 1 per series done.

    Returns
    -------
    pandas.DataFrame
        series, position, angle_deg, counts (the accelerometer's pulse count per sample).
    """
    p = params
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    n_per = max(1, int(round(p["dwell_s"] * p["rate_hz"])))
    n_ud = max(1, int(round(p["updown_dwell_s"] * p["rate_hz"])))
    angles = p["first_angle_deg"] + p["angle_step_deg"] * np.arange(int(p["angles"]))
    k_h = p["nominal_scale_m_s2_per_count"]
    d_k = p["scale_factor_error_rel"] * k_h
    frames = []
    for s in range(1, int(p["series"]) + 1):
        level = p["level_error_sd_deg"] * rng.standard_normal()
        d_alpha = math.radians(p["table_angle_error_deg"] + level)
        blocks = [("up", 90.0, n_ud), ("down", -90.0, n_ud)]
        blocks += [("horizontal", a, n_per) for a in angles] + [("vertical", a, n_per) for a in angles]
        pos = np.concatenate([[b[0]] * b[2] for b in blocks])
        ang = np.concatenate([np.full(b[2], b[1]) for b in blocks])
        a_rad = np.radians(ang)
        alpha_star = np.select([pos == "horizontal", pos == "vertical", pos == "up"],
                               [a_rad, np.pi / 2 - a_rad, np.pi / 2], -np.pi / 2)
        f = p["g_m_s2"] * np.sin(alpha_star + d_alpha)
        xi = p["noise_m_s2"] * rng.standard_normal(len(f)) + _gauss_markov(
            rng, len(f), 1.0 / p["rate_hz"], p["bias_instability_m_s2"], p["bias_correlation_time_s"])
        counts = _accelerometer_counts(f, p["zero_offset_m_s2"], k_h, d_k, xi)
        frames.append(pd.DataFrame({"series": s, "position": pos, "angle_deg": ang, "counts": counts}))
        if progress:
            progress(1)
    return pd.concat(frames, ignore_index=True)


# -- thermal chamber --------------------------------------------------------------------------

def default_thermal(axis: str = "x", latitude_deg: float = 50.0) -> dict:
    """The thermal-chamber run of one gyro with the IMUErrors default thermal model.

    Parameters
    ----------
    axis : {"x", "y", "z"}
        The gyro.
    latitude_deg : float
        Latitude of the chamber, deg (the Earth rate the gyro reads).

    Returns
    -------
    dict
        The true coefficients K00...K31 of seed eq. (4), deg/h, and the run's settings
        (chamber levels, dwell, rate, noise, quantisation, spikes).
    """
    p = _imu().ImuErrorParameters()
    i = _axis_index(axis)
    k = [c / DEG_H_TO_RAD_S for c in p.gyro_thermal_coefficients_rad_s[i]]
    out = {name: value for name, value in zip(TERM_NAMES, k)}
    out["K00"] = k[0] + omega_ref_deg_h(latitude_deg)   # seed Table 2 convention
    out.update({
        "latitude_deg": latitude_deg,
        "angle_random_walk_deg_sqrt_h": math.degrees(p.gyro_angle_random_walk_rad_sqrt_s) * 60.0,
        "bias_instability_deg_h": p.gyro_bias_instability_rad_s / DEG_H_TO_RAD_S,
        "bias_correlation_time_s": p.gyro_bias_correlation_time_s,
        "quantum_rad": p.gyro_quantum_rad,
        # chamber thermometer on the sensor case (0.01 degC); the IMU's own 0.0625-degC reading
        # biases K01 by about -0.6 SE through the window rates (docs/calibration.md)
        "temperature_resolution_C": 0.01,
        "sensor_time_constant_s": p.sensor_thermal_time_constant_s,
        "self_heating_K": 0.0,          # chamber at equilibrium: the sensor reads the chamber
        "reference_temperature_C": p.reference_temperature_degC,
        "levels_C": DEFAULT_CHAMBER_LEVELS_C, "dwell_s": 3600.0, "rate_hz": 200.0,
        "spikes": 5, "spike_deg_h": 5000.0,
    })
    return out


def run_thermal(params: dict, seed: int = 0, progress=None) -> pd.DataFrame:
    """Thermal-chamber run of DIGEST §3: ``time_s, temperature_C, rate_deg_h``.

    Parameters
    ----------
    params : dict
        The experiment (`default_thermal`, with `apply_overrides`).
    seed : int
        Noise seed: the same seed gives the same data.
    progress : callable, optional
        Called with 1 per chamber level done.

    Returns
    -------
    pandas.DataFrame
        time_s, temperature_C (the sensor's reading), rate_deg_h (the gyro's output).

    Raises
    ------
    navloop.errors.InputError
        No chamber temperature.
    """
    imu = _imu()
    p = params
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    levels = np.asarray(p["levels_C"], dtype=float)
    if levels.size < 1:
        raise InputError("--set levels_C", "needs at least one chamber temperature")
    dt = 1.0 / p["rate_hz"]
    n_seg = max(1, int(round(p["dwell_s"] / dt)))
    n = n_seg * levels.size
    t = dt * np.arange(1, n + 1)
    # sensor temperature: SensorThermalModel gives each segment's start, the same exact
    # zero-order-hold solution inside the segment, in closed form
    thermal = imu.SensorThermalModel(levels[0] + p["self_heating_K"], p["self_heating_K"],
                                     p["sensor_time_constant_s"])
    temp = np.empty(n)
    rate_c = np.empty(n)
    k_local = dt * np.arange(1, n_seg + 1)
    for j, level in enumerate(levels):
        start = thermal.temperature_degC
        eq = level + p["self_heating_K"]
        seg = eq + (start - eq) * np.exp(-k_local / p["sensor_time_constant_s"])
        temp[j * n_seg:(j + 1) * n_seg] = seg
        rate_c[j * n_seg:(j + 1) * n_seg] = (eq - seg) / p["sensor_time_constant_s"]
        thermal.step(level, p["dwell_s"] if abs(n_seg * dt - p["dwell_s"]) < 1e-9 else n_seg * dt)
    if progress:
        progress(1)
    coeffs = [p[name] * DEG_H_TO_RAD_S for name in TERM_NAMES]
    coeffs[0] = (p["K00"] - omega_ref_deg_h(p["latitude_deg"])) * DEG_H_TO_RAD_S
    drift = np.asarray(imu.thermal_drift_rad_s(coeffs, temp, rate_c, p["reference_temperature_C"])) + 0.0 * t
    omega = omega_ref_deg_h(p["latitude_deg"]) * DEG_H_TO_RAD_S
    gm = _gauss_markov(rng, n, dt, p["bias_instability_deg_h"] * DEG_H_TO_RAD_S, p["bias_correlation_time_s"])
    arw = math.radians(p["angle_random_walk_deg_sqrt_h"] / 60.0)
    dtheta = (omega + drift + gm) * dt + arw * math.sqrt(dt) * rng.standard_normal(n)
    rate = _integrating_quantizer(dtheta, p["quantum_rad"]) / dt / DEG_H_TO_RAD_S
    if progress:
        progress(1)
    n_spikes = int(p["spikes"])
    if n_spikes > 0:
        idx = rng.choice(n, size=min(n_spikes, n), replace=False)
        rate[idx] += p["spike_deg_h"] * rng.choice([-1.0, 1.0], size=idx.size)
    q = p["temperature_resolution_C"]
    reading = np.round(temp / q) * q if q > 0 else temp
    return pd.DataFrame({"time_s": t, "temperature_C": reading, "rate_deg_h": rate})


# -- magnetic turntable ----------------------------------------------------------------------

def default_magnetic(latitude_deg: float = 50.0) -> dict:
    """The turntable experiment with the IMUErrors default magnetic sensitivity.

    Parameters
    ----------
    latitude_deg : float
        Latitude of the turntable, deg.

    Returns
    -------
    dict
        The true sensitivities mu_XX...mu_YZ (deg/h per uT, module axes), the Earth-rate errors,
        the site field (uT) and the experiment's settings (headings, dwell, rate, noise).
    """
    p = _imu().ImuErrorParameters()
    mu = np.array(p.gyro_magnetic_sensitivity_rad_s_per_T) / (DEG_H_TO_RAD_S / 1e-6)   # deg/h per uT, body
    d = np.diag([1.0, -1.0, -1.0])
    mu_m = d @ mu @ d                                                                  # module frame
    k00 = [row[0] / DEG_H_TO_RAD_S for row in p.gyro_thermal_coefficients_rad_s]
    return {
        "mu_XX": mu_m[0, 0], "mu_XY": mu_m[0, 1], "mu_XZ": mu_m[0, 2],
        "mu_YX": mu_m[1, 0], "mu_YY": mu_m[1, 1], "mu_YZ": mu_m[1, 2],
        "dOmega_X": k00[0], "dOmega_Y": -k00[1],    # module Y = -body y
        "latitude_deg": latitude_deg,
        "bn_uT": 19.5, "be_uT": 1.5, "bd_uT": 45.5,   # about 50 N 36 E (IGRF); --set to change
        "heading_error_deg": 0.0,
        "angle_random_walk_deg_sqrt_h": math.degrees(p.gyro_angle_random_walk_rad_sqrt_s) * 60.0,
        "bias_instability_deg_h": p.gyro_bias_instability_rad_s / DEG_H_TO_RAD_S,
        "bias_correlation_time_s": p.gyro_bias_correlation_time_s,
        "quantum_rad": p.gyro_quantum_rad,
        "headings": 12, "dwell_s": 600.0, "rate_hz": 10.0,
    }


def module_axes_ned(heading_rad: float, orientation: str) -> np.ndarray:
    """Rows: the module's X, Y, Z axes in NED at a turntable heading (X-forward, Y-left, Z-up
    upright; 'down' is the module turned over about X).

    Parameters
    ----------
    heading_rad : float
        Turntable heading, rad.
    orientation : {"up", "down"}
        The module upright or turned over.

    Returns
    -------
    numpy.ndarray
        (3, 3), unit vectors in NED.
    """
    c, s = math.cos(heading_rad), math.sin(heading_rad)
    axes = np.array([[c, s, 0.0], [s, -c, 0.0], [0.0, 0.0, -1.0]])
    if orientation == "down":
        axes[1:] *= -1.0
    return axes


def run_magnetic(params: dict, seed: int = 0, progress=None) -> pd.DataFrame:
    """Turntable experiment of DIGEST §4: ``axis, orientation, heading_deg, rate_deg_h``.

    Parameters
    ----------
    params : dict
        The experiment (`default_magnetic`, with `apply_overrides`).
    seed : int
        Noise seed: the same seed gives the same data.
    progress : callable, optional
        Called with 1 per heading done.

    Returns
    -------
    pandas.DataFrame
        axis, orientation, heading_deg, rate_deg_h.
    """
    imu = _imu()
    p = params
    rng = np.random.Generator(np.random.PCG64(int(seed)))
    lat = math.radians(p["latitude_deg"])
    omega_ned = OMEGA_IE_DEG_H * np.array([math.cos(lat), 0.0, -math.sin(lat)])
    b_ned = np.array([p["bn_uT"], p["be_uT"], p["bd_uT"]])
    mu = np.array([[p["mu_XX"], p["mu_XY"], p["mu_XZ"]], [p["mu_YX"], p["mu_YY"], p["mu_YZ"]]])
    bias = np.array([p["dOmega_X"], p["dOmega_Y"]])
    dt = 1.0 / p["rate_hz"]
    n_dwell = max(1, int(round(p["dwell_s"] * p["rate_hz"])))
    headings = 360.0 / int(p["headings"]) * np.arange(int(p["headings"]))
    arw = p["angle_random_walk_deg_sqrt_h"] / 60.0 * 3600.0          # deg/h * sqrt(s)
    frames = []
    for orientation in ("up", "down"):
        n = n_dwell * headings.size
        for g in range(2):  # X and Y gyros record together
            gm = _gauss_markov(rng, n, dt, p["bias_instability_deg_h"], p["bias_correlation_time_s"])
            white = arw / math.sqrt(dt) * rng.standard_normal(n)
            rate_true = np.empty(n)
            axis_heading = np.empty(n)
            for h, psi in enumerate(headings):
                actual = math.radians(psi + p["heading_error_deg"])
                axes = module_axes_ned(actual, orientation)
                b_body = axes @ b_ned
                drift = imu.magnetic_drift_rad_s(mu[g], b_body)          # deg/h here: the function is linear
                rate_true[h * n_dwell:(h + 1) * n_dwell] = axes[g] @ omega_ned + bias[g] + drift
                set_axes = module_axes_ned(math.radians(psi), orientation)
                axis_heading[h * n_dwell:(h + 1) * n_dwell] = math.degrees(
                    math.atan2(set_axes[g][1], set_axes[g][0])) % 360.0
            rad = (rate_true + gm + white) * DEG_H_TO_RAD_S * dt
            rate = _integrating_quantizer(rad, p["quantum_rad"]) / dt / DEG_H_TO_RAD_S
            frames.append(pd.DataFrame({"axis": "XY"[g], "orientation": orientation,
                                        "heading_deg": np.round(axis_heading, 6), "rate_deg_h": rate}))
        if progress:
            progress(1)
    return pd.concat(frames, ignore_index=True)


def true_parameters(kind: str, params: dict) -> dict:
    """The true values in the calibrate ``--json`` naming (for round-trip checks).

    Parameters
    ----------
    kind : {"accel", "thermal", "magnetic"}
        The experiment.
    params : dict
        Its parameters.

    Returns
    -------
    dict
        Parameter name -> true value.

    Raises
    ------
    ValueError
        An unknown kind.
    """
    if kind == "accel":
        return {n: params[n] for n in ("zero_offset_m_s2", "table_angle_error_deg", "scale_factor_error_rel")}
    if kind == "thermal":
        return {n: params[n] for n in TERM_NAMES}
    if kind == "magnetic":
        return {n: params[n] for n in ("mu_XX", "mu_XY", "mu_XZ", "mu_YX", "mu_YY", "mu_YZ",
                                       "dOmega_X", "dOmega_Y")}
    raise ValueError(kind)


def truth_sidecar_path(csv_path) -> Path:
    """Where `navloop lab` keeps the true values of a CSV it wrote: chamber.csv -> chamber.truth.json."""
    p = Path(csv_path)
    return p.with_name(p.stem + ".truth.json")


def write_truth_sidecar(csv_path, kind: str, truth: dict, seed: int) -> Path:
    """The true values of a virtual-lab run (`true_parameters` naming) as JSON beside its CSV."""
    path = truth_sidecar_path(csv_path)
    path.write_text(json.dumps({"kind": kind, "data": Path(csv_path).name, "seed": seed,
                                "true": {k: float(v) for k, v in truth.items()}}, indent=1, sort_keys=True))
    return path


def read_truth_sidecar(path, kind: str) -> dict:
    """{name: true value} from a sidecar; a sidecar of another kind, or not JSON, is bad input."""
    try:
        doc = json.loads(Path(path).read_text())
        if doc.get("kind") != kind:
            raise InputError(str(path), f"true values of a {doc.get('kind')!r} run, not {kind!r}")
        return {str(k): float(v) for k, v in doc["true"].items()}
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        raise InputError(str(path), f"not a navloop lab truth file ({type(exc).__name__}: {exc})") from None


DEFAULTS = {"accel": default_accel, "thermal": default_thermal, "magnetic": default_magnetic}
RUNNERS = {"accel": run_accel, "thermal": run_thermal, "magnetic": run_magnetic}
