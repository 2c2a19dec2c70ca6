"""The IMU's sensor-error effects, each defined once.

One :class:`EffectFamily` per physical effect (e.g. "gyro scale-factor error", "gyro
g-sensitivity") gives its per-axis parameter name in the IMUErrors FMU (the true value) and
the Compensator FMU (its estimate; the two names are the same), the SI unit, the datasheet unit
it is quoted in, its meaning, where the seed has it, and where it appears in the laboratory
experiments of :mod:`navloop.calibration` (its regressor there).  From this one table:

* the IMUErrors and Compensator FMUs declare the parameters at ``navloop build``
  (:mod:`navloop_models.sensor_parameters` flattens them into the FMU interface);
* *additive* families (``regressor`` set) are applied by the IMUErrors model and removed by the
  Compensator generically: each adds ``coefficient * regressor`` to the gyro drift (rad/s) or to
  the accelerometer zero offset (m/s2) of its axis (:func:`additive_terms`,
  :func:`evaluate_regressor`); a new additive effect needs nothing but its entry here;
* the discovery tools name per-axis candidates after it (:func:`sensor_effects`:
  ``gyro_scale_z``, ``accel_misalign_xz``, ``gyro_gsens_x``) and quote fitted values in datasheet
  units (:meth:`SensorEffect.to_datasheet`);
* the laboratory catalog (:mod:`navloop.calibration.catalog`) takes its sensor entries from the
  ``lab`` appearances.

Families whose ``regressor`` is None enter seed eq. (1) structurally (zero offset, scale factor,
misalignment matrix) or eq. (4)/(13) (thermal and magnetic drift terms) and are applied by the
cores' own code.

Regressors are products of in-flight variables with integer powers (``f_{a}``, ``f_x*f_z``,
``w_{a}^2``; ``{a}`` is the axis of the parameter):

* ``f_x, f_y, f_z``: specific force along the sensor axes, m/s2 (velocity increment / step);
* ``w_x, w_y, w_z``: angular rate about the sensor axes, rad/s (angle increment / step);
* ``tau``, ``dtau``: the temperature variables of seed eq. (4);
* ``B_x, B_y, B_z``: magnetic field along the sensor axes, T.

Plain Python (no numpy): the module is bundled into the FMUs.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from navloop_models.units import ARCMIN_RAD, DEG_H_PER_UT_TO_RAD_S_PER_T, DEG_H_TO_RAD_S, STANDARD_GRAVITY_M_S2

__all__ = ["ADDITIVE_FAMILIES", "ADDITIVE_PARAMETER_NAMES", "AXES", "FAMILIES", "FLIGHT_VARIABLES", "EffectFamily",
           "LabAppearance", "MISALIGNMENT_PAIRS", "SensorEffect", "additive_terms", "apply_additive", "evaluate_regressor", "family",
           "flight_variables", "parse_factors", "sensor_effect", "sensor_effects"]

AXES = ("x", "y", "z")
#: off-diagonal misalignment angles, sensitive axis i towards base axis j
MISALIGNMENT_PAIRS = ("xy", "xz", "yx", "yz", "zx", "zy")
_MU_PAIRS = tuple(a + b for a in AXES for b in AXES)

#: in-flight variables a regressor may use: name -> (meaning, SI unit)
FLIGHT_VARIABLES = {
    **{f"f_{a}": (f"specific force along sensor axis {a} (velocity increment / step)", "m/s2") for a in AXES},
    **{f"w_{a}": (f"angular rate about sensor axis {a} (angle increment / step)", "rad/s") for a in AXES},
    "tau": ("0.1 (T - T0), seed eq. (4)", "1"),
    "dtau": ("100 dT/dt with dT/dt in degC/s, seed eq. (4)", "1"),
    **{f"B_{a}": (f"magnetic field along sensor axis {a}", "T") for a in AXES},
}


@dataclass(frozen=True)
class LabAppearance:
    """Where a family shows in a laboratory experiment (``navloop discover --kind KIND``):
    the candidate's name there, its regressor over that kind's variables, and the factor that
    turns the fitted coefficient (lab units) into the family's SI parameter."""

    kind: str
    name: str
    expression: str
    lab_unit: str
    si_per_lab_unit: float
    label: str = ""       # the coefficient's name in the seed (K10, d_a)


@dataclass(frozen=True)
class EffectFamily:
    """One physical effect of an accelerometer or gyro triad, per axis.

    ``parameter`` is the FMU parameter name with ``{a}`` the axis (or axis pair); ``axes`` the
    axes it exists on; ``datasheet_per_si`` multiplies an SI value into ``datasheet_unit``."""

    family: str
    sensor: str           # "gyro" | "accel"
    parameter: str
    axes: tuple
    unit: str
    datasheet_unit: str
    datasheet_per_si: float
    meaning: str          # the mechanism, one line, no axis ({i}, {j}: the pair of a misalignment)
    seed: str = ""
    regressor: str | None = None
    lab: tuple = ()

    def parameter_name(self, axis: str) -> str:
        return self.parameter.format(a=axis)

    def effect_name(self, axis: str) -> str:
        return f"{self.family}_{axis}"


