"""navloop.study.html_report: one self-contained page (no network), data escaped, images embedded."""
import base64
import re

import pytest

from navloop.study import html_report as h


def _png(tmp_path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1])
    path = tmp_path / "x.png"
    fig.savefig(path)
    plt.close(fig)
    return path


def test_page_is_self_contained_and_escapes_data(tmp_path):
    png = _png(tmp_path)
    doc = h.page("a <b> & c", [
        h.section("S", h.settings_list({"file": "<script>alert(1)</script>"}),
                  h.table(["#", "name", "value"], [["1", "x & y", "3 (4)"]], caption="cap <i>", links={(0, 2): "runs/a b.json"}),
                  h.image(png, "alt \"q\"", caption="c"))])
    assert doc.startswith("<!DOCTYPE html>")
    assert "<script" not in doc and "&lt;script&gt;" in doc
    assert "a &lt;b&gt; &amp; c" in doc and "x &amp; y" in doc and "cap &lt;i&gt;" in doc
    # nothing fetched: no external scripts, stylesheets, or http(s) sources
    assert not re.search(r"""(src|href)=["']?(https?:)?//""", doc)
    assert "<link" not in doc
    assert '<a href="runs/a b.json">3 (4)</a>' in doc
    uri = re.search(r'src="data:image/png;base64,([^"]+)"', doc).group(1)
    assert base64.b64decode(uri) == png.read_bytes()


def test_image_refuses_what_is_not_a_png(tmp_path):
    bad = tmp_path / "x.png"
    bad.write_bytes(b"GIF89a....")
    with pytest.raises(ValueError):
        h.image(bad, "x")
