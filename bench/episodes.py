"""Full-pipeline episodes per hour on the embedded simulator: UASTestEnv with the real model gateway
(model-handler.jar), the embedded simulator in lockstep, an agent, and the results written to a run directory,
as ``aitester train`` runs them. Two workloads: ``--agent dqn-lstm`` (default), the paper's DQN+LSTM agent
learning from scratch (mostly incorrect events, which fly nothing), and ``--agent masked-random``, a random
choice among the events correct in the current state (``info["action_mask"]``), so that every step flies its
window. Prints the share of wall time spent in the vehicle (reset and flight events), the gateway
(describe/evaluate/resolve) and the agent (predict and learn), the CPU seconds of each process (this one, the
simulator, the gateway's JVM), the lockstep grants and round trips per episode, the load average, and as its
last line ``episodes_per_hour=<n>``.

    .venv/bin/python bench/episodes.py [--agent dqn-lstm|masked-random] [--episodes 6] [--steps 60] [--seed 1]
                                       [--faults A,B] [--profile DIR] [--num-envs 1,2]
                                       [--compare-round-trips | --compare-streams | --compare-checks |
                                        --compare-acks | --compare-marks]

``--compare-round-trips`` flies each measured episode twice in one run, on one simulator and gateway: with one
lockstep round trip per grant (``UastVehicle.pipelined_grants`` off, how every grant was waited for before the
grants were pipelined) and pipelined (one round trip per sample), alternately first, each way with its own agent
and run directory; it prints both ways' figures, whether they flew the same episodes (masked-random must; the
two DQN+LSTM agents share torch's random state), and the ratios new/old side by side. ``--compare-streams`` does
the same with all the telemetry streamed every 0.1 s, as before (``UastVehicle.streams_as_read`` off), against
streamed only when read (the sample-only messages at the sample instants, the armable ones while waiting until
armable, the completion checks' ones at the sample instants where the pending check does not read them, all of
them once a window has nothing left to check);
``--compare-checks`` streamed when read but the completion checks' messages every 0.1 s throughout
(``UastVehicle.checks_at_samples`` off), against all of it; ``--compare-acks`` every lockstep grant acknowledged
(``UastVehicle.ack_every_grant`` on, as before), against only a refused one; ``--compare-marks`` one grant per
completion check (``UastVehicle.marked_grants`` off, as before), against one grant per sample where nothing is
re-sent between the checks.

``--num-envs 1,2`` (masked-random only) runs the workload in ``gymnasium.vector.AsyncVectorEnv`` instead, one
process per environment with its own simulator and its own gateway, once per count given, and prints each
count's episodes per hour and its ratio to the first count's, measured in the same run. The clock starts after
the environments started and reset (the JVMs' and simulators' starts left out) and episodes are counted as they
end, the first episode of each environment (the OCL evaluator's warm-up) included; no results are written. Beside
it, the CPU seconds of all processes over the same episodes and ``cpu_bound_episodes_per_hour``: the episodes per
hour that CPU allows on min(N, this process's CPUs) idle CPUs (one environment's processes take turns), which the
load does not move; wake-up latencies leave the wall figure on idle CPUs below it.

``--profile DIR`` also runs this process's main thread, DroneKit's reader thread and the simulator under cProfile
(DIR/driver.prof, DIR/reader.prof, DIR/uav-sim.prof; read them with ``python -m pstats``) and prints each one's top
functions by own time.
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
from dataclasses import dataclass, field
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


READER_THREAD = "mavlink_thread_in"
"""The function DroneKit's reader thread runs: it parses and dispatches every message received."""


def profile_reader(profiler: cProfile.Profile) -> None:
    """Run ``profiler`` in DroneKit's reader thread once it starts (cProfile profiles the thread that enables
    it): every thread started from now on enables it as its first act if it is the reader."""
    def first_event(frame, event, arg) -> None:
        sys.setprofile(None)
        target = getattr(threading.current_thread(), "_target", None)
        if getattr(target, "__name__", "") == READER_THREAD:
            profiler.enable()

    threading.setprofile(first_event)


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


def all_cpu_seconds(processes: list[psutil.Process]) -> float:
    """CPU seconds of ``processes`` (those that ended meanwhile count as none)."""
    total = 0.0
    for process in processes:
        try:
            total += cpu_seconds(process)
        except psutil.NoSuchProcess:
            pass
    return total


