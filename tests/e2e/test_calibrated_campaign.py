"""Virtual-lab calibration in the loop (issue 5 acceptance), through the built FMUs."""
import pytest

from navloop.calibration.virtual_lab import true_value_estimates, virtual_lab_estimates, virtual_lab_measurements
from navloop.cosim.ssp import read_ssv, write_ssv
from navloop.study.campaign import run_campaign
from navloop.study.runs import RunSpec

from repo_paths import REPO_ROOT

# The thermal and magnetic estimates come out of L-BFGS maximum-likelihood fits (statsmodels'
# SARIMAX, scipy's defaults: factr = 1e7, so the fit stops once the log-likelihood changes by
# less than 1e7 * 2.2e-16 = 2.2e-9 relative).  Near the optimum a parameter moves as the square
# root of that, ~5e-5 relative; OpenBLAS picks its kernels per CPU, so another machine lands
# elsewhere inside that tolerance (7 of 60 estimates at 1.6e-7 on one machine).  Same machine:
# bit-identical (the campaign tests compare runs to the last bit).
OPTIMISER_REL_TOL = (1e7 * 2.2e-16) ** 0.5


@pytest.fixture(scope="module")
def lab_measurements():
    """The virtual lab's experiments at the committed set's settings (200-Hz thermal record),
    run once for both tests: they do not depend on `factory_uncertainty`, which only changes
    the parameters the lab does not estimate."""
    return virtual_lab_measurements(thermal_rate_hz=200.0)


@pytest.mark.slow
def test_committed_default_estimates_are_the_virtual_labs(lab_measurements):
    committed = {p.name: p.value for p in read_ssv(REPO_ROOT / "ssp" / "calibration" / "estimates.ssv")}
    assert committed == pytest.approx(virtual_lab_estimates(thermal_rate_hz=200.0, measurements=lab_measurements),
                                      rel=OPTIMISER_REL_TOL, abs=1e-15)


@pytest.mark.slow
def test_virtual_lab_estimates_within_1_5x_of_true_estimates(built_ssp, tmp_path, lab_measurements):
    """The lab's own estimates (offsets, scale factors, eq. (8) coefficients, mu) fly as well
    as the truth.  Parameters the seed's methods cannot estimate (misalignments, gyro scale
    factors) are at their true values in both sets, so the check isolates the laboratory;
    the default set adds a factory-calibration residual for them (README, Results)."""
    truth = write_ssv(tmp_path / "truth.ssv", true_value_estimates(), name="true values as estimates")
    lab_set = write_ssv(tmp_path / "lab.ssv", virtual_lab_estimates(factory_uncertainty=False, measurements=lab_measurements),
                        name="lab")
    specs_lab = [RunSpec(n, mode="both", calibration=str(lab_set)) for n in range(1, 13)]
    specs_true = [RunSpec(n, mode="both", calibration=str(truth)) for n in range(1, 13)]
    outcomes = run_campaign(specs_lab + specs_true, built_ssp, tmp_path / "runs", workers=2, progress=False)
    lab = {o["maneuver"]: o["terminal_error_m"] for o in outcomes[:12]}
    exact = {o["maneuver"]: o["terminal_error_m"] for o in outcomes[12:]}
    ratios = {n: lab[n] / exact[n] for n in lab}
    assert all(r <= 1.5 for r in ratios.values()), ratios
