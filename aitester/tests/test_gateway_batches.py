"""Batches longer than the gateway's request-size limit (``ModelHandler.MAX_REQUEST_CHARS``): the client splits
them into several calls, transparently, against the real model handler on the project's ArduCopter model."""

from __future__ import annotations

import json

import pytest

from aitester.config import system_files
from aitester.gateway import DEFAULT_JAR, QUICK_START_JVM_ARGS, GatewayError, ModelGateway

if not DEFAULT_JAR.exists():
    pytest.skip(f"{DEFAULT_JAR} is not built (./build.sh build)", allow_module_level=True)

MODEL, CONSTRAINTS = system_files("ArduCopter")
ROLL_LIMIT = 10.0  # C31_poshold_roll: PositionHold implies abs(roll) <= 10


@pytest.fixture(scope="module")
def gateway():
    with ModelGateway(MODEL, [str(c) for c in CONSTRAINTS], jvm_args=QUICK_START_JVM_ARGS) as gw:
        yield gw


def padded_sample(i: int, keys: int) -> dict[str, float]:
    """A sample whose roll breaks C31 on every third sample, padded with keys no constraint reads (the gateway
    ignores them) to make the batch long."""
    sample = {f"Padding.key_{k:04d}": 1.0 + k / 7.0 for k in range(keys)}
    sample["Attitude.roll"] = ROLL_LIMIT + 5.0 if i % 3 == 0 else 1.0
    return sample


def test_the_limit_is_the_gateways_and_a_longer_batch_is_refused_in_one_request(gateway):
    assert gateway.max_request_chars == 8 * 1024 * 1024
    samples = [padded_sample(i, 300) for i in range(1200)]
    payload = json.dumps(samples)
    assert len(payload) > gateway.max_request_chars
    with pytest.raises(GatewayError, match="oversized request"):
        gateway._call("evaluateBatch", "PositionHold", payload)


def test_a_batch_over_the_limit_is_split_and_gives_every_result_in_order(gateway):
    samples = [padded_sample(i, 320) for i in range(2000)]
    assert len(json.dumps(samples)) > 2 * gateway.max_request_chars  # at least three requests
    results = gateway.evaluate_batch("PositionHold", samples)
    assert len(results) == len(samples)
    assert ["C31_poshold_roll" in r.failed for r in results] == [i % 3 == 0 for i in range(len(samples))]
    for i in (0, 1, len(samples) - 1):
        alone = gateway.evaluate("PositionHold", samples[i])
        assert (results[i].failed, results[i].undefined) == (alone.failed, alone.undefined)


def test_batches_are_cut_at_the_limit_exactly(gateway):
    encoded = ["x" * 10] * 7
    limit = gateway.max_request_chars
    gateway.max_request_chars = 2 + 3 * 10 + 2 * 2  # three samples and their separators fill it
    try:
        batches = gateway._batches(encoded)
    finally:
        gateway.max_request_chars = limit
    assert [b.count("x" * 10) for b in batches] == [3, 3, 1]
    assert max(len(b) for b in batches) == 36
    assert gateway._batches([]) == ["[]"]