def vector_episodes_per_hour(num_envs: int, episodes: int, seed: int, steps: int, faults: tuple[str, ...]) -> float:
    """Masked-random episodes per hour of ``num_envs`` environments stepped together, until ``episodes`` ended;
    also prints the CPU seconds per episode of every process (this one, the environments' workers, their
    simulators and JVMs) and the episodes per hour they bound on this process's CPUs, which the load does not
    move."""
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
        this = psutil.Process()
        processes = [this, *this.children(recursive=True)]
        t0, cpu0 = time.monotonic(), all_cpu_seconds(processes)
        ended = 0
        while ended < episodes:
            actions = np.array([masked_choice(rng, mask) for rng, mask in zip(rngs, infos["action_mask"])])
            _, _, terminated, truncated, infos = envs.step(actions)
            ended += int(np.sum(terminated | truncated))
        wall, cpu = time.monotonic() - t0, all_cpu_seconds(processes) - cpu0
    finally:
        envs.close()
    # one environment's processes take turns (lockstep): they run on one CPU at a time
    cpus = min(len(os.sched_getaffinity(0)), num_envs)
    print(f"num_envs={num_envs}: {ended} episodes in {wall:.2f} s, {cpu:.2f} CPU s of all processes "
          f"({cpu / ended:.3f} per episode): cpu_bound_episodes_per_hour={ended * 3600 / (cpu / cpus):.0f} "
          f"on {cpus} CPUs, {load_average()}", flush=True)
    return ended / wall * 3600


@dataclass
class Pass:
    """Figures of one way of flying the measured episodes, summed over them."""
    label: str
    pipelined: bool = True
    streams_as_read: bool = True
    checks_at_samples: bool = True
    ack_every_grant: bool = False
    marked_grants: bool = True
    wall: float = 0.0
    steps: int = 0
    vehicle_time: float = 0.0
    spent: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    cpu: dict[str, float] = field(default_factory=lambda: defaultdict(float))
    main_thread_cpu: float = 0.0
    grants: int = 0
    round_trips: int = 0
    messages: int = 0
    episodes: list[tuple] = field(default_factory=list)
    """(length, return, outcome, vehicle seconds) of each measured episode: equal passes flew the same
    episodes."""


class Flyer:
    """An agent and a run directory seeded as ``aitester train`` seeds them, flying episodes on ``env`` one at a
    time into a :class:`Pass`: two flyers fly the same episodes, and their episodes can alternate, so that both
    are measured under the same load."""

    def __init__(self, figures: Pass, args, env: UASTestEnv, tmp: Path, faults: tuple[str, ...]):
        self.figures, self.env, self.learn = figures, env, args.agent == "dqn-lstm"
        seed_everything(args.seed)
        if self.learn:
            self.agent = DQNLSTMAgent(env.observation_space, env.action_space, seed=args.seed)
            self.agent.predict = timed("agent", self.agent.predict)
            self.agent.observe = timed("agent", self.agent.observe)
        else:
            self.agent = MaskedRandomAgent(env.observation_space, env.action_space, seed=args.seed)
        cfg = RunConfig(run_dir=tmp / figures.label, episodes=args.episodes + 1, seed=args.seed, faults=faults,
                        max_episode_steps=args.steps, tensorboard=False, progress=False)
        self.writer = RunWriter(tmp / figures.label, run_record(cfg, env, self.agent.hyperparameters()))
        self.recorder = RunRecorder(env, self.writer, seed=args.seed)

    def fly(self, episode: int, processes: dict[str, psutil.Process] | None = None,
            profiler: cProfile.Profile | None = None) -> None:
        """Fly ``episode``; with ``processes`` measure it into the figures (episode 0 is the warm-up: JIT of
        the OCL evaluator, torch kernels, the simulator's start)."""
        vehicle = self.env._link._vehicle
        vehicle.pipelined_grants = self.figures.pipelined
        vehicle.streams_as_read = self.figures.streams_as_read
        vehicle.checks_at_samples = self.figures.checks_at_samples
        vehicle.ack_every_grant = self.figures.ack_every_grant
        vehicle.marked_grants = self.figures.marked_grants
        if processes is None:
            run_episode(self.recorder, self.agent, episode, learn=self.learn)
            return
        f = self.figures
        SPENT.clear()
        cpu0 = {name: cpu_seconds(proc) for name, proc in processes.items()}
        main0, grants0, round_trips0, messages0 = (time.thread_time(), vehicle.grants, vehicle.round_trips,
                                                   vehicle.messages)
        t0 = time.monotonic()
        if profiler is not None:
            profiler.enable()
        run_episode(self.recorder, self.agent, episode, learn=self.learn)
        if profiler is not None:
            profiler.disable()
        f.wall += time.monotonic() - t0
        for name, proc in processes.items():
            f.cpu[name] += cpu_seconds(proc) - cpu0[name]
        for part, seconds in SPENT.items():
            f.spent[part] += seconds
        f.main_thread_cpu += time.thread_time() - main0
        f.grants += vehicle.grants - grants0
        f.round_trips += vehicle.round_trips - round_trips0
        f.messages += vehicle.messages - messages0
        record = self.recorder.last_episode
        f.steps += record.length
        f.vehicle_time += self.env._t_vehicle  # vehicle seconds since the reset of this episode
        f.episodes.append((record.length, record.ret, record.outcome, self.env._t_vehicle))
        print(f"{f.label} episode {episode}: {record.length} steps, return {record.ret:.0f}, outcome "
              f"{record.outcome}, {record.t_wall:.2f} s", flush=True)


