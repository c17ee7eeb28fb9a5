"""Portability: an exported replay test runs from another checkout, and paths that come back from the model
handler are compared as files, not as spellings (a folder reached through a symlink)."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from aitester import cli
from aitester.config import REPO_ROOT, system_files
from aitester.export import export_test
from aitester.gateway import DEFAULT_JAR, JAR_ENV, QUICK_START_JVM_ARGS, ModelGateway

pytestmark = pytest.mark.e2e

if not DEFAULT_JAR.exists():
    pytest.skip(f"{DEFAULT_JAR} is not built (./build.sh build)", allow_module_level=True)

MODEL, CONSTRAINTS = system_files("ArduCopter")
SOURCES = ("aitester/src", "uav-commands/src", "uav-sim/src")
"""What another checkout needs to run an exported test, besides the model files."""


def another_checkout(root: Path) -> Path:
    """A copy of this checkout's Python sources and shared-models/ at ``root`` (the Maven jar is shared)."""
    ignore = shutil.ignore_patterns("__pycache__", "*.egg-info")
    for part in (*SOURCES, "shared-models"):
        shutil.copytree(REPO_ROOT / part, root / part, ignore=ignore)
    return root


def run_exported(test_file: Path, checkout: Path) -> subprocess.CompletedProcess:
    """pytest on ``test_file`` with the aitester of ``checkout`` (its sources first on the path)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(str(checkout / s) for s in SOURCES),
               **{JAR_ENV: str(DEFAULT_JAR)})
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(test_file)],
                          cwd=checkout, env=env, capture_output=True, text=True, timeout=600)


def test_an_exported_test_runs_from_another_checkout_and_checks_that_checkouts_files(tmp_path):
    run_dir = tmp_path / "run"
    assert cli.main(["random", "--episodes", "1", "--max-episode-steps", "12", "--seed", "4", "--faults", "none",
                     "--run-dir", str(run_dir), "--no-tensorboard", "--no-progress"]) == 0
    exported = export_test(run_dir, 0, tmp_path / "exported.py")
    source = exported.read_text()
    assert str(REPO_ROOT) not in source, "the exported test names this checkout"
    assert "MODEL = resolve_repo_path('shared-models/ArduCopter/ArduCopter.uml')" in source

    checkout = another_checkout(tmp_path / "elsewhere" / "uast")
    moved = checkout / "replays" / "test_moved.py"
    moved.parent.mkdir()
    shutil.copy(exported, moved)
    proc = run_exported(moved, checkout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "1 passed" in proc.stdout

    with (checkout / "shared-models" / "ArduCopter" / "ArduCopter.ocl").open("a") as f:
        f.write("\n-- edited in the other checkout\n")
    proc = run_exported(moved, checkout)
    assert proc.returncode == 1
    assert f"{checkout / 'shared-models' / 'ArduCopter' / 'ArduCopter.ocl'} changed since the run was recorded" \
        in proc.stdout


def test_paths_from_the_model_handler_name_the_files_given_through_a_symlink(tmp_path):
    linked = tmp_path / "linked-models"
    linked.symlink_to(MODEL.parent, target_is_directory=True)
    files = [linked / c.name for c in CONSTRAINTS]
    with ModelGateway(linked / MODEL.name, [str(f) for f in files], jvm_args=QUICK_START_JVM_ARGS) as gateway:
        d = gateway.describe()
    assert d["model_file"] != str(linked / MODEL.name)  # a spelling compare would fail here...
    assert Path(d["model_file"]) == (linked / MODEL.name).resolve() == MODEL.resolve()  # ...the files are equal
    assert [Path(f) for f in d["constraints_files"]] == [f.resolve() for f in files]
