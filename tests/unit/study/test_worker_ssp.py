"""A remote Dask worker without the campaign's SSP gets the bytes shipped with the task
(`navloop.study.campaign.worker_ssp`, issue 14), and uses its own file where it has that very one."""
import hashlib

from navloop.study.campaign import worker_ssp


def test_a_worker_with_the_same_file_uses_it(tmp_path):
    ssp = tmp_path / "NavLoop.ssp"
    ssp.write_bytes(b"PK the package")
    sha = hashlib.sha256(ssp.read_bytes()).hexdigest()
    assert worker_ssp(str(ssp), sha, b"PK the package") == str(ssp)


def test_a_worker_without_the_file_writes_the_shipped_bytes_once(tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    data = b"PK the campaign's package"
    sha = hashlib.sha256(data).hexdigest()
    first = worker_ssp("/nonexistent/NavLoop.ssp", sha, data)
    assert first != "/nonexistent/NavLoop.ssp"
    assert open(first, "rb").read() == data
    assert worker_ssp("/nonexistent/NavLoop.ssp", sha, data) == first  # reused, not written again
    assert [p.name for p in tmp_path.iterdir()] == [f"navloop_ssp_{sha[:16]}.ssp"]  # no temporary left


def test_a_different_file_at_the_path_is_not_used(tmp_path, monkeypatch):
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path / "tmp"))
    (tmp_path / "tmp").mkdir()
    stale = tmp_path / "NavLoop.ssp"
    stale.write_bytes(b"PK an older build")
    data = b"PK the campaign's package"
    used = worker_ssp(str(stale), hashlib.sha256(data).hexdigest(), data)
    assert used != str(stale) and open(used, "rb").read() == data


def test_without_shipped_bytes_the_path_is_passed_on():
    assert worker_ssp("/nonexistent/NavLoop.ssp", "0" * 64, None) == "/nonexistent/NavLoop.ssp"
    assert worker_ssp("/nonexistent/NavLoop.ssp") == "/nonexistent/NavLoop.ssp"