def report_pass(p: Pass, episodes: int) -> None:
    print(f"{p.label}: wall={p.wall:.2f}s steps={p.steps} SPS={p.steps / p.wall:.1f} "
          f"vehicle_time={p.vehicle_time:.0f}s vehicle/wall={p.vehicle_time / p.wall:.1f}")
    print(f"{p.label}: lockstep grants_per_episode={p.grants / episodes:.0f} "
          f"round_trips_per_episode={p.round_trips / episodes:.0f} "
          f"messages_received_per_vehicle_s={p.messages / max(p.vehicle_time, 1e-9):.1f}")
    other = max(p.wall - p.spent.get("vehicle", 0.0) - p.spent.get("gateway", 0.0) - p.spent.get("agent", 0.0), 0.0)
    for part in ("vehicle", "gateway", "agent"):
        print(f"{p.label}: share_{part}={p.spent.get(part, 0.0) / p.wall:.3f} ({p.spent.get(part, 0.0):.2f} s)")
    print(f"{p.label}: share_other={other / p.wall:.3f} (results, observation encoding, loop)")
    cpu_total = sum(p.cpu.values())
    print(f"{p.label}: cpu_seconds: " + " ".join(f"{name}={seconds:.2f}" for name, seconds in p.cpu.items())
          + f" total={cpu_total:.2f} (wall {p.wall:.2f} s; vehicle s per simulator CPU s "
          f"{p.vehicle_time / max(p.cpu.get('uav-sim', 0.0), 1e-9):.0f}, per CPU s of all "
          f"{p.vehicle_time / max(cpu_total, 1e-9):.0f})")
    print(f"{p.label}: cpu_seconds_driver_threads: main={p.main_thread_cpu:.2f} "
          f"others={p.cpu['driver'] - p.main_thread_cpu:.2f} (DroneKit's reader and the gateway's, torch's)")


