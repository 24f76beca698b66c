"""The report page in a real browser: headless Chromium loads it with no console error and every image decodes."""

from __future__ import annotations

import base64
import re

import pytest
from report_inputs import classify_result, cluster_result, decode_png, horizons_result, simulated

from pingpong_irl.report import build_report
from pingpong_irl.report.browser import find_chromium, render

CHROMIUM = find_chromium()
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium not found on the PATH (Debian package "
                                                         "'chromium'; .ci/run installs it where apt is available)")


def test_the_console_check_sees_an_error_a_page_logs(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text('<!DOCTYPE html><html><body><script>console.error("boom-7")</script></body></html>')
    assert any("boom-7" in line for line in render(page).console)


@pytest.mark.slow
def test_the_report_loads_without_console_errors_and_every_image_decodes(tmp_path):
    strokes, tracks = simulated()
    report = build_report(strokes, tracks=tracks, bootstrap=0, horizons=horizons_result(),
                          classify=classify_result(), cluster=cluster_result())
    page = tmp_path / "index.html"
    page.write_text(report.html, encoding="utf-8")
    shot = tmp_path / "shot.png"
    rendered = render(page, screenshot=shot, height=2000)
    assert rendered.console == ()
    images = re.findall(r'<img src="data:image/png;base64,([^"]+)"', rendered.dom)
    assert len(images) == len(report.figures) > 5
    for encoded in images:
        assert decode_png(base64.b64decode(encoded)).size > 0
    pixels = decode_png(shot.read_bytes())
    assert pixels.shape[:2] == (2000, 1280) and pixels.std() > 0
