"""Paths of the checkout the tests run from (tests/ is on sys.path: pyproject's pytest pythonpath)."""
from pathlib import Path

#: the repository root
REPO_ROOT = Path(__file__).resolve().parents[1]
#: where `navloop build` (run from the root, as the Makefile does) writes the FMUs and the SSP
BUILD = REPO_ROOT / "build"


def adapter(name: str):
    """The pythonfmu adapter module of FMU `name` (fmus/<name>/navloop_*_fmu.py), imported by path."""
    from navloop.authoring.build import fmu_sources, load_adapter

    return load_adapter(fmu_sources(names=(name,))[0].adapter)
