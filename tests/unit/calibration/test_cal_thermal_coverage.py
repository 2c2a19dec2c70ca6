"""Coverage of model (8)'s ARMA intervals over 100 seeds (slow tier).

A file of its own so that pytest-xdist (one worker per file, Makefile) can run it on one worker while the rest of
test_cal_thermal.py (which shares its fits within the file) runs on the other."""
import pytest
from test_cal_thermal import SEED_MODELS, _coverage  # tests/unit/calibration is on sys.path


@pytest.mark.slow
def test_coverage_100_seeds():
    cov = _coverage(range(2000, 2100))
    print("thermal coverage per coefficient", dict(zip(SEED_MODELS[8], cov)))
    assert 0.90 <= cov.mean() <= 0.99
