"""A vehicle killed in the middle of a window (``kill -9``) ends the episode as ``link_lost`` at once: the closed
link is the reason, not the HEARTBEAT watchdog; the terminal gets a line or two, not one per read; nothing
spins afterwards; and the next reset starts the vehicle again. On the embedded simulator and, when
ARDUPILOT_SITL is set, on real ArduCopter SITL (UASTestEnv with the real gateway on the ArduCopter model)."""

import os
import signal
import time
from pathlib import Path

import pytest
from uast_testsupport import at_vehicle_time, cpu_share_while_idle

from aitester.config import gateway_constraints, system_files
from aitester.gateway import DEFAULT_JAR, JAR_ENV

JAR = Path(os.environ.get(JAR_ENV) or DEFAULT_JAR)
MODEL, CONSTRAINTS = system_files("ArduCopter")
SITL_INSTANCE = 7
"""SITL -I 7 (tcp 5830), away from the instances other tests use."""
LOST_OUTPUT_LINES = 3
IDLE_CPU_SHARE = 0.1


@pytest.fixture(scope="module")
def gateway():
    if not JAR.exists():
        pytest.skip(f"{JAR} is not built yet (./build.sh build)")
    from aitester.gateway import ModelGateway
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints(CONSTRAINTS)) as gw:
        yield gw


@pytest.mark.parametrize("vehicle", [pytest.param("embedded", marks=pytest.mark.e2e),
                                     pytest.param("sitl", marks=pytest.mark.sitl)])
def test_a_vehicle_killed_mid_window_ends_the_episode_link_lost_at_once(gateway, capfd, vehicle):
    if vehicle == "sitl" and not os.environ.get("ARDUPILOT_SITL"):
        pytest.skip("ARDUPILOT_SITL is not set")
    from aitester.env import UASTestEnv
    from uav_commands.link import LINK_TIMEOUT
    # a long window, so that the kill lands inside it however fast the simulator runs
    env = UASTestEnv(MODEL, CONSTRAINTS, gateway=gateway, vehicle=vehicle, seed=1, window=600.0,
                     instance=SITL_INSTANCE if vehicle == "sitl" else None)
    try:
        env.reset(seed=1)
        link = env._link
        process, flying = link._simulator.process, link._vehicle
        killed_at: list[float] = []
        killer = at_vehicle_time(flying, flying.time_or_zero() + 1.0,
                                 lambda: (killed_at.append(time.monotonic()), os.kill(process.pid, signal.SIGKILL)))
        capfd.readouterr()
        _, reward, terminated, truncated, info = env.step(env.event_names.index("armUAV"))
        lost_after = time.monotonic() - killed_at[0]
        killer.join()
        cpu_share = cpu_share_while_idle()
        out, err = capfd.readouterr()
        assert truncated and not terminated and info["episode_outcome"] == "link_lost", info
        assert "closed" in info["abort_reason"] and "no HEARTBEAT" not in info["abort_reason"], info["abort_reason"]
        assert lost_after < LINK_TIMEOUT, f"the episode ended {lost_after:.2f} s after the kill: by the watchdog"
        lines = (out + err).splitlines()
        assert len(lines) <= LOST_OUTPUT_LINES, lines[:5]
        assert cpu_share < IDLE_CPU_SHARE, f"{cpu_share:.0%} of a core used after the loss: a thread spins"
        _, info = env.reset(seed=2)  # starts the vehicle again
        assert info["state"] == env.initial_state
    finally:
        env.close()
