"""`navloop run --format`: the time series as CSV or Parquet holds the same rows, one per record step."""
import json

import pandas as pd

from navloop.cli import main


def test_parquet_and_csv_time_series_agree(built_ssp, tmp_path, capsys):
    common = ["run", "--maneuver", "4", "--variant", "truth-navigation", "--record-step", "0.5",
              "--ssp", str(built_ssp), "--json"]
    assert main([*common, "--out", str(tmp_path / "csv")]) == 0
    csv_payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert main([*common, "--format", "parquet", "--out", str(tmp_path / "pq")]) == 0
    pq_payload = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert csv_payload["terminal_error_m"] == pq_payload["terminal_error_m"]
    from_csv = pd.read_csv(csv_payload["csv"], index_col=0)
    from_parquet = pd.read_parquet(pq_payload["parquet"])
    assert len(from_parquet) == int(csv_payload["duration_s"] / 0.5) + 1
    assert list(from_parquet.columns) == list(from_csv.columns)
    # Parquet keeps the doubles exactly; CSV round-trips them through text (pandas writes repr digits)
    pd.testing.assert_frame_equal(from_parquet.reset_index(drop=True), from_csv.reset_index(drop=True),
                                  check_exact=False, rtol=1e-15)
    assert (tmp_path / "pq" / "timeseries.parquet").stat().st_size < (tmp_path / "csv" / "timeseries.csv").stat().st_size
