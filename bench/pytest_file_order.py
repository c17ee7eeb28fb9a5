"""pytest plugin of bench/mutation.sh: runs the tests named on the command line in the order pytest runs their
files. mutmut names the tests that reach a mutant as an unordered set, and pytest runs named tests in the order
given; but the tests of a module may fly one flight in file order (uav-commands/tests/test_sampling.py), where
Takeoff before Arm would fail on every mutant and count it as killed."""

from __future__ import annotations

import pytest

NAMED = pytest.StashKey[tuple[set[str], set[str]]]()
"""The test ids and the whole files named on the command line (one pytest session; mutmut runs many in one
process)."""


def pytest_configure(config: pytest.Config) -> None:
    if any("::" in arg for arg in config.args):
        config.stash[NAMED] = ({arg for arg in config.args if "::" in arg},
                               {arg.rstrip("/") for arg in config.args if "::" not in arg})
        files = [arg.split("::", 1)[0] for arg in config.args]
        config.args[:] = list(dict.fromkeys(files))  # each file once, collected whole and in its own order


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if NAMED not in config.stash:
        return
    tests, whole = config.stash[NAMED]
    kept = [item for item in items if item.nodeid in tests or any(item.nodeid.startswith(f) for f in whole)]
    config.hook.pytest_deselected(items=[item for item in items if item not in kept])
    items[:] = kept
