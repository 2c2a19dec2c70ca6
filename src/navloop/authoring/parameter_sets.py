"""Regenerate the parameter-set sources under `ssp/`: the maneuver sets of seed Table 3,
the five mode sets of seed Table 4, the Compensator estimates of the virtual calibration
laboratory, and the component-level defaults the SSDs bind.

`python -m navloop.authoring.parameter_sets` rewrites

* `ssp/parameters/maneuver_NN.ssv` (`navloop.study.maneuvers.parameter_set`);
* `ssp/modes/*.ssv` (`navloop.study.modes.MODE_SWITCHES`);
* `ssp/calibration/estimates.ssv` (`default_estimates`);
* `ssp/components/<Component>.ssv`: maneuver 1 in mode `both` with the default estimates,
  so that the bare SSP in any importer (libcosim) runs a meaningful case.
"""
from __future__ import annotations

from pathlib import Path

from navloop.authoring.sources import source_root
from navloop.cosim.ssp import write_ssv

__all__ = ["default_estimates", "regenerate_maneuvers", "regenerate_modes"]


def default_estimates() -> dict[str, float]:
    """The Compensator estimates of the virtual calibration laboratory (qualified names):
    the seed's tilt-table, thermal-chamber (200 Hz, 12 h) and turntable experiments run on
    the IMUErrors model and processed by the seed's estimators; the factory calibration
    (truth + documented uncertainty) for what those methods do not estimate.

    Returns
    -------
    dict of str to float
        "Compensator.<name>" -> SI value.
    """
    from navloop.calibration.virtual_lab import virtual_lab_estimates

    return virtual_lab_estimates(thermal_rate_hz=200.0)


def regenerate_maneuvers(ssp_dir: Path | None = None) -> None:
    """Rewrite `ssp/parameters/maneuver_NN.ssv`.

    Parameters
    ----------
    ssp_dir : pathlib.Path, optional
        The SSP sources (default: the checkout's ``ssp/``).
    """
    from navloop.study.maneuvers import all_maneuvers, parameter_set

    out = (source_root() / "ssp" if ssp_dir is None else ssp_dir) / "parameters"
    for m in all_maneuvers():
        write_ssv(out / f"maneuver_{m.number:02d}.ssv", parameter_set(m), name=f"maneuver {m.number}: {m.name}")


def regenerate_modes(ssp_dir: Path | None = None) -> None:
    """Rewrite `ssp/modes/*.ssv`, `ssp/calibration/estimates.ssv` and `ssp/components/*.ssv`.

    Parameters
    ----------
    ssp_dir : pathlib.Path, optional
        The SSP sources (default: the checkout's ``ssp/``).
    """
    from navloop.study.export import COMPONENT_SET_NAME  # one name for all five (ecos applies sets by name)
    from navloop.study.maneuvers import maneuver, parameter_set
    from navloop.study.modes import MODE_SWITCHES

    ssp_dir = source_root() / "ssp" if ssp_dir is None else ssp_dir
    for mode, switches in MODE_SWITCHES.items():
        write_ssv(ssp_dir / "modes" / f"{mode}.ssv", switches, name=f"mode {mode}")
    estimates = default_estimates()
    write_ssv(ssp_dir / "calibration" / "estimates.ssv", estimates,
              name="Compensator estimates from the virtual calibration laboratory (navloop.calibration.virtual_lab)")
    defaults = {**parameter_set(maneuver(1)), **MODE_SWITCHES["both"], **estimates}
    by_component: dict[str, dict[str, object]] = {}
    for key, value in defaults.items():
        comp, var = key.split(".", 1)
        by_component.setdefault(comp, {})[var] = value
    for comp, values in by_component.items():
        write_ssv(ssp_dir / "components" / f"{comp}.ssv", values, name=COMPONENT_SET_NAME)


if __name__ == "__main__":
    regenerate_maneuvers()
    regenerate_modes()
