"""Hatch build hook: the sources `navloop build` compiles travel inside the wheel.

A built wheel carries `fmus/`, `ssp/`, `vendor/` and `runtime/` as package data under
`navloop/authoring/sources/` (found by `navloop.authoring.sources.source_root`), so that
`navloop build` works from an installed wheel outside the checkout.  An editable install
reads them from the checkout instead (hatchling's static `force-include` would also copy them
into an editable wheel, which is why this is a hook).
"""
from hatchling.builders.hooks.plugin.interface import BuildHookInterface

SOURCES = {"fmus": "navloop/authoring/sources/fmus", "ssp": "navloop/authoring/sources/ssp",
           "vendor": "navloop/authoring/sources/vendor", "runtime": "navloop/authoring/sources/runtime"}


class SourcesHook(BuildHookInterface):
    def initialize(self, version, build_data):
        if version == "standard":
            build_data["force_include"].update(SOURCES)
