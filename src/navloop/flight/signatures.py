"""Where a replayed flight stops being explained, and what a sensor effect looks like in it.

* `flight_phases`: straight / turn / climb per row, from the reference's ground-track rate and
  climb rate.
* `noise_envelope`: the INS-minus-reference error that the sensor *noise* alone produces on this
  flight, by Monte Carlo over noise seeds through the FMUs: the record replayed with a noise-only
  IMUErrors (white noise and Gauss-Markov bias instability at its parameters, which the user
  can set) in front of the Compensator, minus the plain replay; the RMS over seeds per row and
  channel is the 1-sigma envelope.  The record's own noise is already in the plain replay's
  error; what the envelope adds is how large that part can be.
* `phase_report`: per contiguous phase, the measured error against k sigma of the envelope:
  where and when the model stops explaining the data.
* `error_signatures`: the error signature of a per-axis sensor effect, computed through the
  FMUs: the Compensator's estimate of that parameter moved by -delta and +delta, replayed, and
  differenced (central difference).  Moving the Compensator's estimate by +delta has the
  effect of the sensor's parameter moving by -delta (the Compensator inverts seed eq. (1):
  it subtracts the estimated bias, divides by 1 + the estimated scale error, multiplies by the
  inverse of the estimated misalignment), so the signature of the *sensor effect* is
  -(E(+delta) - E(-delta)) / (2 delta), per unit of the parameter.  The second difference
  (E(+) + E(-) - 2 E(0)) relative to the first tells how linear the effect is over +-delta.
  Parameters are named by their Compensator names (= the IMUErrors names,
  `navloop_models.sensor_parameters`); no catalog of candidate effects is built here.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from navloop.errors import InputError
from navloop.flight import record as fr
from navloop.flight.replay import ERROR_COLUMNS, error_model_parameter_names, replay_many

__all__ = ["signature_steps", "PHASES", "TURN_RATE_DEG_S", "CLIMB_RATE_M_S", "DEFAULT_DELTAS", "flight_phases", "noise_envelope",
           "phase_report", "error_signatures", "default_delta", "Signature", "compensator_estimates",
           "none_compensation_variant"]

PHASES = ("straight", "turn", "climb")
#: |ground-track rate| above this is a turn: a third of a standard-rate (3 deg/s) turn; a
#: 30 deg bank at 111 m/s turns at 2.9 deg/s, the S-turns and reversals of seed Table 3 at 1-3 deg/s
TURN_RATE_DEG_S = 1.0
#: |climb rate| above this (and not turning) is a climb (or descent); level flight holds
#: a few tenths of a m/s
CLIMB_RATE_M_S = 2.0

#: step of the central difference per kind of parameter (small enough to stay linear, large
#: enough to stand far above the last bits of the replay): by the name's ending
DEFAULT_DELTAS = {
    "_zero_offset_m_s2": 1e-3,       # 0.1 mg
    "_scale_factor_error": 1e-4,     # 100 ppm
    "_rad_s_T": 1e-2,                # ~0.002 deg/h per uT
    "_rad_s_per_m_s2": 1e-7,         # 0.2 deg/h/g (gyro g-sensitivity)
    "_rad_s": 1e-7,                  # ~0.02 deg/h (gyro drift terms K_ij)
    "_rad": 1e-4,                    # 0.34 arcmin (misalignments)
}


def default_delta(name: str) -> float:
    """The central-difference step for a Compensator parameter name (`DEFAULT_DELTAS`).

    Parameters
    ----------
    name : str
        A Compensator error-model parameter name (without the ``"Compensator."`` prefix).

    Returns
    -------
    float
        The step of the first `DEFAULT_DELTAS` ending the name has, in the parameter's unit.

    Raises
    ------
    navloop.errors.InputError
        No ending of `DEFAULT_DELTAS` matches (the user must give the step).
    """
    for ending, delta in DEFAULT_DELTAS.items():
        if name.endswith(ending):
            return delta
    raise InputError(f"--signature {name}", "give the step as NAME=DELTA (no default for this kind of parameter)")


def signature_steps(parameters) -> list[tuple[str, float]]:
    """Check the parameters whose signatures are asked for, filling in the default steps.

    Parameters
    ----------
    parameters : mapping of str to float or None
        Compensator error-model parameter name (with or without the ``"Compensator."``
        prefix) -> central-difference step, ``None`` for `default_delta`.

    Returns
    -------
    list of (str, float)
        (name without the prefix, step), in the given order.

    Raises
    ------
    navloop.errors.InputError
        A name is not an error-model parameter of the Compensator, it has no default step, or
        a step is not a positive finite number.
    """
    known = error_model_parameter_names()
    items = []
    for name, delta in dict(parameters).items():
        name = name.removeprefix("Compensator.")
        if name not in known:
            raise InputError(f"--signature {name}", "not an error-model parameter of the Compensator (e.g. "
                                                    "accel_x_zero_offset_m_s2, accel_misalignment_xz_rad, "
                                                    "gyro_z_K00_rad_s, gyro_y_scale_factor_error)")
        delta = default_delta(name) if delta is None else float(delta)
        if not (np.isfinite(delta) and delta > 0):
            raise InputError(f"--signature {name}", f"step {delta!r} must be a positive number")
        items.append((name, delta))
    return items


def flight_phases(record: fr.FlightRecord) -> np.ndarray:
    """The flight phase of each row, from the reference velocity.

    'turn' where the reference's ground track turns faster than `TURN_RATE_DEG_S`, else
    'climb' where it climbs or descends faster than `CLIMB_RATE_M_S`, else 'straight'; from
    the rows with a reference velocity (rates by central differences), held to the rows between.

    Parameters
    ----------
    record : navloop.flight.record.FlightRecord
        The record.

    Returns
    -------
    numpy.ndarray of str
        One of `PHASES` per row.

    Raises
    ------
    navloop.errors.InputError
        Fewer than two rows have a reference velocity.
    """
    f = record.frame
    t = f[fr.TIME].to_numpy()
    vn, ve, vd = (f[c].to_numpy() for c in fr.REFERENCE_VELOCITY)
    ok = np.isfinite(vn)
    if ok.sum() < 2:
        raise InputError(record.path, "flight phases need the reference velocity on at least two rows")
    track = np.unwrap(np.arctan2(ve[ok], vn[ok]))
    turn_rate = np.degrees(np.gradient(track, t[ok]))
    labels_ok = np.where(np.abs(turn_rate) > TURN_RATE_DEG_S, "turn",
                         np.where(np.abs(-vd[ok]) > CLIMB_RATE_M_S, "climb", "straight"))
    # hold each reference row's label until the next one (GNSS at 1 Hz in a faster record)
    index = np.maximum(np.searchsorted(np.flatnonzero(ok), np.arange(len(f)), side="right") - 1, 0)
    return labels_ok[index]


def noise_envelope(record: fr.FlightRecord, seeds=range(1, 21), calibration=None, overrides=(), ssp=None,
                   progress=False):
    """1-sigma envelope of each error channel from the sensor noise alone (module docstring).

    Parameters
    ----------
    record : navloop.flight.record.FlightRecord
        The record.
    seeds : iterable of int
        The IMUErrors noise seeds of the Monte Carlo (at least two).
    calibration, overrides, ssp
        As in `navloop.flight.replay.replay` (`overrides` may set the IMUErrors noise parameters).
    progress : bool
        Show a progress bar over the noise replays.

    Returns
    -------
    pandas.DataFrame
        ``time_s`` and ``sigma_<channel>`` per error channel (`ERROR_COLUMNS`: RMS over seeds of
        the noisy replay minus the plain one), plus ``sigma_horizontal_m`` (RMS over seeds of
        the horizontal position error).

    Raises
    ------
    navloop.errors.InputError
        Fewer than two seeds.
    """
    import pandas as pd

    seeds = [int(s) for s in seeds]
    if len(seeds) < 2:
        raise InputError("--noise-seeds", "the envelope needs at least two seeds")
    base, *runs = replay_many(record, [()], calibration, overrides, ssp) + \
        replay_many(record, [(("IMUErrors.seed", s),) for s in seeds], calibration, overrides, ssp, imu_noise=True,
                    progress=progress)
    out = pd.DataFrame({fr.TIME: base.frame[fr.TIME].to_numpy()})
    for c in ERROR_COLUMNS:
        d = np.column_stack([r.frame[c].to_numpy() - base.frame[c].to_numpy() for r in runs])
        out[f"sigma_{c}"] = np.sqrt(np.mean(d ** 2, axis=1))
    dn = np.column_stack([r.frame["error_north_m"].to_numpy() - base.frame["error_north_m"].to_numpy() for r in runs])
    de = np.column_stack([r.frame["error_east_m"].to_numpy() - base.frame["error_east_m"].to_numpy() for r in runs])
    out["sigma_horizontal_m"] = np.sqrt(np.mean(dn ** 2 + de ** 2, axis=1))
    return out


def phase_report(frame, phases: np.ndarray, envelope=None, k_sigma: float = 3.0) -> list[dict]:
    """The measured error per contiguous phase, against k sigma of the noise envelope.

    Parameters
    ----------
    frame : pandas.DataFrame
        A replay frame (`navloop.flight.replay.replay_frame`).
    phases : numpy.ndarray of str
        The phase of each row (`flight_phases`).
    envelope : pandas.DataFrame, optional
        The noise envelope (`noise_envelope`).
    k_sigma : float
        How many sigmas of the envelope the error is compared with.

    Returns
    -------
    list of dict
        Per contiguous phase segment: ``phase``, ``start_s``, ``end_s``, ``duration_s``, the
        horizontal position error at its start and end and its growth (m; ``None`` without a
        reference); with an `envelope`, ``max_error_over_k_sigma`` (the largest
        |horizontal error| / (k sigma)) and ``fraction_beyond_k_sigma`` (rows without a
        reference are left out).
    """
    t = frame[fr.TIME].to_numpy()
    horizontal = np.hypot(frame["error_north_m"].to_numpy(), frame["error_east_m"].to_numpy())
    change = np.flatnonzero(phases[1:] != phases[:-1]) + 1
    bounds = np.r_[0, change, len(phases)]
    report = []
    for a, b in zip(bounds[:-1], bounds[1:]):
        seg = slice(a, b)
        h = horizontal[seg]
        ok = np.isfinite(h)
        item = {"phase": str(phases[a]), "start_s": float(t[a]), "end_s": float(t[b - 1]),
                "duration_s": float(t[b - 1] - t[a]),
                "horizontal_error_start_m": float(h[ok][0]) if ok.any() else None,
                "horizontal_error_end_m": float(h[ok][-1]) if ok.any() else None}
        item["horizontal_error_growth_m"] = (None if not ok.any()
                                             else item["horizontal_error_end_m"] - item["horizontal_error_start_m"])
        if envelope is not None:
            sigma = envelope["sigma_horizontal_m"].to_numpy()[seg]
            use = ok & (sigma > 0)
            ratio = h[use] / (k_sigma * sigma[use])
            item["max_error_over_k_sigma"] = float(ratio.max()) if use.any() else None
            item["fraction_beyond_k_sigma"] = float((ratio > 1.0).mean()) if use.any() else None
        report.append(item)
    return report


@dataclass
class Signature:
    """The error signature of one sensor effect (module docstring).

    Attributes
    ----------
    parameter : str
        The Compensator (= IMUErrors) parameter name.
    delta : float
        The central-difference step used, in the parameter's unit.
    per_unit : pandas.DataFrame
        ``time_s`` and one column per error channel: -(E(+delta) - E(-delta)) / (2 delta),
        the error change per unit of the sensor's parameter.
    nonlinearity : dict of str to float or None
        Per channel: max |E(+) + E(-) - 2 E(0)| / max |E(+) - E(-)| (``None`` where the
        first difference is zero).
    """

    parameter: str
    delta: float
    per_unit: object
    nonlinearity: dict


def error_signatures(record: fr.FlightRecord, parameters, calibration=None, overrides=(), ssp=None,
                     progress=False) -> dict[str, Signature]:
    """Signatures of Compensator parameters on this record, through the FMUs (module docstring).

    Parameters
    ----------
    record : navloop.flight.record.FlightRecord
        The record.
    parameters : mapping of str to float or None
        Parameter name -> step, ``None`` for the default (`signature_steps`).
    calibration, overrides, ssp, progress
        As in `navloop.flight.replay.replay`.

    Returns
    -------
    dict of str to Signature
        By parameter name (without the prefix); empty if `parameters` is.
    """
    import pandas as pd

    items = signature_steps(parameters)
    if not items:
        return {}
    # the estimate each perturbation starts from: the calibration's (or 0 with none, which then
    # also needs the compensations on, or the Compensator would ignore the perturbed estimate)
    base_values = compensator_estimates(record, calibration, overrides, ssp, [n for n, _ in items])
    extra = none_compensation_variant(calibration)
    variants = [extra]
    for name, delta in items:
        v0 = base_values[name]
        variants += [extra + ((f"Compensator.{name}", v0 + delta),), extra + ((f"Compensator.{name}", v0 - delta),)]
    results = replay_many(record, variants, calibration, overrides, ssp, progress=progress)
    base = results[0].frame
    out = {}
    for j, (name, delta) in enumerate(items):
        plus, minus = results[1 + 2 * j].frame, results[2 + 2 * j].frame
        per_unit = pd.DataFrame({fr.TIME: base[fr.TIME].to_numpy()})
        nonlinearity = {}
        for c in ERROR_COLUMNS:
            first = plus[c].to_numpy() - minus[c].to_numpy()
            second = plus[c].to_numpy() + minus[c].to_numpy() - 2.0 * base[c].to_numpy()
            per_unit[c] = -first / (2.0 * delta)  # the sensor effect: minus the estimate's (docstring)
            scale = np.nanmax(np.abs(first)) if np.isfinite(first).any() else 0.0
            nonlinearity[c] = float(np.nanmax(np.abs(second)) / scale) if scale > 0 else None
        out[name] = Signature(name, delta, per_unit, nonlinearity)
    return out


def none_compensation_variant(calibration) -> tuple:
    """The replay variant a signature needs under a calibration.

    Parameters
    ----------
    calibration : path-like or str or None
        The replay's calibration (`navloop.flight.replay.replay_parameter_sets`).

    Returns
    -------
    tuple of (str, value)
        With `calibration` "none": both compensations on and every error-model estimate zero
        (the SSD binds the default estimates at component level), so a perturbed estimate
        acts alone; otherwise ().
    """
    if calibration is None or str(calibration).lower() != "none":
        return ()
    return (("Compensator.gyro_compensation", True), ("Compensator.accel_compensation", True)) + \
        tuple((f"Compensator.{n}", 0.0) for n in error_model_parameter_names())


def compensator_estimates(record, calibration, overrides, ssp, names) -> dict[str, float]:
    """The value each named Compensator parameter has in the replay.

    Parameters
    ----------
    record : navloop.flight.record.FlightRecord
        The record (its row 0 sets the INS's parameters, not these).
    calibration : path-like or str or None
        The replay's calibration; with ``"none"`` every value is 0 (`none_compensation_variant`).
    overrides : sequence of (str, float)
        ``--set`` pairs.
    ssp : path-like or None
        The SSP (default `navloop.study.runs.DEFAULT_SSP`).
    names : iterable of str
        Compensator parameter names without the prefix.

    Returns
    -------
    dict of str to float
        Name -> value from the SSD's component-level bindings, then the calibration and
        `overrides`; 0 where nothing sets it (the FMU's defaults are zero,
        fmus/Compensator/README.md).
    """
    if calibration is not None and str(calibration).lower() == "none":
        return {n: 0.0 for n in names}
    from navloop.cosim.ssp import SspPackage, read_ssd
    from navloop.flight.replay import replay_parameter_sets
    from navloop.study.runs import DEFAULT_SSP

    values = {n: 0.0 for n in names}
    with SspPackage(ssp or DEFAULT_SSP) as package:
        comp = read_ssd(package).component("Compensator")
        for _, p in comp.parameters:
            if p.name in values:
                values[p.name] = float(p.value)
        for _, p in replay_parameter_sets(package, record, calibration, overrides):
            short = p.name.removeprefix("Compensator.")
            if p.name.startswith("Compensator.") and short in values:
                values[short] = float(p.value)
    return values
