"""docs/check_pages.py (make docs) finds what a reader would see broken: on a page made with one of each
defect it reports a missing file, a missing anchor, an unresolved cross-reference, an untyped signature and
absent expected text; a clean page passes. Needs Debian's chromium (make docs installs it); skipped without."""
import importlib.util
import shutil
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
pytestmark = pytest.mark.skipif(shutil.which("chromium") is None, reason="chromium is not installed")


def load_checker():
    spec = importlib.util.spec_from_file_location("check_pages", ROOT / "docs" / "check_pages.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


GOOD = """<html><body><h1 id="top">Good page</h1><a href="#top">top</a> <a href="bad.html">bad</a>
<dl><dt class="sig sig-object py">f(x: float) -&gt; int</dt></dl>
<a class="reference internal" href="#top"><span class="xref">resolved</span></a></body></html>"""
BAD = """<html><body><h1>Bad page</h1><a href="missing.html">gone</a> <a href="good.html#nowhere">anchor</a>
<dl><dt class="sig sig-object py">g(theta: object) -&gt; None</dt></dl>
<p>Bases: <code class="xref py py-class docutils literal"><span class="pre">Unknown</span></code></p></body></html>"""


def test_check_pages_reports_each_defect(tmp_path):
    (tmp_path / "good.html").write_text(GOOD)
    (tmp_path / "bad.html").write_text(BAD)
    cp = load_checker()
    with tempfile.TemporaryDirectory() as profile:
        assert cp.check(str(tmp_path), "good.html", "Good page", profile) == []
        found = cp.check(str(tmp_path), "bad.html", "text that is not there", profile)
    text = "\n".join(found)
    assert "does not show 'text that is not there'" in text
    assert "broken link missing.html" in text
    assert "no anchor 'nowhere'" in text
    assert "unresolved cross-reference 'Unknown'" in text
    assert "untyped parameter (object)" in text
    assert len(found) == 5, found
    assert (tmp_path / "screens" / "bad.png").is_file()
