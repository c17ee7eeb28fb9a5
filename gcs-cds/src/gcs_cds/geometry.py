"""The display's scales and faults (display.json), shared by the page and the image oracle."""

from __future__ import annotations

import json
from importlib import resources

DISPLAY = json.loads(resources.files("gcs_cds").joinpath("display.json").read_text())
FAULTS: tuple[str, ...] = tuple(DISPLAY["faults"])
