"""Shared fixtures: the built FMUs and SSP (`make test` builds them first; built here if missing).

Tiers: `tests/unit/` needs no build (plain-Python physics, readers, estimators, CLI argument
checks); `tests/fmu/` the built FMUs one at a time; `tests/e2e/` the closed loop through the SSP.
"""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from repo_paths import BUILD


@pytest.fixture(scope="session")
def built_ssp() -> Path:
    """Path of build/NavLoop.ssp, built from the current sources if it is missing."""
    ssp = BUILD / "NavLoop.ssp"
    if not ssp.exists() or os.environ.get("NAVLOOP_REBUILD"):
        from navloop.authoring.build import build_all

        build_all(BUILD)
    return ssp


@pytest.fixture(scope="session")
def built_fmus(built_ssp) -> dict[str, Path]:
    return {p.stem: p for p in (BUILD / "fmus").glob("*.fmu")}
