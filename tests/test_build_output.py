"""build.sh runs Maven with plain output: no ANSI escape in what a CI log or a terminal shows."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BUILD_SH = REPO / "build.sh"


def build_sh_maven_opts() -> str:
    """MAVEN_OPTS as build.sh exports it (its ``export MAVEN_OPTS=`` line, run by bash from an empty value)."""
    line = next(line for line in BUILD_SH.read_text().splitlines() if line.startswith("export MAVEN_OPTS="))
    env = {k: v for k, v in os.environ.items() if k != "MAVEN_OPTS"}
    return subprocess.run(["bash", "-c", f'{line}; printf %s "$MAVEN_OPTS"'], env=env, capture_output=True,
                          text=True, check=True).stdout


@pytest.mark.skipif(shutil.which("mvn") is None, reason="no mvn on PATH")
def test_maven_as_build_sh_runs_it_prints_no_ansi_escape():
    env = dict(os.environ, MAVEN_OPTS=build_sh_maven_opts())
    # build.sh's Maven options, on the validate phase (it compiles nothing and leaves target/ alone)
    proc = subprocess.run(["mvn", "-B", "-Dstyle.color=never", "-f", str(REPO / "model-handler" / "pom.xml"),
                           "validate"], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout[-2000:]
    output = proc.stdout + proc.stderr
    assert "BUILD SUCCESS" in output
    assert re.findall("\x1b\\[[0-9;]*[A-Za-z]", output) == []
