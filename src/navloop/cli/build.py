"""`navloop build`: build the five FMUs and pack the SSP."""
from __future__ import annotations

import json
from pathlib import Path

__all__ = ["register"]


def register(sub) -> None:
    p = sub.add_parser("build", help="build the FMUs (build/fmus/<Name>.fmu) and pack build/NavLoop.ssp",
                       description="Build every FMU under fmus/ with pythonfmu (FMI 2.0 Co-Simulation), patch "
                                   "its modelDescription.xml (units, ranges, dependencies, exact start values, DefaultExperiment, runtime requirements, deterministic GUID) and pack "
                                   "the SSP archive from ssp/ with the FMUs under resources/.")
    p.add_argument("--out", type=Path, default=Path("build"), help="output folder (default: ./build)")
    p.add_argument("--json", action="store_true", help="print the built paths as JSON")
    p.set_defaults(func=_run)


def _run(args) -> int:
    from navloop.authoring.build import build_all

    out = build_all(args.out, progress=None if args.json else (lambda name: print(f"built {name}.fmu")))
    if args.json:
        print(json.dumps(out))
    else:
        print(f"packed {out['ssp']}")
        for path in out.get("vendor", []):
            print(f"built {path} (the C Compensator, a stand-in vendor FMU)")
        if "vendor_skipped" in out:
            print(f"skipped the C Compensator: {out['vendor_skipped']}")
    return 0
