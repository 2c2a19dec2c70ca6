"""The five sensor/compensation modes of seed Table 4 as SSP parameter sets, and the
default Compensator calibration set.

    ideal          IMUErrors.enabled = false (error-free sensors)
    uncompensated  sensor errors on, Compensator passes the increments through
    gyro           gyro compensation only (seed eq. (10) with the eq. (4) terms, magnetic terms)
    accel          accelerometer compensation only (inverse of seed eq. (1))
    both           both compensated

The Compensator's coefficients are calibration *estimates*: by default those of the virtual
calibration laboratory (`navloop.calibration.virtual_lab`), written to
`ssp/calibration/estimates.ssv`; `--calibration FILE` replaces them with a user's set.

`python -m navloop.modes` rewrites `ssp/modes/*.ssv`, `ssp/calibration/estimates.ssv` and
the component-level defaults `ssp/components/<Component>.ssv` that the SSDs bind: maneuver 1
in mode `both` with the default estimates, so that the bare SSP in any importer (libcosim)
runs a meaningful case.
"""
from __future__ import annotations

from navloop import REPO_ROOT

MODE_SWITCHES: dict[str, dict[str, bool]] = {
    "ideal": {"IMUErrors.enabled": False, "Compensator.gyro_compensation": False, "Compensator.accel_compensation": False},
    "uncompensated": {"IMUErrors.enabled": True, "Compensator.gyro_compensation": False,
                      "Compensator.accel_compensation": False},
    "gyro": {"IMUErrors.enabled": True, "Compensator.gyro_compensation": True, "Compensator.accel_compensation": False},
    "accel": {"IMUErrors.enabled": True, "Compensator.gyro_compensation": False, "Compensator.accel_compensation": True},
    "both": {"IMUErrors.enabled": True, "Compensator.gyro_compensation": True, "Compensator.accel_compensation": True},
}

DEFAULT_CALIBRATION = "resources/calibration/estimates.ssv"


def default_estimates() -> dict[str, float]:
    """The Compensator estimates of the virtual calibration laboratory (qualified names):
    the seed's tilt-table, thermal-chamber (200 Hz, 12 h) and turntable experiments run on
    the IMUErrors model and processed by the seed's estimators; the factory calibration
    (truth + documented uncertainty) for what those methods do not estimate."""
    from navloop.calibration.virtual_lab import virtual_lab_estimates

    return virtual_lab_estimates(thermal_rate_hz=200.0)


def _regenerate() -> None:
    from orchestration.export import COMPONENT_SET_NAME  # one name for all five (ecos applies sets by name)
    from orchestration.ssp import write_ssv

    for mode, switches in MODE_SWITCHES.items():
        write_ssv(REPO_ROOT / "ssp" / "modes" / f"{mode}.ssv", switches, name=f"mode {mode}")
    estimates = default_estimates()
    write_ssv(REPO_ROOT / "ssp" / "calibration" / "estimates.ssv", estimates,
              name="Compensator estimates from the virtual calibration laboratory (navloop.calibration.virtual_lab)")
    from navloop.maneuvers import maneuver, parameter_set

    defaults = {**parameter_set(maneuver(1)), **MODE_SWITCHES["both"], **estimates}
    by_component: dict[str, dict[str, object]] = {}
    for key, value in defaults.items():
        comp, var = key.split(".", 1)
        by_component.setdefault(comp, {})[var] = value
    for comp, values in by_component.items():
        write_ssv(REPO_ROOT / "ssp" / "components" / f"{comp}.ssv", values, name=COMPONENT_SET_NAME)


if __name__ == "__main__":
    _regenerate()
