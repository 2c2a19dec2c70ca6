"""The campaign report in a real browser (headless Chromium, Debian's `chromium`): the page
loads from the file alone, every image renders, nothing goes to the console; its links
point at the run records beside it.  And `navloop run --record-step`."""
import json
import re
import sys
from pathlib import Path

import pandas as pd
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "report"))
import browser

from navloop.cli import main

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def campaign(built_ssp, tmp_path_factory):
    out = tmp_path_factory.mktemp("campaign")
    assert main(["campaign", "--maneuvers", "4", "--modes", "uncompensated,both", "--workers", "2",
                 "--ssp", str(built_ssp), "--out", str(out), "--json"]) == 0
    return out


def test_report_links_resolve_and_carry_the_settings(campaign):
    page = (campaign / "report.html").read_text(encoding="utf-8")
    links = re.findall(r'href="([^"]+)"', page)
    assert "runs/m04_full_both_h0.1.json" in links and "runs/m04_full_uncompensated_h0.1.json" in links
    for href in links:
        assert not href.startswith(("http:", "https:", "/")), href
        assert (campaign / href).is_file(), href
    record = json.loads((campaign / "runs" / "m04_full_both_h0.1.json").read_text())
    for text in ("noise seeds (IMUErrors.seed)", "calibration sha256", "communication step", "lead time tau",
                 "SSP sha256", "NavLoop version", "date", f"{record['terminal_error_m']:.0f} (122)"):
        assert text in page, text
    md = (campaign / "table4.md").read_text()
    assert "| 4 | 180 deg turn |" in md and "ratio unc./both (seed)" in md and "Settings:" in md


@pytest.mark.skipif(browser.chromium() is None, reason="no chromium (apt-get install -y chromium; .ci/run does)")
def test_report_renders_in_headless_chromium(campaign, tmp_path):
    seen = browser.browser_check(campaign / "report.html", tmp_path)
    assert seen["title"] == "NavLoop campaign report"
    assert len(seen["images"]) == 2            # the campaign plot and maneuver 4's thumbnail
    assert all(img["complete"] and img["naturalWidth"] > 0 for img in seen["images"]), seen["images"]
    assert seen["errors"] == [] and seen["console"] == [], (seen["errors"], seen["console"])
    assert seen["tables"] == 3
    shot = browser.screenshot(campaign / "report.html", tmp_path / "report.png", tmp_path)
    assert shot.stat().st_size > 10_000


def test_run_records_every_step_by_default_and_what_record_step_asks(built_ssp, tmp_path, capsys):
    assert main(["run", "--maneuver", "4", "--ssp", str(built_ssp), "--out", str(tmp_path / "a"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    frame = pd.read_csv(tmp_path / "a" / "timeseries.csv", index_col=0)
    assert len(frame) == round(out["duration_s"] / out["step_s"]) + 1
    assert main(["run", "--maneuver", "4", "--ssp", str(built_ssp), "--out", str(tmp_path / "b"), "--json",
                 "--record-step", "2"]) == 0
    again = json.loads(capsys.readouterr().out)
    coarse = pd.read_csv(tmp_path / "b" / "timeseries.csv", index_col=0)
    assert coarse.index[1] == pytest.approx(2.0) and coarse.index[-1] == pytest.approx(out["duration_s"])
    assert again["terminal_error_m"] == out["terminal_error_m"]       # recording never changes the physics
    assert (tmp_path / "b" / "trajectory.png").stat().st_size > 10_000