@dataclass(frozen=True)
class SensorEffect:
    """One family on one axis: a candidate effect as the discovery tools name it."""

    name: str
    family: EffectFamily
    axis: str

    @property
    def parameter(self) -> str:
        return self.family.parameter_name(self.axis)

    @property
    def meaning(self) -> str:
        """The family's meaning for this axis: ``gyro z: gyro scale-factor error dM``."""
        return f"{self.family.sensor} {self.axis}: " + self.family.meaning.format(i=self.axis[0], j=self.axis[-1])

    def to_datasheet(self, value_si: float) -> float:
        return value_si * self.family.datasheet_per_si


_PPM = 1e6
_MG = 1.0 / (1e-3 * STANDARD_GRAVITY_M_S2)
_DEG_H = 1.0 / DEG_H_TO_RAD_S


def _thermal(k: str, meaning: str, expression: str) -> EffectFamily:
    return EffectFamily(
        f"gyro_{k}", "gyro", f"gyro_{{a}}_{k}_rad_s", AXES, "rad/s", "deg/h", _DEG_H, meaning, "seed eq. (4)",
        lab=(LabAppearance("thermal", expression, expression, "deg/h", DEG_H_TO_RAD_S, k),))


#: every effect family, in the order the FMUs declare their parameters
FAMILIES = (
    EffectFamily("accel_bias", "accel", "accel_{a}_zero_offset_m_s2", AXES, "m/s2", "mg", _MG,
                 "zero offset d_a of the accelerometer", "seed eq. (1), (2)",
                 lab=(LabAppearance("accel", "bias", "1", "m/s2", 1.0, "d_a"),)),
    EffectFamily("accel_scale", "accel", "accel_{a}_scale_factor_error", AXES, "1", "ppm", _PPM,
                 "accelerometer scale-factor error dM", "seed eq. (1), (2)"),
    EffectFamily("accel_misalign", "accel", "accel_misalignment_{a}_rad", MISALIGNMENT_PAIRS, "rad", "arcmin",
                 1.0 / ARCMIN_RAD, "accelerometer misalignment: sensitive axis {i} towards base axis {j}",
                 "seed eq. (1)"),
    _thermal("K00", "drift at 20 degC and zero temperature rate (Earth rate included in the chamber; "
                    "in flight the gyro bias)", "1"),
    _thermal("K10", "drift proportional to the temperature offset from 20 degC", "tau"),
    _thermal("K20", "second-order temperature sensitivity", "tau^2"),
    _thermal("K30", "third-order temperature sensitivity", "tau^3"),
    _thermal("K01", "drift proportional to the temperature rate (thermal gradients in the coil, Shupe effect)",
             "dtau"),
    _thermal("K02", "second-order temperature-rate sensitivity", "dtau^2"),
    _thermal("K03", "third-order temperature-rate sensitivity", "dtau^3"),
    _thermal("K11", "coupling of temperature and its rate, the term the seed's model (8) adds to (9)", "tau*dtau"),
    _thermal("K21", "rate sensitivity growing with the square of the temperature offset", "tau^2*dtau"),
    _thermal("K31", "rate sensitivity growing with the cube of the temperature offset", "tau^3*dtau"),
    EffectFamily("gyro_mag", "gyro", "gyro_mu_{a}_rad_s_T", _MU_PAIRS, "rad/(s.T)", "deg/h per uT",
                 1.0 / DEG_H_PER_UT_TO_RAD_S_PER_T,
                 "magnetic sensitivity of the gyro (Faraday effect in the fibre coil): drift of gyro {i} per "
                 "tesla of the field along {j}", "seed eq. (11)-(13)"),
    EffectFamily("gyro_scale", "gyro", "gyro_{a}_scale_factor_error", AXES, "1", "ppm", _PPM,
                 "gyro scale-factor error dM", "seed eq. (1)"),
    EffectFamily("gyro_misalign", "gyro", "gyro_misalignment_{a}_rad", MISALIGNMENT_PAIRS, "rad", "arcmin",
                 1.0 / ARCMIN_RAD, "gyro misalignment: sensitive axis {i} towards base axis {j}", "seed eq. (1)"),
    # -- additive effects: applied generically from their regressor -----------------------------
    EffectFamily("gyro_gsens", "gyro", "gyro_{a}_g_sensitivity_rad_s_per_m_s2", AXES, "rad/s per m/s2",
                 "deg/h/g", STANDARD_GRAVITY_M_S2 / DEG_H_TO_RAD_S,
                 "g-sensitivity: gyro drift proportional to the specific force along its own axis (mass "
                 "unbalance or strain of the coil mount; datasheets quote deg/h/g)", "",
                 regressor="f_{a}",
                 lab=(LabAppearance("thermal", "g_sensitivity", "f", "deg/h per m/s2", DEG_H_TO_RAD_S, "K_g"),)),
)

