"""The StrapdownINS adapter's interface table: complete, unique, documented in the README."""
import re

from navloop_models import strapdown_ins as core

from repo_paths import REPO_ROOT
from repo_paths import adapter as fmu_adapter

README = REPO_ROOT / "fmus" / "StrapdownINS" / "README.md"


def test_flat_parameters_round_trip():
    assert core.parameters_from_flat(core.flat_defaults()) == core.INSParameters()


def test_variables_are_real_unique_and_parameters_match_the_core():
    adapter = fmu_adapter("StrapdownINS")

    names = [v.name for v in adapter.VARIABLES]
    assert len(names) == len(set(names))
    assert all(v.type == "Real" for v in adapter.VARIABLES)
    assert [v.name for v in adapter.VARIABLES if v.causality == "parameter"] == list(core.flat_defaults())
    assert all(v.resolved_variability == "fixed" for v in adapter.VARIABLES if v.causality == "parameter")


def test_readme_interface_table_covers_every_variable():
    adapter = fmu_adapter("StrapdownINS")

    rows = {m.group(1): (m.group(2), m.group(3)) for m in
            re.finditer(r"^\| `([^`]+)` \| (\w+) \| ([^|]*) \|", README.read_text(), re.M)}
    for v in adapter.VARIABLES:
        assert rows.get(v.name) == (v.causality, v.unit), v.name
    assert set(rows) == {v.name for v in adapter.VARIABLES}
