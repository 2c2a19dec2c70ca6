"""Where the sources that `navloop build` compiles live: the FMU adapters (`fmus/<Name>/`),
the system structure (`ssp/`), the C Compensator (`vendor/CCompensator/`) and NavLoop's FMI
runtime for the Python FMUs (`runtime/`).

In a checkout (editable install) they are the repository's folders; an installed wheel
carries them as package data under `navloop/authoring/sources/` (pyproject.toml,
`force-include`), so `navloop build` works outside the checkout.  The physics the FMUs
bundle is the installed `navloop_models` package itself.
"""
from __future__ import annotations

from pathlib import Path

__all__ = ["models_dir", "source_root"]


def source_root() -> Path:
    """The folder holding `fmus/`, `ssp/`, `vendor/` and `runtime/`.

    Returns
    -------
    pathlib.Path
        The checkout's root, or the package data of an installed wheel.
    """
    packaged = Path(__file__).resolve().with_name("sources")
    if (packaged / "fmus").is_dir():
        return packaged
    return Path(__file__).resolve().parents[3]  # src/navloop/authoring/ -> the checkout


def models_dir() -> Path:
    """The `navloop_models` package directory (bundled whole into every FMU).

    Returns
    -------
    pathlib.Path
        The folder.
    """
    import navloop_models

    return Path(navloop_models.__file__).resolve().parent