ADDITIVE_FAMILIES = tuple(f for f in FAMILIES if f.regressor is not None)
#: the additive families' parameters, in declaration order (family, then axis)
ADDITIVE_PARAMETER_NAMES = tuple(f.parameter_name(a) for f in ADDITIVE_FAMILIES for a in f.axes)


def family(name: str) -> EffectFamily | None:
    """The family called ``name`` (``gyro_scale``), or None."""
    for f in FAMILIES:
        if f.family == name:
            return f
    return None


def sensor_effects(sensor: str | None = None) -> tuple[SensorEffect, ...]:
    """Every family on every axis (``accel_bias_x`` ... ``gyro_gsens_z``), optionally of one sensor."""
    return tuple(SensorEffect(f.effect_name(a), f, a) for f in FAMILIES if sensor in (None, f.sensor) for a in f.axes)


def sensor_effect(name: str) -> SensorEffect | None:
    """The per-axis effect called ``name`` (``gyro_scale_z``) or whose parameter is ``name``
    (``gyro_z_scale_factor_error``), or None."""
    for e in sensor_effects():
        if name in (e.name, e.parameter):
            return e
    return None


def parse_factors(term: str) -> tuple[tuple[str, int], ...]:
    """``"f_x^2*w_z"`` -> ``(("f_x", 2), ("w_z", 1))``; ``"1"`` -> ``()``.  ValueError names the
    offending factor.  (The same grammar as the discovery's term language.)"""
    text = str(term).replace("**", "^").replace(" ", "")
    if text == "1":
        return ()
    out: dict[str, int] = {}
    for factor in text.split("*"):
        name, _, power = factor.partition("^")
        if not name.isidentifier() or (power and not power.isdigit()) or (power and int(power) < 1):
            raise ValueError(f"factor '{factor}' of '{term}' is not NAME or NAME^k (k a positive integer)")
        out[name] = out.get(name, 0) + (int(power) if power else 1)
    return tuple(out.items())


def evaluate_regressor(factors, variables: dict) -> float:
    """The product of ``factors`` (from :func:`parse_factors`) over ``variables`` (name -> float)."""
    value = 1.0
    for name, power in factors:
        value *= variables[name] ** power
    return value


def additive_terms(coefficients) -> tuple:
    """``[(sensor, axis index, coefficient, factors)]`` for the non-zero additive coefficients
    (``coefficients`` in :data:`ADDITIVE_PARAMETER_NAMES` order): what a model applies each
    step.  Zero coefficients are left out, so a model without additive effects runs exactly the
    arithmetic it runs without this table."""
    out = []
    k = 0
    for f in ADDITIVE_FAMILIES:
        for a in f.axes:
            c = float(coefficients[k])
            k += 1
            if c != 0.0:
                if not math.isfinite(c):
                    raise ValueError(f"{f.parameter_name(a)} must be finite")
                factors = parse_factors(f.regressor.format(a=a))
                unknown = [n for n, _ in factors if n not in FLIGHT_VARIABLES]
                if unknown:
                    raise ValueError(f"regressor of {f.family} uses unknown variable(s) {unknown}")
                out.append((f.sensor, AXES.index(a), c, factors))
    return tuple(out)


def apply_additive(terms, variables: dict, gyro_drift_rad_s, accel_offset_m_s2) -> tuple[list, list]:
    """(gyro drift, accel zero offset) per axis with ``terms`` (from :func:`additive_terms`)
    added: coefficient x regressor over ``variables`` (:func:`flight_variables`)."""
    drift, offset = list(gyro_drift_rad_s), list(accel_offset_m_s2)
    for sensor, i, c, factors in terms:
        if sensor == "gyro":
            drift[i] += c * evaluate_regressor(factors, variables)
        else:
            offset[i] += c * evaluate_regressor(factors, variables)
    return drift, offset


def flight_variables(dtheta, dv, dt_s: float, tau: float, dtau: float, field_T) -> dict:
    """The in-flight variables (:data:`FLIGHT_VARIABLES`) of one step from its increments."""
    inv = 1.0 / dt_s
    return {"f_x": dv[0] * inv, "f_y": dv[1] * inv, "f_z": dv[2] * inv,
            "w_x": dtheta[0] * inv, "w_y": dtheta[1] * inv, "w_z": dtheta[2] * inv,
            "tau": tau, "dtau": dtau, "B_x": field_T[0], "B_y": field_T[1], "B_z": field_T[2]}