def load_average() -> str:
    return "load_average=" + "/".join(f"{x:.1f}" for x in os.getloadavg())


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--agent", choices=AGENTS, default="dqn-lstm")
    p.add_argument("--episodes", type=int, default=6, help="measured episodes (after one warm-up episode)")
    p.add_argument("--steps", type=int, default=60, help="max_episode_steps (DESIGN.md default 60)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--faults", default=",".join(DEFAULT_FAULTS))
    p.add_argument("--profile", type=Path, metavar="DIR", help="cProfile this process and the simulator into DIR")
    p.add_argument("--num-envs", metavar="N[,N...]", help="masked-random in N vector environments, per N given")
    compare = p.add_mutually_exclusive_group()
    compare.add_argument("--compare-round-trips", action="store_true",
                         help="also fly the episodes with one lockstep round trip per grant (as before pipelining)")
    compare.add_argument("--compare-streams", action="store_true",
                         help="also fly the episodes with all telemetry every 0.1 s (as before)")
    compare.add_argument("--compare-checks", action="store_true",
                         help="also fly the episodes with the completion checks' telemetry every 0.1 s throughout")
    compare.add_argument("--compare-acks", action="store_true",
                         help="also fly the episodes with every lockstep grant acknowledged (as before)")
    compare.add_argument("--compare-marks", action="store_true",
                         help="also fly the episodes with one lockstep grant per completion check (as before)")
    args = p.parse_args()
    baseline = ([Pass("round_trip_per_grant", pipelined=False)] if args.compare_round_trips
                else [Pass("streams_every_0.1s", streams_as_read=False)] if args.compare_streams
                else [Pass("checks_every_0.1s", checks_at_samples=False)] if args.compare_checks
                else [Pass("ack_every_grant", ack_every_grant=True)] if args.compare_acks
                else [Pass("grant_per_check", marked_grants=False)] if args.compare_marks else [])
    faults = tuple(f for f in args.faults.split(",") if f)
    if args.num_envs:
        if args.agent != "masked-random" or args.profile or baseline:
            p.error("--num-envs runs --agent masked-random, without --profile or a comparison")
        counts = [int(n) for n in args.num_envs.split(",")]
        print(f"config: system=ArduCopter vehicle=embedded(lockstep) agent=masked-random episodes={args.episodes} "
              f"max_episode_steps={args.steps} seed={args.seed} faults={list(faults)} num_envs={counts} "
              f"{load_average()}", flush=True)
        rates = [vector_episodes_per_hour(n, args.episodes, args.seed, args.steps, faults) for n in counts]
        for n, rate in zip(counts, rates):
            print(f"num_envs={n}: episodes_per_hour={rate:.0f} ratio_to_num_envs_{counts[0]}={rate / rates[0]:.2f}")
        print(load_average())
        print(f"episodes_per_hour={rates[-1]:.0f}")
        return 0
    if args.profile and baseline:
        p.error("--profile profiles one pass: leave out the comparison")
    model, constraints = system_files("ArduCopter")
    print(f"config: system=ArduCopter vehicle=embedded(lockstep) agent={args.agent} episodes={args.episodes}+1 "
          f"warm-up max_episode_steps={args.steps} window=3.0 sample_period=0.5 seed={args.seed} "
          f"faults={list(faults)} profile={args.profile} compare={[b.label for b in baseline]} "
          f"{load_average()}", flush=True)
    if args.profile:
        args.profile.mkdir(parents=True, exist_ok=True)
        profile_simulator(args.profile)
    profiler = cProfile.Profile(time.thread_time) if args.profile else None  # CPU time of the main thread
    reader_profiler = cProfile.Profile(time.thread_time) if args.profile else None
    if reader_profiler is not None:
        profile_reader(reader_profiler)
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
            env.reset(seed=args.seed)  # starts the simulator, so that its process is measured from the first pass
            processes = {"driver": this, **{process_role(child): child for child in this.children(recursive=True)}}
            passes = baseline + [Pass("now")]
            flyers = [Flyer(figures, args, env, Path(tmp), faults) for figures in passes]
            for flyer in flyers:
                flyer.fly(0)
            for episode in range(1, args.episodes + 1):
                # alternately first and second, so that a load that rises or falls favours neither
                for flyer in (flyers if episode % 2 else flyers[::-1]):
                    flyer.fly(episode, processes, profiler)
            for flyer in flyers:
                flyer.writer.close()
        finally:
            env.close()
    for each in passes:
        report_pass(each, args.episodes)
    if args.profile:
        profiler.dump_stats(str(args.profile / "driver.prof"))
        print_profile("driver (main thread, CPU)", args.profile / "driver.prof")
        reader_profiler.dump_stats(str(args.profile / "reader.prof"))
        print_profile("DroneKit's reader thread (CPU, warm-up included)", args.profile / "reader.prof")
        print_profile("uav-sim (CPU, warm-up included)", args.profile / "uav-sim.prof")
    if len(passes) == 2:
        old, new = passes
        print(f"same_episodes={old.episodes == new.episodes} (length, return, outcome, vehicle time of each)")
        print(f"ratio {new.label}/{old.label}: episodes_per_hour={old.wall / new.wall:.2f} "
              f"round_trips={new.round_trips / max(old.round_trips, 1):.2f} "
              f"messages={new.messages / max(old.messages, 1):.2f} "
              f"simulator_cpu={new.cpu['uav-sim'] / max(old.cpu['uav-sim'], 1e-9):.2f} "
              f"driver_cpu={new.cpu['driver'] / max(old.cpu['driver'], 1e-9):.2f} "
              f"total_cpu={sum(new.cpu.values()) / max(sum(old.cpu.values()), 1e-9):.2f}")
        print(f"{old.label}: episodes_per_hour={args.episodes / old.wall * 3600:.0f}")
    print(load_average())
    print(f"episodes_per_hour={args.episodes / passes[-1].wall * 3600:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
