#!/usr/bin/env bash
# Installability check (CI, `make check-wheel`): build NavLoop's wheel, install it into a fresh
# venv in a temporary folder outside the checkout, and there run
#   navloop build; navloop run --maneuver 4 --mode both; navloop campaign --maneuvers 1-2 --modes both
# checking that each writes into the working directory (./build, ./results) and nowhere else.
# Dependencies come from requirements.lock (exact versions, as the Makefile installs them), NavLoop
# itself with --no-deps: no resolution at install time.
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
python="${PYTHON:-python3.11}"
# the checkout's venv builds the wheel (pip and its build isolation fetch hatchling)
builder="${BUILDER_PYTHON:-$repo/.venv/bin/python}"
pip_version="${PIP_VERSION:-26.3.1}"
work="$(mktemp -d "${TMPDIR:-/tmp}/navloop-wheel.XXXXXX")"
trap 'rm -rf "$work"' EXIT
case "$work" in "$repo"/*) echo "check_wheel: $work is inside the checkout" >&2; exit 1;; esac

echo "check_wheel: building the wheel"
"$builder" -m pip wheel --quiet --no-deps --wheel-dir "$work/dist" "$repo"
wheel="$(ls "$work"/dist/navloop-*.whl)"
for member in navloop/authoring/sources/fmus/Aircraft/navloop_aircraft_fmu.py \
              navloop/authoring/sources/ssp/SystemStructure.ssd \
              navloop/authoring/sources/vendor/CCompensator/compensator.c navloop/authoring/sources/runtime/navloop_fmi_runtime.c \
              navloop/authoring/sources/runtime/navloop_aircraft_kernel.c navloop/authoring/sources/runtime/navloop_pyfloat.h \
              navloop/cosim/navloop_master_kernel.c \
              navloop_models/aircraft.py navloop/study/data/seed_tables.json; do
    "$builder" -c "import sys, zipfile; sys.exit(0 if sys.argv[2] in zipfile.ZipFile(sys.argv[1]).namelist() else 1)" \
        "$wheel" "$member" || { echo "check_wheel: $member missing from $(basename "$wheel")" >&2; exit 1; }
done

echo "check_wheel: installing into a fresh venv in $work"
"$python" -m venv "$work/venv"
"$work/venv/bin/python" -m pip install --quiet "pip==$pip_version"
"$work/venv/bin/python" -m pip install --quiet -r "$repo/requirements.lock"
"$work/venv/bin/python" -m pip install --quiet --no-deps "$wheel"

mkdir "$work/run"
cd "$work/run"
navloop="$work/venv/bin/navloop"
"$navloop" build
test -f build/NavLoop.ssp && test -f build/fmus/Aircraft.fmu
# every FMU carries its compiled kernel, built from the installed package's C sources
"$work/venv/bin/python" - <<'PY'
import zipfile
kernels = {"Aircraft": "aircraft", "PursuitGuidance": "guidance", "StrapdownINS": "ins", "IMUErrors": "imu_errors",
           "Compensator": "compensator"}
for fmu, stem in kernels.items():
    names = zipfile.ZipFile(f"build/fmus/{fmu}.fmu").namelist()
    assert f"resources/libnavloop_{stem}_kernel.so" in names, (fmu, "has no compiled kernel")
print("check_wheel: the five FMUs carry their compiled kernels")
PY
"$navloop" run --maneuver 4 --mode both --json > run.json
"$work/venv/bin/python" - <<'PY'
import json, math
r = json.load(open("run.json"))
assert r["status"] == "ok" and math.isfinite(r["terminal_error_m"]), r
print(f"check_wheel: maneuver 4, both: terminal error {r['terminal_error_m']:.3f} m")
PY
test -f results/run_m04_full_both/timeseries.csv
"$navloop" campaign --maneuvers 1-2 --modes both --json > campaign.json
"$work/venv/bin/python" - <<'PY'
import json, math
runs = json.load(open("campaign.json"))
assert len(runs) == 2 and all(r["status"] == "ok" and math.isfinite(r["terminal_error_m"]) for r in runs), runs
print("check_wheel: campaign 1-2 both:", ", ".join(f"m{r['maneuver']} {r['terminal_error_m']:.1f} m" for r in runs))
PY
test -f results/campaign/table4.md
# the master's time loop compiled from the installed package's C source (gcc is on this machine)
"$work/venv/bin/python" -c "from navloop.cosim.native_loop import describe; d = describe(); print('check_wheel:', d); \
assert d.startswith('master loop: compiled'), d"
# nothing was written into the installed package
if find "$work/venv/lib" -newer "$work/run/run.json" -path "*navloop*" -name "*.fmu" | grep -q .; then
    echo "check_wheel: FMUs were written into the installed package" >&2; exit 1
fi
echo "check_wheel: ok"
