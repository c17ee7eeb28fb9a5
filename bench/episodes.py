"""Full-pipeline episodes per hour on the embedded simulator: UASTestEnv with the real model gateway
(model-handler.jar), the embedded simulator in lockstep, an agent, and the results written to a run directory,
as ``aitester train`` runs them. Two workloads: ``--agent dqn-lstm`` (default), the paper's DQN+LSTM agent
learning from scratch (mostly incorrect events, which fly nothing), and ``--agent masked-random``, a random
choice among the events correct in the current state (``info["action_mask"]``), so that every step flies its
window. Prints the share of wall time spent in the vehicle (reset and flight events), the gateway
(describe/evaluate/resolve) and the agent (predict and learn), the CPU seconds of each process (this one, the
simulator, the gateway's JVM), and as its last line ``episodes_per_hour=<n>``.

    .venv/bin/python bench/episodes.py [--agent dqn-lstm|masked-random] [--episodes 6] [--steps 60] [--seed 1]
                                       [--faults A,B] [--profile DIR] [--num-envs 1,2]

``--num-envs 1,2`` (masked-random only) runs the workload in ``gymnasium.vector.AsyncVectorEnv`` instead, one
process per environment with its own simulator and its own gateway, once per count given, and prints each
count's episodes per hour and its ratio to the first count's, measured in the same run. The clock starts after
the environments started and reset (the JVMs' and simulators' starts left out) and episodes are counted as they
end, the first episode of each environment (the OCL evaluator's warm-up) included; no results are written.

``--profile DIR`` also runs this process's main thread and the simulator under cProfile (DIR/driver.prof,
DIR/uav-sim.prof; read them with ``python -m pstats``) and prints each one's top functions by own time.
"""

from __future__ import annotations

import argparse
import cProfile
import functools
import os
import pstats
import socket
import sys
import tempfile
import threading
import time
from collections import defaultdict
from pathlib import Path

import gymnasium as gym
import numpy as np
import psutil

from aitester.agents.dqn_lstm import DQNLSTMAgent
from aitester.agents.random_agent import MaskedRandomAgent
from aitester.config import RunConfig, gateway_constraints, system_files
from aitester.env import UASTestEnv
from aitester.experiment import DEFAULT_FAULTS
from aitester.gateway import ModelGateway
from aitester.recording import RunRecorder
from aitester.results import RunWriter
from aitester.train import run_episode, run_record, seed_everything
from aitester.vehicle_link import EMBEDDED_BASE_PORT
from uav_commands.vehicles import EmbeddedVehicle

SPENT: dict[str, float] = defaultdict(float)
AGENTS = ("dqn-lstm", "masked-random")
PROFILE_TOP = 25
VECTOR_INSTANCES_FROM = 100


def timed(part: str, fn):
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        t0 = time.monotonic()
        try:
            return fn(*args, **kwargs)
        finally:
            SPENT[part] += time.monotonic() - t0
    return wrapper


def masked_choice(rng: np.random.Generator, mask: np.ndarray) -> int:
    """A uniform choice among the actions ``mask`` (1 = correct) allows."""
    return int(rng.choice(np.flatnonzero(mask)))


PROFILED_SIMULATOR = """import cProfile, sys, time
from uav_sim.cli import main
profiler = cProfile.Profile(time.process_time)
try:
    profiler.runcall(main, sys.argv[2:])
finally:
    profiler.dump_stats(sys.argv[1])
"""
"""The simulator's command line under cProfile on CPU time (it runs in one thread): a wait costs nothing, so
the shares do not depend on what else loads the machine."""


def profile_simulator(directory: Path) -> None:
    """Start every embedded simulator under cProfile, writing ``directory``/uav-sim.prof when it stops."""
    command_line = EmbeddedVehicle.command_line

    def profiled(self) -> list[str]:
        return [sys.executable, "-c", PROFILED_SIMULATOR, str(directory / "uav-sim.prof"), *command_line(self)[1:]]

    EmbeddedVehicle.command_line = profiled


def print_profile(label: str, path: Path) -> None:
    stats = pstats.Stats(str(path))
    total = stats.total_tt
    print(f"profile {label}: {total:.2f} CPU s in {path}")
    rows = sorted(stats.stats.items(), key=lambda kv: kv[1][2], reverse=True)[:PROFILE_TOP]
    for (file, line, function), (_, calls, own, cumulative, _) in rows:
        print(f"  {own / total:6.1%} own {own:7.2f} s  cum {cumulative:7.2f} s  {calls:9d}  "
              f"{Path(file).name}:{line}({function})")


