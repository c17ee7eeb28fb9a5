"""Replay of /tmp/default-run/ArduCopter-seed1/random-train, episode 25 up to step 9, exported by UAST (aitester.export).

Flies the episode's 3 flight events on the embedded simulator (seed 1, faults ['TAKEOFF_OVERSHOOT', 'CIRCLE_YAW_OVERSHOOT', 'POSHOLD_ROLL_OSC'], episode
seed 3495060231 -> vehicle seed 1192968110) and asserts that each step violates again the constraints
it violated when it was recorded (1 of the steps violated at least one).
"""
import hashlib

from aitester.config import gateway_constraints, resolve_repo_path
from aitester.gateway import ModelGateway
from aitester.vehicle_link import free_embedded_instance
from uav_commands import StateObserver, command_set, connect
from uav_commands.vehicles import EmbeddedVehicle

# relative to the root of the checkout that runs this file (absolute: outside any checkout)
MODEL = resolve_repo_path('shared-models/ArduCopter/ArduCopter.uml')
MODEL_SHA256 = 'd5aa72b161ccbbb88014da64ea95f63685784440f9cf9d3fe3c2cd73228f4417'
CONSTRAINTS = [resolve_repo_path(p) for p in ['shared-models/ArduCopter/ArduCopter.ocl', 'shared-models/ArduCopter/ArduCopter-faults.ocl']]
CONSTRAINTS_SHA256 = ['609b0b63579d28c0daa1c2307777a00e16ed0b812b986b7558c5ce51d91c0062', '0787dc815a7af1563edc327d3677ad40f46bd8a757319d0518166763930a313b']
SIM_SEED = 1
VEHICLE_SEED = 1192968110
FAULTS = ['TAKEOFF_OVERSHOOT', 'CIRCLE_YAW_OVERSHOOT', 'POSHOLD_ROLL_OSC']
WINDOW = 3.0
SAMPLE_PERIOD = 0.5
STEPS = [
    # (step, model event, flight-event stereotypes, state evaluated, constraints violated when recorded)
    (3, 'armUAV', ('Arm',), 'Armed', ()),
    (6, 'takeoff', ('Takeoff',), 'TakeOff', ()),
    (9, 'flyCircle', ('FlyCircle',), 'Loitering_FlyingStraight', ('F01_loiter_yaw_rate',)),
]


def _sha256(path):
    return hashlib.sha256(path.read_bytes()).hexdigest()


def test_replay_random_episode_25_to_step_9():
    """Episode 25 of random-train violates its recorded constraints again."""
    for path, recorded in ((MODEL, MODEL_SHA256), *zip(CONSTRAINTS, CONSTRAINTS_SHA256)):
        assert recorded is None or _sha256(path) == recorded, f"{path} changed since the run was recorded"
    missing = []
    with ModelGateway(model=str(MODEL), constraints=gateway_constraints(CONSTRAINTS)) as gateway, \
            EmbeddedVehicle(instance=free_embedded_instance(), seed=SIM_SEED, faults=FAULTS) as simulator:
        vehicle = connect(simulator.connection_string, timeout=60.0)
        try:
            commands = command_set(vehicle)
            observer = StateObserver(vehicle, period=SAMPLE_PERIOD)
            simulator.reset(seed=VEHICLE_SEED)
            for step, event, stereotypes, state, recorded in STEPS:
                implemented = [s for s in stereotypes if s in commands.events]
                assert implemented, f"step {step}: the vehicle implements none of {stereotypes} ({event})"
                result = commands.execute(implemented[0], observer=observer, window=WINDOW)
                samples = [dict(s) for s in result.samples]
                results = gateway.evaluate_batch(state, samples) if samples else []
                replayed = {c for r in results for c in r.failed}
                lost = sorted(set(recorded) - replayed)
                if lost:
                    missing.append(f"step {step} ({event} -> {state}): recorded {sorted(recorded)}, "
                                   f"replayed {sorted(replayed)}, not violated again {lost}")
        finally:
            vehicle.close()
    assert not missing, "\n".join(missing)
