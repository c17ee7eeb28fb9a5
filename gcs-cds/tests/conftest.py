"""One bridge, one browser and one fault-free display per test module; a display with faults is a page of its own."""

from __future__ import annotations

import pytest

from gcs_cds.bridge import DisplayBridge
from gcs_cds.oracle import Browser, DisplayOracle


@pytest.fixture(scope="module")
def bridge():
    with DisplayBridge() as b:
        yield b


@pytest.fixture(scope="module")
def browser():
    with Browser() as b:
        yield b


@pytest.fixture(scope="module")
def display(bridge, browser):
    with DisplayOracle(bridge, browser=browser) as oracle:
        yield oracle
