"""GCS-CDS: a cockpit display under test (a web page of flight instruments fed from MAVLink through a loopback
WebSocket bridge) and its image oracle (headless Chromium screenshots read back from pixels)."""

from gcs_cds.bridge import DisplayBridge, MavlinkFeed, TelemetryFrame
from gcs_cds.oracle import CDS_KEYS, DisplayOracle, OracleError

__all__ = ["CDS_KEYS", "DisplayBridge", "DisplayOracle", "MavlinkFeed", "OracleError", "TelemetryFrame"]
