"""Bad input stops the oracle with a reason: no browser, a page that does not load, a browser that dies."""

from __future__ import annotations

import os
import signal

import psutil
import pytest

from gcs_cds.bridge import DisplayBridge, TelemetryFrame
from gcs_cds.oracle import DisplayOracle, OracleError

FRAME = TelemetryFrame(0.0, 10.0, 600.0, 0.0, 0.0, 0.0, 0.0)


def test_a_missing_browser_is_named(bridge):
    with pytest.raises(OracleError, match="/nonexistent/chromium: no Chromium there"):
        DisplayOracle(bridge, executable="/nonexistent/chromium").start()


def test_a_page_that_does_not_load_is_reported_with_its_address():
    closed = DisplayBridge()
    closed.start()
    closed.stop()  # nothing listens on its port any more
    with pytest.raises(OracleError, match=rf"127\.0\.0\.1:{closed.port}.*ERR_CONNECTION_REFUSED"):
        DisplayOracle(closed, render_timeout_s=5).start()


def test_an_unknown_display_fault_is_refused_by_the_page(bridge):
    with pytest.raises(OracleError, match="unknown display fault.*no_such_fault"):
        DisplayOracle(bridge, faults=("no_such_fault",), render_timeout_s=5).start()


def test_the_browser_dying_aborts_the_capture_with_a_reason(bridge):
    oracle = DisplayOracle(bridge, render_timeout_s=5)
    oracle.start()
    try:
        oracle.capture(FRAME)
        browsers = [p for p in psutil.process_iter(["cmdline"])
                    if oracle.browser.profile in " ".join(p.info["cmdline"] or []) and
                    not any(a.startswith("--type=") for a in p.info["cmdline"])]
        assert len(browsers) == 1, browsers
        os.kill(browsers[0].pid, signal.SIGKILL)
        with pytest.raises(OracleError, match="did not draw frame|browser gone|closed"):
            oracle.capture(FRAME)
    finally:
        oracle.stop()