def process_role(process: psutil.Process) -> str:
    return "uav-sim" if any("uav-sim" in part for part in process.cmdline()) else process.name()


def cpu_seconds(process: psutil.Process) -> float:
    times = process.cpu_times()
    return times.user + times.system


def free_instances(count: int) -> list[int]:
    """``count`` simulator instances whose ports are free now, chosen here: environments started at the same
    time in their own processes would otherwise all pick the same lowest free one. The search starts at an
    offset of the pid, away from the low instances that tests and other runs pick first."""
    chosen = []
    first = VECTOR_INSTANCES_FROM + os.getpid() % 100
    for instance in range(first, first + 100):
        with socket.socket() as s:
            try:
                s.bind(("127.0.0.1", EMBEDDED_BASE_PORT + 10 * instance))
            except OSError:
                continue
        chosen.append(instance)
        if len(chosen) == count:
            return chosen
    raise RuntimeError(f"fewer than {count} free simulator ports")


def vector_episodes_per_hour(num_envs: int, episodes: int, seed: int, steps: int, faults: tuple[str, ...]) -> float:
    """Masked-random episodes per hour of ``num_envs`` environments stepped together, until ``episodes`` ended."""
    model, constraints = system_files("ArduCopter")
    instances = free_instances(num_envs)

    def make(i: int):
        return lambda: UASTestEnv(model, constraints, seed=seed + i, faults=faults, max_episode_steps=steps,
                                  instance=instances[i])

    rngs = [np.random.default_rng([seed, i]) for i in range(num_envs)]
    envs = gym.vector.AsyncVectorEnv([make(i) for i in range(num_envs)],
                                     autoreset_mode=gym.vector.AutoresetMode.SAME_STEP)
    try:
        _, infos = envs.reset(seed=seed)
        t0 = time.monotonic()
        ended = 0
        while ended < episodes:
            actions = np.array([masked_choice(rng, mask) for rng, mask in zip(rngs, infos["action_mask"])])
            _, _, terminated, truncated, infos = envs.step(actions)
            ended += int(np.sum(terminated | truncated))
        wall = time.monotonic() - t0
    finally:
        envs.close()
    print(f"num_envs={num_envs}: {ended} episodes in {wall:.2f} s", flush=True)
    return ended / wall * 3600


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--agent", choices=AGENTS, default="dqn-lstm")
    p.add_argument("--episodes", type=int, default=6, help="measured episodes (after one warm-up episode)")
    p.add_argument("--steps", type=int, default=60, help="max_episode_steps (DESIGN.md default 60)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--faults", default=",".join(DEFAULT_FAULTS))
    p.add_argument("--profile", type=Path, metavar="DIR", help="cProfile this process and the simulator into DIR")
    p.add_argument("--num-envs", metavar="N[,N...]", help="masked-random in N vector environments, per N given")
    args = p.parse_args()
    faults = tuple(f for f in args.faults.split(",") if f)
    if args.num_envs:
        if args.agent != "masked-random" or args.profile:
            p.error("--num-envs runs --agent masked-random, without --profile")
        counts = [int(n) for n in args.num_envs.split(",")]
        print(f"config: system=ArduCopter vehicle=embedded(lockstep) agent=masked-random episodes={args.episodes} "
              f"max_episode_steps={args.steps} seed={args.seed} faults={list(faults)} num_envs={counts}", flush=True)
        rates = [vector_episodes_per_hour(n, args.episodes, args.seed, args.steps, faults) for n in counts]
        for n, rate in zip(counts, rates):
            print(f"num_envs={n}: episodes_per_hour={rate:.0f} ratio_to_num_envs_{counts[0]}={rate / rates[0]:.2f}")
        print(f"episodes_per_hour={rates[-1]:.0f}")
        return 0
    model, constraints = system_files("ArduCopter")
    print(f"config: system=ArduCopter vehicle=embedded(lockstep) agent={args.agent} episodes={args.episodes}+1 "
          f"warm-up max_episode_steps={args.steps} window=3.0 sample_period=0.5 seed={args.seed} "
          f"faults={list(faults)} profile={args.profile}", flush=True)
    if args.profile:
        args.profile.mkdir(parents=True, exist_ok=True)
        profile_simulator(args.profile)
    profiler = cProfile.Profile(time.thread_time)  # CPU time of the main thread, as the simulator's
    seed_everything(args.seed)
    this = psutil.Process()
    with ModelGateway(model=str(model), constraints=gateway_constraints(constraints)) as gateway, \
            tempfile.TemporaryDirectory() as tmp:
        for name in ("describe", "evaluate_batch", "resolve"):
            setattr(gateway, name, timed("gateway", getattr(gateway, name)))
        env = UASTestEnv(model, constraints, gateway=gateway, seed=args.seed, faults=faults,
                         max_episode_steps=args.steps)
        try:
            link = env._link
            link.reset = timed("vehicle", link.reset)
            link.execute = timed("vehicle", link.execute)
            if args.agent == "dqn-lstm":
                agent = DQNLSTMAgent(env.observation_space, env.action_space, seed=args.seed)
                agent.predict = timed("agent", agent.predict)
                agent.observe = timed("agent", agent.observe)
                fly = lambda recorder, episode: run_episode(recorder, agent, episode, learn=True)  # noqa: E731
            else:
                agent = MaskedRandomAgent(env.observation_space, env.action_space, seed=args.seed)
                fly = lambda recorder, episode: run_episode(recorder, agent, episode, learn=False)  # noqa: E731
            cfg = RunConfig(run_dir=Path(tmp), episodes=args.episodes + 1, seed=args.seed, faults=faults,
                            max_episode_steps=args.steps, tensorboard=False, progress=False)
            writer = RunWriter(Path(tmp), run_record(cfg, env, agent.hyperparameters()))
            recorder = RunRecorder(env, writer, seed=args.seed)
            fly(recorder, 0)  # warm-up: JIT of the OCL evaluator, torch kernels, the simulator's start
            SPENT.clear()
            processes = {"driver": this, **{process_role(child): child for child in this.children(recursive=True)}}
            cpu0 = {name: cpu_seconds(proc) for name, proc in processes.items()}
            threads0 = {t.id: t.user_time + t.system_time for t in this.threads()}
            steps = 0
            vehicle_time = 0.0
            t0 = time.monotonic()
            if args.profile:
                profiler.enable()
            for episode in range(1, args.episodes + 1):
                fly(recorder, episode)
                record = recorder.last_episode
                steps += record.length
                vehicle_time += env._t_vehicle  # vehicle seconds since the reset of this episode
                print(f"episode {episode}: {record.length} steps, return {record.ret:.0f}, outcome "
                      f"{record.outcome}, {record.t_wall:.2f} s", flush=True)
            profiler.disable()
            wall = time.monotonic() - t0
            cpu = {name: cpu_seconds(proc) - cpu0[name] for name, proc in processes.items()}
            threads = {t.id: t.user_time + t.system_time for t in this.threads()}
            writer.close()
        finally:
            env.close()
    other = max(wall - SPENT["vehicle"] - SPENT["gateway"] - SPENT["agent"], 0.0)
    print(f"wall={wall:.2f}s steps={steps} SPS={steps / wall:.1f} vehicle_time={vehicle_time:.0f}s "
          f"vehicle/wall={vehicle_time / wall:.1f}")
    for part in ("vehicle", "gateway", "agent"):
        print(f"share_{part}={SPENT[part] / wall:.3f} ({SPENT[part]:.2f} s)")
    print(f"share_other={other / wall:.3f} (results, observation encoding, loop)")
    print("cpu_seconds: " + " ".join(f"{name}={seconds:.2f}" for name, seconds in cpu.items())
          + f" (wall {wall:.2f} s; vehicle s per simulator CPU s "
          f"{vehicle_time / max(cpu.get('uav-sim', 0.0), 1e-9):.0f})")
    main_thread = threads.get(threading.get_native_id(), 0.0) - threads0.get(threading.get_native_id(), 0.0)
    print(f"cpu_seconds_driver_threads: main={main_thread:.2f} others={cpu['driver'] - main_thread:.2f} "
          "(DroneKit's reader and the gateway's, torch's)")
    if args.profile:
        profiler.dump_stats(str(args.profile / "driver.prof"))
        print_profile("driver (main thread, CPU)", args.profile / "driver.prof")
        print_profile("uav-sim (CPU, warm-up included)", args.profile / "uav-sim.prof")
    print(f"episodes_per_hour={args.episodes / wall * 3600:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
